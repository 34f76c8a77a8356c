# The built-in scenario, spelled out: the labelled box (ROBOT) in the middle of the table, the arms
# at the ready posture, the plant as the station builds it by default. Every field left out keeps
# dexter_drake.dexter.scenario.Scenario's default; units are SI (m, rad, s, kg).
#
#   dexter-drake hold --scenario scenarios/default.yaml --duration 0.5
#
# (With `inspect --scenario`, the box pose the file leaves out is drawn from the seed; this file
# leaves it out.)
plant_config:
  time_step: 0.005                       # s: the plant's and the joint-velocity integrator's period
  discrete_contact_approximation: sap
  contact_model: hydroelastic_with_fallback
control_period: 0.01                     # s: the controllers' (docs/plant_settings.md)
seed: 0
robot_model: package://dexter_models/dexter.sdf
box: true
barcode: ROBOT
cameras: false
