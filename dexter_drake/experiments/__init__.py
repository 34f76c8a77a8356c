"""The paper's experiments and our studies, one module each, as functions returning plain data.

``table1``, ``fig2``, ``fig4``, ``fig5``, ``fig6``, ``fig10`` (the paper's artefacts), ``hold``
(a posture held), ``fusion`` (Kalman fusion over seeded inspections), ``sweep`` (the inspection
over seeded placements), ``workspace`` (the grasp over a grid of box poses), ``plant_settings``
(grasp trials under each plant and loop setting). None prints, plots
or imports another experiment. A law on any robot model is `dexter_drake.control.loop`.
"""

__all__ = ["fig10", "fig2", "fig4", "fig5", "fig6", "fusion", "hold", "plant_settings", "sweep", "table1",
           "workspace"]
