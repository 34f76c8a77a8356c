"""Image-side perception of Sec. VI (stereo localization, camera model, barcodes, classifier).

Pure numpy / OpenCV: images come in as arrays and cameras as plain numbers; rendering with Drake's
cameras lives in the station, not here.
"""
