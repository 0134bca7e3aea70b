"""`design_hardware` accepts the closed ends of its documented ranges.

``k_se`` is "a finite number >= 0": 0 (the SDE estimate itself, no margin) is allowed, and
``verify_paths`` "an integer >= 8" (the least that the verification's control variate takes): 8 is
allowed. Each is given at its edge beside another
argument that is out of range, so the call stops at that other argument's check (cheaply,
before any work): the error names the other argument, never the one at its edge.
"""

import pytest

from jaxsusp import QuarterCar
from jaxsusp.optimise import design_hardware

CAR = QuarterCar.paper_table1()
ARGS = dict(
    objective="acc_rms",
    V_20_bounds=(2e-3, 1.5e-2),
    C_bounds=(1e-9, 1e-7),
    road_class="C",
    speed=20.0,
)


@pytest.mark.parametrize(
    "edge, bad, named",
    [
        (dict(k_se=0.0), dict(verify_paths=2), "verify_paths"),
        (dict(k_se=0), dict(verify_duration=-1.0), "verify_duration"),
        (dict(verify_paths=8), dict(verify_duration=-1.0), "verify_duration"),
        (dict(k_se=1.0), dict(verify_paths=7), "verify_paths"),
    ],
)
def test_the_edge_of_a_range_is_accepted(edge, bad, named):
    with pytest.raises(ValueError, match=named) as err:
        design_hardware(CAR, [285.0, 400.0], **ARGS, **edge, **bad)
    assert next(iter(edge)) not in str(err.value)


@pytest.mark.parametrize("loads", [[0.0], [285.0, -400.0], [float("inf")], [float("nan")], []])
def test_loads_outside_the_range_are_refused(loads):
    """Loads are sprung masses, kg, finite and > 0: zero, negative, infinite, NaN or no load
    is refused before any work, naming the loads (the bad verify_paths beside them, checked
    later, makes a missed check fail at once instead of designing)."""
    with pytest.raises(ValueError, match=r"loads must be sprung masses, kg, finite and > 0"):
        design_hardware(CAR, loads, **ARGS, verify_paths=2)
