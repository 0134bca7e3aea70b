"""`jaxsusp.HardwareDesign` built from its required fields only: no SDE check, not verified.

The result type is public (``jaxsusp.HardwareDesign``, a NamedTuple, so it can be built
directly, e.g. to tabulate designs found elsewhere). Its documentation says that
``verified`` "is True only when the SDE check ran and every limit held", and ``nonlinear``
(the SDE check) is None when there was none. A record that names no check must then
default to not verified; ``status`` defaults to OK, consistent with ``converged``.
"""

import math

from jaxsusp import HardwareDesign, Status

REQUIRED = dict(
    V_20=5e-3, C=2e-8, R_F=1e7, responses=None, objective=1.0, active=(), converged=True,
    on_bound=(), feasible=True, message="", least_travel_rms=math.nan, volume_ratio=2.0,
    plausible=True,
)  # fmt: skip


def test_a_design_record_without_an_sde_check_is_not_verified():
    # every field without a default is given, nothing else
    assert set(REQUIRED) == set(HardwareDesign._fields) - set(HardwareDesign._field_defaults)
    d = HardwareDesign(**REQUIRED)
    assert d.nonlinear is None
    assert d.verified is False
    assert d.status == Status.OK and d.converged
    assert "verified=False" in repr(d)
