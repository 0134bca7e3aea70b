"""design_hardware's verification step: `VERIFY_DT` where it resolves the paths, a shorter
step where a stop impact is too stiff for it (the impact check of `_step_resolves`)."""

import math

import numpy as np
import pytest

import jaxsusp
from jaxsusp.optimise.hardware_design import VERIFY_DT, design_hardware

CAR = jaxsusp.QuarterCar.paper_table1()
KW = dict(objective="acc_rms", travel_limit=0.02, V_20_bounds=(2e-3, 1.5e-2),
          C_bounds=(1e-9, 1e-7), grid=6, model="tangent", verify_paths=8,
          verify_duration=3.0, verify_burn_in=1.0, max_rounds=0)  # fmt: skip


def _omega_h(d, contacts):
    """omega h at the peak stop force of the check (the wheel on the tyre and the stop)."""
    nl = d.nonlinear
    k_peak = 2.0 * math.sqrt(
        contacts.k_stop * float(np.max(nl.peak_stop_force)) / contacts.stop_length
    )
    return math.sqrt((CAR.k_t + k_peak) / CAR.m_u) * nl.dt


@pytest.mark.slow
def test_a_stiff_stop_impact_runs_again_at_a_shorter_step():
    # soft stops 6 mm away: 1 ms resolves them; stops 100 times stiffer: it does not
    soft = jaxsusp.nonlinear.Contacts(bump_travel=0.006, rebound_travel=0.006)
    d = design_hardware(CAR, [285.0], "C", 20.0, contacts=soft, **KW)
    assert d.nonlinear.dt == pytest.approx(VERIFY_DT) and np.max(d.nonlinear.peak_stop_force) > 0
    assert _omega_h(d, soft) <= 0.25
    stiff = jaxsusp.nonlinear.Contacts(bump_travel=0.006, rebound_travel=0.006, k_stop=2e7)
    d = design_hardware(CAR, [285.0], "C", 20.0, contacts=stiff, **KW)
    assert d.nonlinear.dt == pytest.approx(5e-4 * math.sqrt(2e5 / 2e7))
    assert np.all(d.nonlinear.ok) and _omega_h(d, stiff) <= 0.25
