"""The reusable phases of a run on Dexter: localize, reach, close, hold checks, read.

- ``grasp``: the bimanual reach (R1), wrench closure (φ_wc), φ_cg and the hold checks — one grasp
  trial as plain data;
- ``inspection``: the paper's inspection task, stage by stage (localize, reach, grasp, φ_cg,
  φ_R3 ◁ φ_wc, read at each stage);
- ``one_handed``, ``small_object_fix``: the one-handed grasp of a small cube and its stereo fix;
- ``fusion_observer``: Kalman fusion of eyes and hands riding along an inspection.
"""

__all__ = ["fusion_observer", "grasp", "inspection", "one_handed", "small_object_fix"]
