"""A primitive's logged value: its cheap path (`compute_value`) is the task's value bit for bit,
and the ``value``, ``jacobian`` and ``error`` ports read one task per input (docs/design.md)."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.math import RigidTransform

from dexter_drake.control.law.language import CG, R1, R3
from dexter_drake.dexter.control import STANDARD_PRIMITIVES
from dexter_drake.dexter.controlled_station import build_controlled_station


@pytest.fixture(scope="module")
def controlled():
    targets = [RigidTransform([0.6, y, 0.9]) for y in (0.15, -0.15)]  # the palms' references
    cs = build_controlled_station({"R1": R1, "R3": R3, "cg": CG}, STANDARD_PRIMITIVES,
                                  references={"pos.reference": targets})
    return cs, cs.create_context()


def _states(cs, context, count=8):
    plant = cs.plant
    q0 = plant.GetPositions(cs.plant_context(context)).copy()
    commanded = cs.station.indices.commanded_q
    rng = np.random.default_rng(4)
    for _ in range(count):
        q = q0.copy()
        q[commanded] += rng.uniform(-0.3, 0.3, commanded.size)
        yield q


@pytest.mark.parametrize("name", ["pos", "vc", "wc"])
def test_compute_value_is_the_tasks_value_bit_for_bit(controlled, name):
    cs, context = controlled
    primitive = cs.primitives[name]
    own = primitive.GetMyContextFromRoot(context)
    for q in _states(cs, context):
        cs.plant.SetPositions(cs.plant_context(context), q)
        x, key = primitive._input_key(own)
        plant_context = primitive._prepared(own, x, key)
        value = primitive.compute_value(plant_context)
        task = primitive.compute_task(plant_context)
        primitive._input_in_progress = None
        assert value is not None
        assert np.float64(value).tobytes() == np.float64(task.value).tobytes()


def test_ports_read_one_task_per_state_and_forget_recomputes(controlled):
    cs, context = controlled
    for name, primitive in cs.primitives.items():
        own = primitive.GetMyContextFromRoot(context)
        for q in _states(cs, context, 3):
            cs.plant.SetPositions(cs.plant_context(context), q)
            value = primitive.GetOutputPort("value").Eval(own)[0]  # before any task: the cheap path
            J = primitive.GetOutputPort("jacobian").Eval(own)
            e = primitive.GetOutputPort("error").Eval(own)
            task = primitive.task(own)
            assert J is task.jacobian and e is task.error, name
            assert np.float64(value).tobytes() == np.float64(task.value).tobytes(), name
        primitive.forget()
        assert primitive.task(own) is not task, name  # recomputed at the same input
