"""The nonlinear quarter car's vector field on scaled states (docs/model.md §7).

States ``z_s, v_s, z_u, v_u, P_1, P_2`` (positions from static equilibrium, up
positive). Internally the air is carried as the spring's air mass ``m_1``, with
``m_2 = M - m_1`` for the fixed total ``M``: ``dm_1/dt = -G`` is the pressure
equation of docs/model.md §7 rewritten exactly (``m_1 = rho_0 (P_1/P_0)^(1/n) V_1``),
so the air mass is conserved by construction and the pressures are recovered as
``P_1 = P_0 (m_1 / (rho_0 V_1))^n``, ``P_2 = P_0 (m_2 / (rho_0 V_20))^n``.
States are scaled (positions by a length ``L``, the road amplitude, velocities
by ``L omega_s``, the air mass by ``C_2 k_v1 L / A_0``) so one scalar rtol/atol
fits all of them. The spring's geometry enters only through ``A(h)`` (m²) and
``V_1(h)`` (m³), the car's ``area`` and ``volume`` laws.

Every solve uses ``throw=False``; each case carries its diffrax result and an
event stops a case whose volume, area or pressure became non-positive.
"""

from __future__ import annotations

from typing import NamedTuple

import diffrax
import jax
import jax.numpy as jnp
import numpy as np

from .._validate import as_array, check_positive, is_traced
from .contacts import _stop_force, _tyre_force
from .orifice import _flow


class _Scales(NamedTuple):
    L: jax.Array  # m
    mc: jax.Array  # kg
    w: jax.Array  # rad/s


def _scales(car, L):
    L = jnp.where(L > 0, L, 1e-3)
    return _Scales(L, car.C_2 * car.k_v1 * L / car.A_0, car.omega_s)


def _area(car, h):
    """Effective area A(h), m², at spring height h (m): the car's law (docs/model.md §7)."""
    return car.area(h)


def _volume(car, h):
    """Spring volume V_1(h), m³, at spring height h (m): the car's law (docs/model.md §7)."""
    return car.volume(h)


def _physical(car, sc, y):
    """Physical quantities from the scaled state y = (z_s, v_s, z_u, v_u, m_1 - m_10)."""
    z_s, z_u = sc.L * y[0], sc.L * y[2]
    x = z_s - z_u
    h = car.h_0 + x
    rho0 = car.P_0 / (car.R * car.T_0)
    m10, m20 = rho0 * car.V_10, rho0 * car.V_20
    dm = sc.mc * y[4]
    V_1 = _volume(car, h)
    A = _area(car, h)
    dV = V_1 - _volume(car, car.h_0)
    dA = A - _area(car, car.h_0)
    valid = (V_1 > 0) & (A > 0) & (m10 + dm > 0) & (m20 - dm > 0)
    for i in range(y.shape[0]):  # elementwise, not a reduction: it fuses with the rest
        valid = valid & jnp.isfinite(y[i])
    # Guards keep the right-hand side finite; the event then stops an invalid case.
    r1 = jnp.where(valid, dm / m10, 0.0)
    r2 = jnp.where(valid, -dm / m20, 0.0)
    rv = jnp.where(valid, dV / car.V_10, 0.0)
    p_1 = car.P_0 * jnp.expm1(car.n * (jnp.log1p(r1) - jnp.log1p(rv)))
    p_2 = car.P_0 * jnp.expm1(car.n * jnp.log1p(r2))
    # F_as - m_s g, with the identically zero (P_0 - P_A) A_0 - m_s g left out.
    force = p_1 * A + (car.P_0 - car.P_A) * dA
    return dict(p_1=p_1, p_2=p_2, force=force, V_1=V_1, valid=valid)


def _flow_of(car, orifice, p_1, p_2):
    return _flow(
        car.P_0 + p_1, car.P_0 + p_2, orifice, car.T_0, car.P_0, car.n, car.rho_ANR, car.T_ANR
    )


def _vector_field(t, y, args):
    """Scaled time derivative. After the 5 states come, when present, the 4 first-harmonic
    quadratures and (with a unilateral tyre) the time off the ground, s."""
    car, orifice, road, sc, omega = args[:5]
    contacts = args[5] if len(args) > 5 else None
    off_state = contacts is not None and contacts.unilateral_tyre
    q = _physical(car, sc, y)
    G = _flow_of(car, orifice, q["p_1"], q["p_2"])
    tyre, off = _tyre_force(car, contacts, car.k_t * (road(t) - sc.L * y[2]))
    stop = _stop_force(contacts, sc.L * (y[0] - y[2]))
    a_s = (q["force"] + stop) / car.m_s
    a_u = (-q["force"] - stop + tyre) / car.m_u
    dy = jnp.stack([sc.w * y[1], a_s / (sc.L * sc.w), sc.w * y[3], a_u / (sc.L * sc.w), -G / sc.mc])
    if y.shape[0] - off_state > 5:  # first-harmonic quadratures of z_s/L and z_u/L
        s, c = jnp.sin(omega * t), jnp.cos(omega * t)
        dy = jnp.concatenate([dy, omega * jnp.stack([y[0] * s, y[0] * c, y[2] * s, y[2] * c])])
    if off_state:
        dy = jnp.concatenate([dy, off[None]])
    return dy


def _event(t, y, args, **kwargs):
    car, _, _, sc, _ = args[:5]
    return ~_physical(car, sc, y)["valid"]


def _in_phase(field):
    """``field(t, y, args)`` in the phase ``s = t / T`` of the period ``T = args[-1]``.

    A solve of one period is then the period map over the constant interval [0, 1]
    with a first step of a fixed fraction of the period: diffrax checks
    ``(t1 - t0) dt0 >= 0`` when it traces the program, not at run time.
    """

    def phase_field(s, y, args):
        period = args[-1]
        return period * field(period * s, y, args[:-1])

    return phase_field


_phase_field = _in_phase(_vector_field)


def _solve(car, orifice, road, sc, omega, y0, t0, t1, saveat, dt0, cfg, adjoint=None, period=None):
    """One diffrax solve of the scaled field; ``throw=False``, the event stops bad states.

    With ``period`` T, t0, t1 and dt0 are phases ``t / T`` (plain floats, see `_in_phase`).
    """
    rtol, atol = _safe_tolerances(cfg)
    kwargs = {} if adjoint is None else dict(adjoint=adjoint)
    field, args = _vector_field, (car, orifice, road, sc, omega, cfg.get("contacts"))
    if period is not None:
        field, args = _phase_field, args + (period,)
    return diffrax.diffeqsolve(
        diffrax.ODETerm(field),
        cfg["solver"],
        t0,
        t1,
        dt0,
        y0,
        args=args,
        saveat=saveat,
        stepsize_controller=diffrax.PIDController(rtol=rtol, atol=atol),
        event=diffrax.Event(_event),
        max_steps=cfg["max_steps"],
        throw=False,
        **kwargs,
    )


def _safe_tolerances(cfg):
    """Tolerances for the solver: traced invalid ones are replaced (the output is NaN'd)."""
    rtol, atol = cfg["rtol"], cfg["atol"]
    if is_traced(rtol, atol):
        good = _cfg_valid(cfg)
        return jnp.where(good, rtol, 1e-8), jnp.where(good, atol, 1e-8)
    return rtol, atol


def _cfg_valid(cfg):
    """True when the (possibly traced) tolerances are finite and > 0."""
    r, a = jnp.asarray(cfg["rtol"], float), jnp.asarray(cfg["atol"], float)
    return (r > 0) & (a > 0) & jnp.isfinite(r) & jnp.isfinite(a)


def _cfg(solver, rtol, atol, max_steps):
    """Solver settings; concrete tolerances are checked here, traced ones by `_cfg_valid`."""
    check_positive("rtol", rtol)
    check_positive("atol", atol)
    if int(max_steps) < 1:
        raise ValueError(f"max_steps must be an integer >= 1; got {max_steps!r}")
    return dict(
        solver=diffrax.Dopri8() if solver is None else solver,
        rtol=rtol if is_traced(rtol) else float(rtol),
        atol=atol if is_traced(atol) else float(atol),
        max_steps=int(max_steps),
    )


# Numeric settings that the compiled programs take as runtime values, not as constants.
_RUNTIME = {"rtol": float, "atol": float, "tol": float, "max_periods": int}


def _runtime(cfg):
    """``cfg`` for a compiled program: its tolerances and period cap as arrays.

    They are then inputs of the program instead of constants folded into it, so a
    call with other tolerances reuses the compiled program. So are the travels,
    stiffness and length of the end stops in ``contacts``. The solver, ``max_steps``
    (it sizes the solver's buffers), ``start`` and whether there are contacts and a
    unilateral tyre stay static.
    """
    out = {k: (as_array(v, _RUNTIME[k]) if k in _RUNTIME else v) for k, v in cfg.items()}
    if out.get("contacts") is not None:
        out["contacts"] = jax.tree_util.tree_map(lambda v: as_array(v, float), out["contacts"])
    return out


def _air_mass(car, z_s, z_u, P_1, P_2):
    """m_1 + m_2, kg, with m_i = (P_0 / (R T_0)) (P_i / P_0)^(1/n) V_i (docs/model.md §7)."""
    rho0 = car.P_0 / (car.R * car.T_0)
    V_1 = _volume(car, car.h_0 + z_s - z_u)
    return rho0 * ((P_1 / car.P_0) ** (1 / car.n) * V_1 + (P_2 / car.P_0) ** (1 / car.n) * car.V_20)


def _nan_unless(ok, tree):
    """Replace every float leaf of `tree` by NaN where ``ok`` is False (the jit-side contract)."""

    def f(x):
        x = jnp.asarray(x)
        if not jnp.issubdtype(x.dtype, jnp.inexact):
            return x
        o = jnp.reshape(ok, jnp.shape(ok) + (1,) * (x.ndim - jnp.ndim(ok)))
        return jnp.where(o, x, jnp.nan)

    return jax.tree_util.tree_map(f, tree)


def _concrete(x):
    return np.asarray(x, dtype=np.float64)
