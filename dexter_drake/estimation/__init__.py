"""Sensor fusion of eyes and hands (paper Sec. VII's future work): a Kalman filter whose
measurement covariances are the conditioning ellipsoids of Eqs. 1 and 3."""
