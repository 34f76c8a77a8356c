"""The law switch: the selected law's command, or the smoothstep ramp from the previous law's."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from dexter_drake.control.drivers.law_switch import LawSwitch


@pytest.fixture
def switched():
    builder = DiagramBuilder()
    switch = builder.AddSystem(LawSwitch(2, ["wc", "cg"]))
    for name, value in (("wc", [1.0, -2.0]), ("cg", [3.0, 4.0])):
        source = builder.AddSystem(ConstantVectorSource(np.array(value)))
        builder.Connect(source.get_output_port(), switch.GetInputPort(name))
    diagram = builder.Build()
    root = diagram.CreateDefaultContext()
    return switch, switch.GetMyMutableContextFromRoot(root), root


def test_the_selected_law_passes_through_at_once(switched):
    switch, context, _ = switched
    assert switch.get_output_port().Eval(context).tolist() == [1.0, -2.0]  # the first law by default
    switch.select(context, "cg")
    assert switch.get_output_port().Eval(context).tolist() == [3.0, 4.0]


def test_a_ramp_blends_from_the_previous_law_by_smoothstep(switched):
    switch, context, root = switched
    root.SetTime(1.0)
    switch.select(context, "cg", ramp_s=0.4)
    for t, s in ((1.0, 0.0), (1.1, 0.15625), (1.2, 0.5), (1.4, 1.0), (2.0, 1.0)):
        root.SetTime(t)
        expected = (1 - s) * np.array([1.0, -2.0]) + s * np.array([3.0, 4.0])
        np.testing.assert_allclose(switch.get_output_port().Eval(context), expected, atol=1e-12)
    assert switch.blend(context)[1] == -1  # the ramp is over: the previous law is not evaluated


def test_a_bad_selection_is_refused(switched):
    switch, context, _ = switched
    with pytest.raises(ValueError, match="unknown law 'reach'"):
        switch.select(context, "reach")
    with pytest.raises(ValueError, match="at least 0 s"):
        switch.select(context, "cg", ramp_s=-1.0)
    with pytest.raises(ValueError, match="at least one law"):
        LawSwitch(2, [])
