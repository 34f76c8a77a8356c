"""Dexter and its world: the robot as one configuration of the control basis.

Modules (imported on use; each one concept):

- ``robot``: model-instance, joint and frame names, the BarrettHand's preshapes;
- ``control``: Dexter's primitives with the paper's settings (`DexterControl`,
  `STANDARD_PRIMITIVES`, the registry a law string refers to);
- ``station``, ``controlled_station``: the simulation diagram (plant, scene graph, cameras,
  joint-level control) and the station under a set of switchable laws;
- ``scenario``: what is on the table and how the simulation runs, as YAML data;
- ``models``, ``paths``: the ``dexter_models`` Drake package (models/sdf) and where it lives;
- ``cameras``, ``vision``, ``label_camera``, ``labelled_box``: the head's cameras, rendering and
  the stereo fix of the box, the barcode label on the box;
- ``sensors``, ``calibration``: the eyes and hands as sensors for the Kalman filter, and the
  label detector's calibration;
- ``arm_reach``, ``grasp_geometry``, ``workspace``: where the arms reach, where the palms meet the
  box, and the region of box poses Dexter grasps;
- ``read_reliability``: ρ*, the pixels per period a read needs, measured;
- ``dh``, ``dh_plant``: the WAM's published DH kinematics, the independent check of the model.
"""

__all__ = [
    "arm_reach",
    "calibration",
    "cameras",
    "control",
    "controlled_station",
    "dh",
    "dh_plant",
    "grasp_geometry",
    "label_camera",
    "labelled_box",
    "models",
    "paths",
    "read_reliability",
    "robot",
    "scenario",
    "sensors",
    "station",
    "vision",
    "workspace",
]
