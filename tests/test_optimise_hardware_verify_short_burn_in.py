"""design_hardware's default verification step with a burn-in shorter than 2 ms.

Documented (``verify_dt``): the step lies in (0, verify_burn_in); None gives 1 ms, or
"half of ``verify_burn_in`` when that is shorter than 2 ms". With a burn-in of 1 ms (allowed:
any burn-in in (0, verify_duration)) the default step must be 0.5 ms, inside (0, burn-in),
and the check must run (a step equal to the burn-in is refused by `simulate_road`).
"""

import numpy as np
import pytest

import jaxsusp
from jaxsusp.optimise.hardware_design import design_hardware

CAR = jaxsusp.QuarterCar.paper_table1()
KW = dict(objective="acc_rms", travel_limit=0.05, V_20_bounds=(2e-3, 1.5e-2),
          C_bounds=(1e-9, 1e-7), grid=6, model="tangent", verify_paths=8,
          verify_duration=1.0, max_rounds=0)  # fmt: skip


@pytest.mark.slow
def test_a_burn_in_under_two_milliseconds_halves_the_default_step():
    d = design_hardware(CAR, [285.0], "B", 20.0, verify_burn_in=1e-3, **KW)
    assert d.nonlinear is not None and np.all(d.nonlinear.ok), d.message
    assert d.nonlinear.dt == 0.5e-3 and d.nonlinear.dt < d.nonlinear.burn_in
    assert d.nonlinear.burn_in == 1e-3
