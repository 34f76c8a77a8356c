"""Where Dexter can grasp and lift the box: the stated workspace, and the seeded draw from it.

`WORKSPACE` is the region of box poses (centre x, y on the table, yaw about the vertical) that
the seeded placements of `inspect --seed` and `sweep` draw from (`fig5` draws from a narrower part
of it, `grasp.fig5_poses`): the required region x ∈ [0.58, 0.72] m, y ∈ [−0.10, 0.10] m,
yaw ∈ [−0.35, 0.35] rad (`REQUIRED`) less the poses that no grasp height brings within both
arms' reach (`arm_reach`: a wrist target beyond the WAM's 0.855 m shoulder-to-wrist reach, the
far, strongly yawed corner). Draws are rejection-sampled, so a seed whose first draw is within
reach keeps its pose. `measure_workspace` checks the region: a grid of grasp trials (reach R1,
φ_wc, φ_cg; the true pose, isolating control from perception — the sweep measures the whole
task with the stereo estimate) over a margin beyond them, each trial's verdict as in
`grasp.run_grasp_trial` (held: lifted, both hands pressing, slip < 5 mm). docs/sweep.md shows the
measured map (`scripts/measure_workspace.py`).
"""

from __future__ import annotations

import copy
import functools
from dataclasses import asdict, dataclass

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix

from dexter_drake.dexter.arm_reach import ESTIMATE_MARGIN, REACH_MARGIN
from dexter_drake.dexter.grasp_geometry import grasp_geometry, grasp_targets
from dexter_drake.dexter.scenario import Scenario
from dexter_drake.dexter.station import build_station


@dataclass(frozen=True)
class Workspace:
    """Box poses on the table: centre x, y (m) and yaw (rad) in these closed ranges and, with
    `within_reach`, only those at which both arms reach the box with `ESTIMATE_MARGIN` to spare
    for the stereo estimate's error (`grasp_height_at`)."""

    x: tuple[float, float] = (0.58, 0.72)
    y: tuple[float, float] = (-0.10, 0.10)
    yaw: tuple[float, float] = (-0.35, 0.35)
    within_reach: bool = True

    def draw(self, rng: np.random.Generator) -> tuple[float, float, float]:
        """One pose (x, y, yaw), uniform in the region (the box of ranges, rejection-sampled
        within reach)."""
        lo, hi = zip(self.x, self.y, self.yaw, strict=True)
        while True:
            x, y, yaw = (float(v) for v in rng.uniform(lo, hi))
            if not self.within_reach or grasp_height_at(x, y, yaw, ESTIMATE_MARGIN).reachable:
                return x, y, yaw

    def contains(self, x: float, y: float, yaw: float) -> bool:
        in_ranges = all(lo - 1e-12 <= v <= hi + 1e-12 for v, (lo, hi) in
                        zip((x, y, yaw), (self.x, self.y, self.yaw), strict=True))
        return in_ranges and (not self.within_reach or
                              grasp_height_at(x, y, yaw, ESTIMATE_MARGIN).reachable)

    def to_dict(self) -> dict:
        return asdict(self)


WORKSPACE = Workspace()
REQUIRED = Workspace(within_reach=False)  # the required box of ranges, reachable or not


@functools.cache
def _dexter_grasp_geometry():
    """The default station (built once per process), its `grasp.grasp_geometry` and the box's
    resting height."""
    scenario = Scenario()
    station = build_station(scenario)
    return station, grasp_geometry(station), float(scenario.box_position[2])


def grasp_height_at(x: float, y: float, yaw: float, extra_margin: float = 0.0):
    """`arm_reach.GraspHeight` of the box resting at (x, y) turned by yaw (`extra_margin` m more
    than the reach's own `REACH_MARGIN` to spare)."""
    station, geometry, z = _dexter_grasp_geometry()
    X_WB = RigidTransform(RotationMatrix.MakeZRotation(yaw), [x, y, z])
    return grasp_targets(X_WB, station, geometry, REACH_MARGIN + extra_margin)


def seeded_pose(seed: int, workspace: Workspace = WORKSPACE) -> tuple[float, float, float]:
    """The pose `seed` draws (the same seed, the same pose)."""
    return workspace.draw(np.random.default_rng(seed))


def random_poses(n: int, seed: int, workspace: Workspace = WORKSPACE) -> list[tuple[float, float, float]]:
    """`n` poses drawn in turn, uniformly, from `workspace` by one generator seeded with `seed`."""
    rng = np.random.default_rng(seed)
    return [workspace.draw(rng) for _ in range(n)]


def workspace_grid(xs, ys, yaws) -> list[tuple[float, float, float]]:
    """Every (x, y, yaw) of the three axes, x slowest."""
    return [(float(x), float(y), float(yaw)) for x in xs for y in ys for yaw in yaws]






def out_of_reach_map(yaw: float, xs: tuple[float, float], ys: tuple[float, float], n: int = 36) -> dict:
    """Where no grasp height brings both wrists within reach at `yaw`, on an n × n grid over the
    x and y ranges (m): plain data {"yaw", "x", "y" (n × n, x along the first axis),
    "out_of_reach" (n × n, 1.0 where out of reach)}. Computed once per process for each
    argument set (≈ 3 s each); the caller gets its own copy."""
    return copy.deepcopy(_out_of_reach_map(float(yaw), tuple(map(float, xs)), tuple(map(float, ys)), int(n)))


@functools.lru_cache(maxsize=64)
def _out_of_reach_map(yaw: float, xs: tuple[float, float], ys: tuple[float, float], n: int) -> dict:
    x, y = np.meshgrid(np.linspace(*xs, n), np.linspace(*ys, n), indexing="ij")
    out = [[0.0 if grasp_height_at(float(a), float(b), yaw).reachable else 1.0
            for a, b in zip(row_x, row_y, strict=True)] for row_x, row_y in zip(x, y, strict=True)]
    return {"yaw": float(yaw), "x": x.tolist(), "y": y.tolist(), "out_of_reach": out}
