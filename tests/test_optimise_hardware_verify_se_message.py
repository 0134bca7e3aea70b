"""design_hardware's message on the SDE standard errors says what the check's fields say.

The verification appends "the SDE standard errors exceed 1 % of the limit (...)" only
where some limit's standard error is above 1 % of that limit. The reference is the
result's own `NonlinearCheck` fields (``travel_rms_se``, ``tyre_load_ratio_se``) against
the limits passed in: a generous travel limit (about ten times the travel RMS of class
B at 20 m/s on the Table 1 car) makes every standard error far below 1 % of it, so the
design is verified and the message must not claim otherwise.
"""

import numpy as np
import pytest

import jaxsusp
from jaxsusp.optimise.hardware_design import design_hardware

CAR = jaxsusp.QuarterCar.paper_table1()
TRAVEL = 0.05  # m
KW = dict(objective="acc_rms", travel_limit=TRAVEL, V_20_bounds=(2e-3, 1.5e-2),
          C_bounds=(1e-9, 1e-7), grid=6, model="tangent", verify_paths=8,
          verify_duration=3.0, verify_burn_in=1.0, max_rounds=0)  # fmt: skip


@pytest.mark.slow
def test_small_standard_errors_are_not_reported_as_too_large():
    d = design_hardware(CAR, [285.0], "B", 20.0, **KW)
    nl = d.nonlinear
    # the premise: the SDE estimate is far inside the limit, its SE below 1 % of it
    assert np.all(nl.ok) and np.all(nl.travel_rms + 2.0 * nl.travel_rms_se <= 0.5 * TRAVEL), nl
    assert np.all(nl.travel_rms_se <= 0.01 * TRAVEL), nl.travel_rms_se
    assert d.verified and d.converged and d.status == jaxsusp.Status.OK, d.message
    assert "verified on the nonlinear car" in d.message
    assert "standard errors exceed" not in d.message, d.message
