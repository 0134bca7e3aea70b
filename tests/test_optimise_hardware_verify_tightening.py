"""design_hardware's verification rounds: the tightening rule, and "nothing passes".

The documented rule (module doc of `jaxsusp.optimise.hardware_design`): where a limit
fails on the nonlinear SDE at estimate + k_se standard errors, the model's limit of that
load and case becomes ``model_p * limit / (estimate_p + k_se se_p)`` and the design is
solved again, until the simulation passes, nothing in the bounds meets the tightened
limits, or ``max_rounds`` re-solves are spent.

The case: the Table 1 car at 285 kg on class B at 20 m/s, the linear (tangent) model,
acc_rms minimised with a travel limit a little above the least travel the bounds allow
(found by the same function with an unreachable limit). Near that least travel the
design has a small C, where the orifice chokes and the nonlinear car travels more than
the linear one, so the SDE exceeds the limit. The references are the documented rule, evaluated here on the
returned fields (the model's responses and the SDE check of round 0, from a run with
``max_rounds=0`` and the same key), and the definitions of the flags.
"""

import pytest

from jaxsusp import QuarterCar, Status
from jaxsusp.optimise import design_hardware

CAR = QuarterCar.paper_table1()
BOUNDS = dict(V_20_bounds=(2e-3, 1.5e-2), C_bounds=(1e-9, 1e-7))
SDE = dict(verify_paths=32, verify_duration=8.0, verify_burn_in=1.0, verify_key=0)
ROAD = ("B", 20.0)
COMMON = dict(objective="acc_rms", grid=8, model="tangent", **BOUNDS)

pytestmark = pytest.mark.slow  # the SDE and the tangent solver compile (~40 s)


def _least_travel(road):
    d = design_hardware(CAR, [285.0], *road, travel_limit=1e-5, verify=False, **COMMON)
    assert not d.feasible and d.status == Status.INFEASIBLE
    return d.least_travel_rms


def _design(road, limit, **kw):
    return design_hardware(CAR, [285.0], *road, travel_limit=limit, **COMMON, **SDE, **kw)


def test_nothing_in_the_bounds_passes_is_not_feasible_and_returns_the_simulated_design():
    road, k_se = ROAD, 3.0
    least = _least_travel(road)
    limit = 1.002 * least
    first = _design(road, limit, k_se=k_se, max_rounds=0)
    nl = first.nonlinear
    # the premise: the model meets the limit, the SDE exceeds it at estimate + k_se SE,
    # and the documented tightened limit lies below the least travel in the bounds
    assert first.responses.travel_rms[0] <= limit * (1 + 1e-7)
    upper = nl.travel_rms[0] + k_se * nl.travel_rms_se[0]
    assert upper > limit
    tightened = first.responses.travel_rms[0] * limit / upper
    assert tightened < least
    d = _design(road, limit, k_se=k_se, max_rounds=4)
    assert "nothing in the bounds meets the limits tightened" in d.message, d.message
    assert not d.feasible and not d.verified and not d.converged
    # INFEASIBLE where the model designed on can show that no design passes; the tangent
    # model cannot (its error on the nonlinear car changes with the design): STALLED
    tangent_caveat = "model='equivalent'" in d.message
    assert d.status == (Status.STALLED if tangent_caveat else Status.INFEASIBLE)
    # the last simulated design is returned, with its check: round 0's
    assert d.rounds == 0 and (d.V_20, d.C) == (first.V_20, first.C)
    assert d.nonlinear.travel_rms[0] + k_se * d.nonlinear.travel_rms_se[0] > limit
    assert d.binding.startswith("travel_rms at 285 kg"), d.binding


def _first_round_that_tightens(k_se):
    """The first limit of a few just above the least travel where round 0's SDE exceeds
    the limit and the documented rule, even one SE tighter, still leaves a design in
    the bounds (which limit that is depends on the SDE's estimates): (limit, result)."""
    least = _least_travel(ROAD)
    for fac in (1.06, 1.07, 1.08, 1.09, 1.10):
        limit = fac * least
        first = _design(ROAD, limit, k_se=k_se, max_rounds=0)
        est, se = first.nonlinear.travel_rms[0], first.nonlinear.travel_rms_se[0]
        model = first.responses.travel_rms[0]
        if est + k_se * se > limit and model * limit / (est + (k_se + 1) * se) > least:
            return limit, first
    pytest.fail("no limit in 1.06 .. 1.10 x the least travel has an SDE excess that tightens")


def test_a_re_solve_meets_the_limit_tightened_by_the_documented_rule():
    k_se = 1.0
    limit, first = _first_round_that_tightens(k_se)
    nl = first.nonlinear
    est, se = nl.travel_rms[0], nl.travel_rms_se[0]
    # the premise: travel is active on the model, and the SDE exceeds the limit
    assert "travel_rms[0]" in first.active and not first.verified
    rule = first.responses.travel_rms[0] * limit / (est + k_se * se)
    second = _design(ROAD, limit, k_se=k_se, max_rounds=1)
    assert second.rounds == 1 and "travel_rms[0]" in second.active, second.message
    travel = second.responses.travel_rms[0]
    # at least as tight as the documented rule, and within one more SE of it (the code
    # adds half an SE of margin so that the next round lands inside the limit)
    assert travel <= rule * (1 + 1e-7)
    assert travel >= first.responses.travel_rms[0] * limit / (est + (k_se + 1) * se)
    assert second.verified == bool(
        second.nonlinear.travel_rms[0] + k_se * second.nonlinear.travel_rms_se[0] <= limit
    )
