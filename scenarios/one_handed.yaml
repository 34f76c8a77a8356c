# The one-handed grasp's set-up (dexter_drake.phases.one_handed): the box removed and the 7 cm
# cube on the table in front of the left hand, at its default pose (centre in the world frame, m;
# yaw about the vertical, rad).
box: false
small_object: true
small_object_position: [0.41, 0.25, 0.735]
small_object_yaw: -0.52
