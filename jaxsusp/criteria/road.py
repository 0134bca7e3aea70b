"""Random roads and ride comfort in physical units: ISO 8608 roads, ISO 2631-1 Wk, exact variances.

The road (ISO 8608) has the one-sided spatial displacement PSD

    Gd(n) = Gd(n0) (n / n0)^-w,   n0 = 0.1 cycles/m,  w = 2,

in m³ (= m² per cycle/m), with Gd(n0) the geometric mean of the class, 16e-6 m³
for class A and four times more for each class up to H. Driven at speed V (m/s),
the temporal frequency is f = V n (Hz), the one-sided temporal displacement PSD
is Gd(f / V) / V (m²/Hz) and the road *velocity* has the one-sided PSD

    G_v = (2 pi f)² Gd(f / V) / V = (2 pi n0)² Gd(n0) V     (m²/s² per Hz, all f > 0):

with w = 2 the road velocity is white noise. Its two-sided intensity (the W of
E[w(t) w(t + tau)] = W delta(tau)) is W = G_v / 2.

The linear quarter car (docs/model.md §2-§4, the air spring as a Zener element)
is written in state space with states ``x = (e, d, q, v_s, v_u)``: the suspension
extension e = z_s - z_u, the damper extension d of the Zener branch, the tyre
deflection q = z_u - z_r, and the two velocities. The road velocity enters
only q' = v_u - w, so the sprung-mass acceleration
``a_s = (-k_sv e - k_d (e - d)) / m_s`` is a plain output ``C x`` with no
feedthrough of the white noise and has a finite variance. The ISO 2631-1 Wk
weighting (8 states, four second-order sections in series) takes a_s as its
input. The stationary covariance P solves the continuous Lyapunov equation

    A P + P A^T + B W B^T = 0,

solved exactly (to rounding) block by block, because the car does not feel the
filter: the 5-state car block, the 8 x 5 coupling and the 8-state filter block are
each a Sylvester equation solved as a Kronecker-sum linear system
(25 + 40 + 64 unknowns, rather than 13² = 169 at once). Each variance
``C P C^T`` scales exactly with V Gd(n0), so for w = 2 the best design of any
of these measures does not depend on the road class or on the speed.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from .. import _xarray
from .._deprecate import deprecated_function
from .._jit import lazy_jit
from .._validate import check_positive, is_traced
from ..model.car import QuarterCar
from ..model.design import Design, check_design, padded_design, sanitise
from .lyapunov import _sylvester, lyapunov_block
from .wk import WK

N0 = 0.1
"""ISO 8608 reference spatial frequency n0, cycles/m."""

ROAD_CLASSES = {c: 16e-6 * 4.0**k for k, c in enumerate("ABCDEFGH")}
"""ISO 8608 classes -> Gd(n0) in m³ (geometric mean of the class, at n0 = 0.1 cycles/m, w = 2)."""

ROAD_CRITERIA = {
    "comfort_iso2631": "acc_wk_rms",
    "acceleration": "acc_rms",
    "travel": "travel_rms",
    "tyre_force": "tyre_force_rms",
    "tyre_load": "tyre_load_ratio",
}
"""Names accepted by `road_criterion` and `comfort_optimum`, and the `RoadResponse` field of each."""


class RoadResponse(NamedTuple):
    """Stationary RMS response to an ISO 8608 random road, SI units; each field has the batch shape."""

    acc_rms: jax.Array
    """Sprung-mass vertical acceleration, m/s²."""
    acc_wk_rms: jax.Array
    """The same, weighted by ISO 2631-1 Wk (the a_w of ISO 2631-1 for this body point), m/s²."""
    travel_rms: jax.Array
    """Suspension travel z_s - z_u, m."""
    tyre_force_rms: jax.Array
    """Dynamic tyre force k_t (z_r - z_u), N."""
    tyre_load_ratio: jax.Array
    """tyre_force_rms over the static wheel load (m_s + m_u) g, dimensionless."""
    to_xarray = _xarray.to_xarray


def _check_class(road_class) -> float:
    key = road_class.upper() if isinstance(road_class, str) else None
    if key not in ROAD_CLASSES:
        allowed = ", ".join(repr(c) for c in ROAD_CLASSES)
        raise ValueError(
            f"road_class must be one of the ISO 8608 classes {allowed}; got {road_class!r}"
        )
    return ROAD_CLASSES[key]


def road_psd(road_class: str, n):
    """One-sided spatial displacement PSD of an ISO 8608 road, Gd(n) = Gd(n0) (n0 / n)², in m³.

    Parameters
    ----------
    road_class
        one of ``"A"`` to ``"H"``.
    n
        spatial frequency, cycles/m, > 0.

    Returns
    -------
    out
        Gd(n) in m³, shaped like n.

    Raises
    ------
    ValueError
        for an unknown class (the message lists the classes) or n not in
        (0, inf); under jit such an n gives NaN.

    Examples
    --------
    >>> from jaxsusp import criteria
    >>> float(criteria.road_psd("C", 0.1))
    0.000256
    """
    gd0 = _check_class(road_class)
    check_positive("n", n)
    return _where_positive(n, lambda n: gd0 * (N0 / n) ** 2)


def road_velocity_psd(road_class: str, speed):
    """One-sided PSD of the road's vertical velocity at speed V, G_v = (2 pi n0)² Gd(n0) V.

    In (m/s)² per Hz, the same at every temporal frequency f > 0 (w = 2 makes the
    road velocity white). Its two-sided intensity, used in the Lyapunov equation,
    is half this.

    Parameters
    ----------
    road_class
        one of ``"A"`` to ``"H"``.
    speed
        vehicle speed V, m/s, > 0 (any shape).

    Returns
    -------
    out
        G_v in (m/s)²/Hz, shaped like speed.

    Raises
    ------
    ValueError
        for an unknown class or a speed not in (0, inf); under jit such a
        speed gives NaN.

    Examples
    --------
    >>> from jaxsusp import criteria
    >>> round(float(criteria.road_velocity_psd("B", 20.0)), 8)
    0.00050532
    """
    gd0 = _check_class(road_class)
    check_positive("speed", speed)
    return _where_positive(speed, lambda v: (2.0 * math.pi * N0) ** 2 * gd0 * v)


def _where_positive(x, f):
    # Under jit no eager check runs: a value outside (0, inf) gives NaN, never a number.
    # Concrete values are computed in NumPy (no eager JAX operation compiles per shape).
    xp = jnp if is_traced(x) else np
    x = xp.asarray(x, dtype=xp.float64)
    ok = xp.isfinite(x) & (x > 0)
    return jnp.asarray(xp.where(ok, f(xp.where(ok, x, 1.0)), xp.nan))


def _car_state_space(design: Design, m_s, k_s):
    """(A, B, outputs) of the quarter car for one design, SI, states (e, d, q, v_s, v_u)."""
    e1, e2, e3, e4 = design.eps1, design.eps2, design.eps3, design.eps4
    omega_s = jnp.sqrt(k_s / m_s)
    m_u = e1 * m_s
    k_t = k_s / e3
    k_sv = k_s / e2
    k_d = k_s - k_sv  # the Zener branch spring
    T = e4 / (omega_s * e2)  # eps4 = omega_s T eps2
    z = jnp.zeros(())
    one = jnp.ones(())
    c_acc = jnp.stack([-k_s / m_s, k_d / m_s, z, z, z])
    a = jnp.stack(
        [
            jnp.stack([z, z, z, one, -one]),
            jnp.stack([1.0 / T, -1.0 / T, z, z, z]),
            jnp.stack([z, z, z, z, one]),
            c_acc,
            jnp.stack([k_s / m_u, -k_d / m_u, -k_t / m_u, z, z]),
        ]
    )
    b = jnp.array([0.0, 0.0, -1.0, 0.0, 0.0])
    outputs = {
        "acc": c_acc,
        "travel": jnp.array([1.0, 0.0, 0.0, 0.0, 0.0]),
        "tyre": jnp.stack([z, z, k_t, z, z]),
    }
    return a, b, outputs, m_u


def _system(design, car, g_v):
    """Scaled system of one design: (A11, A21, A22, Q11, outputs, omega_s, m_u); time in 1/omega_s."""
    m_s = jnp.asarray(car.m_s, dtype=float)
    k_s = jnp.asarray(car.k_s, dtype=float)
    a_c, b_c, out, m_u = _car_state_space(design, m_s, k_s)
    a_f, b_f, c_f, d_f = (jnp.asarray(x) for x in WK)
    # Time in units of 1/omega_s keeps the Kronecker systems' entries O(1..100).
    omega_s = jnp.sqrt(k_s / m_s)
    w = 0.5 * g_v  # two-sided intensity of the white road velocity
    a21 = jnp.outer(b_f, out["acc"])
    q11 = jnp.outer(b_c, b_c) * (w / omega_s)
    pad = jnp.zeros(a_f.shape[0])
    outputs = {
        "acc": jnp.concatenate([out["acc"], pad]),
        "wk": jnp.concatenate([d_f * out["acc"], c_f]),
        "travel": jnp.concatenate([out["travel"], pad]),
        "tyre": jnp.concatenate([out["tyre"], pad]),
    }
    return a_c / omega_s, a21 / omega_s, a_f / omega_s, q11, outputs, m_u


def _covariance(design, car, g_v):
    """(state covariance P, outputs, m_u, ok) of one scalar design on the PSD g_v."""
    design, ok = sanitise(design)
    ok = ok & (g_v > 0) & jnp.isfinite(g_v)
    g_v = jnp.where(ok, g_v, 1.0)
    a11, a21, a22, q11, out, m_u = _system(design, car, g_v)
    return lyapunov_block(a11, a21, a22, q11), out, m_u, ok


def traced_road_field(design, car, g_v, field_index):
    """One `RoadResponse` field of one scalar design, for a caller that traces it into its
    own program (an optimiser over eps4, say), computing that field only.

    Parameters
    ----------
    design
        a `Design` with scalar (possibly traced) fields.
    car
        the `QuarterCar` giving m_s, k_s and g.
    g_v
        the one-sided road velocity PSD, (m/s)²/Hz (`road_velocity_psd`), scalar.
    field_index
        the position of the field in ``RoadResponse._fields`` (may be traced, so that
        every field shares one compiled program); `criterion_field` names the field
        of a criterion.

    Returns
    -------
    jax.Array
        the field's value (SI units), scalar; NaN for an invalid design or PSD.

    Examples
    --------
    >>> import jax, jaxsusp
    >>> car = jaxsusp.QuarterCar.paper_table1()
    >>> k = RoadResponse._fields.index("acc_wk_rms")
    >>> g_v = road_velocity_psd("B", 20.0)
    >>> round(float(jax.jit(traced_road_field)(car.design(8e6), car, g_v, k)), 3)
    1.239
    """
    p, out, m_u, ok = _covariance(design, car, g_v)
    rows = jnp.stack([out[k] for k in ("acc", "wk", "travel", "tyre", "tyre")])
    scale = jnp.stack([1.0, 1.0, 1.0, 1.0, 1.0 / ((car.m_s + m_u) * car.g)])
    c = rows[field_index]
    return jnp.where(ok, jnp.sqrt(c @ p @ c) * scale[field_index], jnp.nan)


def _response_one(design, car, g_v):
    """RoadResponse for one scalar design and one velocity PSD g_v (one-sided, m²/s²/Hz)."""
    p, out, m_u, ok = _covariance(design, car, g_v)

    def rms(name):
        c = out[name]
        return jnp.sqrt(c @ p @ c)

    tyre = rms("tyre")
    vals = RoadResponse(
        acc_rms=rms("acc"),
        acc_wk_rms=rms("wk"),
        travel_rms=rms("travel"),
        tyre_force_rms=tyre,
        tyre_load_ratio=tyre / ((car.m_s + m_u) * car.g),
    )
    return RoadResponse(*(jnp.where(ok, v, jnp.nan) for v in vals))


class _CarScales(NamedTuple):
    """What the road programs read of a car (m_s kg, k_s N/m, g m/s²), and nothing else: one
    compiled program then serves every car, a tabulated spring's too (whose table is part
    of a `QuarterCar`'s PyTree structure)."""

    m_s: jax.Array
    k_s: jax.Array
    g: jax.Array


def _scales(car) -> _CarScales:
    return _CarScales(*(jnp.asarray(x, dtype=float) for x in (car.m_s, car.k_s, car.g)))


@lazy_jit()
def _road_response(design, car, g_v):
    leaves = [jnp.asarray(x, dtype=float) for x in (*_fields(design), g_v)]
    shape = jnp.broadcast_shapes(*(x.shape for x in leaves))
    flat = [jnp.broadcast_to(x, shape).reshape(-1) for x in leaves]
    out = jax.vmap(_response_one, in_axes=(0, None, 0))(Design(*flat[:4]), car, flat[4])
    return RoadResponse(*(x.reshape(shape) for x in out))


def _fields(design):
    return (design.eps1, design.eps2, design.eps3, design.eps4)


def road_response(design: Design, car: QuarterCar, road_class: str, speed) -> RoadResponse:
    """Exact stationary RMS response of a dimensionless design on an ISO 8608 road at speed V.

    The design is put in SI units with the car's m_s and k_s (so omega_s =
    sqrt(k_s / m_s)): m_u = eps1 m_s, k_t = k_s / eps3, static spring
    k_sv = k_s / eps2, relaxation time T = eps4 / (omega_s eps2). The car's own
    m_u, k_t and reservoir are not used. Each variance is ``C P C^T`` with P
    from the Lyapunov equation (see the module doc): exact, with no frequency grid.

    Parameters
    ----------
    design
        a `Design`; scalar fields or broadcastable arrays of batch shape B.
    car
        the `QuarterCar` giving m_s, k_s and g.
    road_class
        ISO 8608 class, ``"A"`` (best) to ``"H"`` (worst).
    speed
        V in m/s, > 0; broadcast with the design's fields.

    Returns
    -------
    RoadResponse
        `RoadResponse` (acc_rms m/s², acc_wk_rms m/s², travel_rms m,
        tyre_force_rms N, tyre_load_ratio), each of shape broadcast(B, speed).

    Raises
    ------
    ValueError
        for an unknown road class (the message lists A..H), a
    non-positive speed, or an out-of-range design field (outside jit; under
    jit an invalid design or speed gives NaN).

    Works under `jax.jit`, `jax.vmap` and `jax.grad`.

    Examples
    --------
    >>> import jaxsusp
    >>> from jaxsusp import criteria
    >>> car = jaxsusp.QuarterCar.paper_table1()
    >>> r = criteria.road_response(car.design(8e6), car, "B", 20.0)
    >>> round(float(r.acc_wk_rms), 3)
    1.239
    """
    design = check_design(design)
    if not isinstance(design, Design):
        raise TypeError(f"design must be a Design, got {type(design).__name__}")
    design, g_v, restore = padded_design(design, road_velocity_psd(road_class, speed))
    return restore(_road_response(design, _scales(car), g_v))


STATES = ("e", "d", "q", "v_s", "v_u")
"""The linear car's states in `road_state_covariance`: suspension extension e = z_s - z_u (m),
the Zener damper's extension d (m), tyre deflection q = z_u - z (m), v_s and v_u (m/s)."""


def _car_covariance(design, car, g_v):
    """(5 x 5 covariance of the car's states, ok) of one scalar design on the PSD g_v."""
    design, ok = sanitise(design)
    ok = ok & (g_v > 0) & jnp.isfinite(g_v)
    g_v = jnp.where(ok, g_v, 1.0)
    a11, _, _, q11, _, _ = _system(design, car, g_v)
    p = _sylvester(a11, a11, -q11)
    return jnp.where(ok, 0.5 * (p + p.T), jnp.nan), ok


@lazy_jit()
def _state_covariance(design, car, g_v):
    leaves = [jnp.asarray(x, dtype=float) for x in (*_fields(design), g_v)]
    shape = jnp.broadcast_shapes(*(x.shape for x in leaves))
    flat = [jnp.broadcast_to(x, shape).reshape(-1) for x in leaves]
    p, _ = jax.vmap(_car_covariance, in_axes=(0, None, 0))(Design(*flat[:4]), car, flat[4])
    return p.reshape(shape + (5, 5))


def road_state_covariance(design: Design, car: QuarterCar, road_class: str, speed):
    """Stationary covariance of the linear car's five states on an ISO 8608 road, SI units.

    The car block ``P11`` of the Lyapunov equation of docs/model.md §9,
    ``A P + P A^T + B W B^T = 0`` with ``W = G_v / 2``, for the states `STATES`
    ``(e, d, q, v_s, v_u)``: suspension extension, the Zener damper's extension,
    tyre deflection and the two velocities (the same SI model as `road_response`;
    the Wk filter is not needed for it and not solved). Any linear output ``c x``
    of the car has the variance ``c P c``: for example the pressure difference
    across the orifice (docs/nonlinear.md, "Equivalent linearisation").

    Parameters
    ----------
    design
        a `Design`; scalar fields or broadcastable arrays of batch shape B.
    car
        the `QuarterCar` giving m_s, k_s and g.
    road_class
        ISO 8608 class, ``"A"`` to ``"H"``.
    speed
        V in m/s, > 0; broadcast with the design's fields.

    Returns
    -------
    jax.Array
        shape ``broadcast(B, speed) + (5, 5)``: m² for the displacements, m²/s² for
        the velocities, m²/s across them. NaN for an invalid design or speed under jit.

    Raises
    ------
    ValueError
        as `road_response`.

    Works under `jax.jit`, `jax.vmap` and `jax.grad`.

    Examples
    --------
    >>> import jaxsusp
    >>> from jaxsusp.criteria import road_response, road_state_covariance
    >>> car = jaxsusp.QuarterCar.paper_table1()
    >>> p = road_state_covariance(car.design(8e6), car, "B", 20.0)
    >>> r = road_response(car.design(8e6), car, "B", 20.0)
    >>> bool(abs(float(p[0, 0]) ** 0.5 / float(r.travel_rms) - 1) < 1e-12)
    True
    """
    design = check_design(design)
    if not isinstance(design, Design):
        raise TypeError(f"design must be a Design, got {type(design).__name__}")
    design, g_v, restore = padded_design(design, road_velocity_psd(road_class, speed))
    return restore(_state_covariance(design, _scales(car), g_v))


def _random_road_response(car: QuarterCar, R_F, road_class: str, speed) -> RoadResponse:
    check_positive("R_F", R_F)
    return road_response(car.design(R_F), car, road_class, speed)


random_road_response = deprecated_function(
    _random_road_response,
    "jaxsusp.criteria.random_road_response",
    "jaxsusp.criteria.road_response",
    " of the car's own design: road_response(car.design(R_F), car, road_class, speed)",
)


def criterion_field(name: str) -> str:
    """The `RoadResponse` field of the road criterion ``name`` (`ROAD_CRITERIA`).

    Raises
    ------
    ValueError
        for a name not in `ROAD_CRITERIA` (the message lists them).

    Examples
    --------
    >>> criterion_field("comfort_iso2631")
    'acc_wk_rms'
    """
    if name not in ROAD_CRITERIA:
        allowed = ", ".join(repr(c) for c in ROAD_CRITERIA)
        raise ValueError(f"name must be one of {allowed}; got {name!r}")
    return ROAD_CRITERIA[name]


def road_criterion(name: str, car: QuarterCar, road_class: str, speed):
    """A criterion ``f(design) -> scalar`` for optimisers and sweeps, in SI units.

    Names (and the `RoadResponse` field returned): ``"comfort_iso2631"``
    (acc_wk_rms, m/s²), ``"acceleration"`` (acc_rms, m/s²), ``"travel"``
    (travel_rms, m), ``"tyre_force"`` (tyre_force_rms, N), ``"tyre_load"``
    (tyre_load_ratio). The function is jitted, differentiable, accepts batched
    fields (returning the batch shape) and returns NaN for an invalid design.

    Raises
    ------
    ValueError
        for an unknown name, road class or a non-positive speed.

    Examples
    --------
    >>> import jaxsusp
    >>> from jaxsusp import criteria
    >>> car = jaxsusp.QuarterCar.paper_table1()
    >>> f = criteria.road_criterion("comfort_iso2631", car, "B", 20.0)
    >>> round(float(f(car.design(8e6))), 3)
    1.239
    """
    field = criterion_field(name)
    g_v = road_velocity_psd(road_class, speed)
    if jnp.ndim(g_v) != 0:
        raise ValueError(f"speed must be a scalar for road_criterion; got shape {jnp.shape(g_v)}")

    def criterion(design):
        return getattr(_road_response(design, car, g_v), field)

    return criterion
