# The box a little right of centre and turned 0.3 rad (17°) about the vertical, inside the stated
# workspace (dexter_drake.dexter.workspace: yaw within ±0.35 rad). Positions are the box centre
# in the world frame, m (floor at z = 0, +x toward the table; the table top is at 0.70 m).
#
#   dexter-drake inspect --scenario scenarios/yawed_box.yaml
box_position: [0.65, -0.03, 0.80]
box_yaw: 0.3
barcode: ROBOT
