"""design_hardware's verification step when ``verify_dt`` is None: the documented 1 ms.

Documented (``verify_dt``): "None: the step the 1 % SE target needs, 1 ms (its bias for
the linear control car is 0.09 % of the RMS values on the datasheet car, 0.94 % at
2 ms), kept when every case is ok, the step's bias is below 0.25 % and every stop impact
is resolved ...; otherwise run again at 0.5 ms ... ``nonlinear.dt`` is the step used."
Without end stops, on the Table 1 car at class B and 20 m/s (a smooth case: the bias at
1 ms is far below 0.25 %), the step used must be 1 ms, and an explicit ``verify_dt=1e-3``
must give the same check. (`tests/test_optimise_hardware_verify_step.py` compares the step
with the module constant `VERIFY_DT`, so it cannot see that constant change.) The
settings are those of tests/test_optimise_hardware_verify_se_message.py.
"""

import numpy as np
import pytest

import jaxsusp
from jaxsusp.optimise.hardware_design import design_hardware

CAR = jaxsusp.QuarterCar.paper_table1()
KW = dict(objective="acc_rms", travel_limit=0.05, V_20_bounds=(2e-3, 1.5e-2),
          C_bounds=(1e-9, 1e-7), grid=6, model="tangent", verify_paths=8,
          verify_duration=3.0, verify_burn_in=1.0, max_rounds=0)  # fmt: skip


@pytest.mark.slow
def test_the_default_verification_step_is_one_millisecond():
    d = design_hardware(CAR, [285.0], "B", 20.0, **KW)
    assert d.nonlinear is not None and np.all(d.nonlinear.ok), d.message
    assert d.nonlinear.dt == 1e-3, d.nonlinear.dt
    explicit = design_hardware(CAR, [285.0], "B", 20.0, verify_dt=1e-3, **KW)
    assert explicit.nonlinear.dt == 1e-3
    for name in ("acc_rms", "travel_rms", "travel_rms_se", "tyre_load_ratio"):
        a, b = np.asarray(getattr(d.nonlinear, name)), np.asarray(getattr(explicit.nonlinear, name))
        assert np.array_equal(a, b), name
