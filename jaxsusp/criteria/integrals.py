"""Exact RMS criteria U, Phi, gamma of the linear model (docs/model.md §6).

Each transmissibility is |F(i r)| with F = A/Q a rational function whose
poles s_k (the roots of Q, degree 5, or 4 for the conventional baseline) all lie
in the open left half-plane. With simple poles,

    F(s) = d + sum_k rho_k / (s - s_k),    rho_k = A(s_k) / Q'(s_k),

and, with L_k = ∫ dr / (i r - s_k) = -i log((i r2 - s_k) / (i r1 - s_k)) (exact:
i r - s_k stays in the right half-plane, so the principal log has no cut to cross),

    ∫ |F|² dr = d² (r2 - r1) + 2 d Re sum_k rho_k L_k
                + Re sum_kj rho_k conj(rho_j) (L_k + conj L_j) / -(s_k + conj s_j).

This is exact for any finite range, and for r2 = inf when d = 0. The modal
residues rho_k stay of order one even for lightly damped poles, so nothing large
cancels; the only error is rounding in the roots.

Two layouts compute the same sums. A batch of ``WIDE_BATCH`` (4096) designs or more
takes the wide one (`_integrals_wide`): roots certified to 1e-10 abs(Re s_k) by
`poly_roots`' Bairstow factorisation (companion-matrix eigenvalues only for the
designs it cannot certify), then real arithmetic on one array per pole, which the
CPU compiler vectorises over the batch. Both steps run block by block of
`jaxsusp._jit.BLOCK_WIDTH` designs (`blocked_map`), so that their few hundred
intermediate arrays stay in cache instead of going to memory and back; the fallback
sees the whole batch. A single design or a smaller batch, and the
optimisers' kernels, take the compact one (`_integrals_one`, complex arrays over
the poles, eigenvalue roots polished by Newton steps): far less to trace and
compile, for work that takes microseconds either way. Logs and arguments are taken
in real arithmetic (vectorised atan2 and log1p), never by scalar library calls.
"""

from __future__ import annotations

import functools
from typing import NamedTuple

import jax
import jax.numpy as jnp

from .._cache import first_call_notice
from .._jit import blocked_map, lazy_jit
from .._validate import check_range, is_traced
from ..model.design import broadcast_design, check_design, padded_design, sanitise
from ..model.polynomials import WIDE_BATCH, polyder, polynomials, polyval, traced_poly_roots


class RMS(NamedTuple):
    """RMS criteria over a frequency range; each field has the design's batch shape."""

    U: jax.Array
    """Ride: sqrt(mean of u²), u = sprung-mass acceleration / (omega_s² Z)."""
    Phi: jax.Array
    """Wheel travel: sqrt(mean of eta²)."""
    gamma: jax.Array
    """Handling: sqrt(mean of tau²), tau = dynamic tyre force / (k_t Z)."""


class SquaredIntegrals(NamedTuple):
    """The integrals over r of u², eta² and tau² (not divided by the range)."""

    u2: jax.Array
    eta2: jax.Array
    tau2: jax.Array


_ATAN_P = (
    -8.750608600031904122785e-1,
    -1.615753718733365076637e1,
    -7.500855792314704667340e1,
    -1.228866684490136173410e2,
    -6.485021904942025371773e1,
)
_ATAN_Q = (
    2.485846490142306297962e1,
    1.650270098316988542046e2,
    4.328810604912902668951e2,
    4.853903996359136964868e2,
    1.945506571482613964425e2,
)


def _atan_unit(t):
    """arctan(t) for abs(t) <= 1, to about 1 ulp (Cephes' rational approximation).

    XLA's CPU arctan calls scalar libm; this one vectorises.
    """
    big = jnp.abs(t) > 0.66
    x = jnp.where(big, (jnp.abs(t) - 1.0) / (jnp.abs(t) + 1.0), t)
    z = x * x
    num = ((((_ATAN_P[0] * z + _ATAN_P[1]) * z + _ATAN_P[2]) * z + _ATAN_P[3]) * z) + _ATAN_P[4]
    den = (((((z + _ATAN_Q[0]) * z + _ATAN_Q[1]) * z + _ATAN_Q[2]) * z + _ATAN_Q[3]) * z) + _ATAN_Q[
        4
    ]
    y = x + x * z * num / den
    y = jnp.where(big, 0.25 * jnp.pi + (y + 0.5 * 6.123233995736765886130e-17), y)
    return jnp.where(big & (t < 0), -y, y)


def _atan2_upper(y, x):
    """atan2(y, x) in (0, pi) for y > 0, by one `_atan_unit`."""
    steep = jnp.abs(x) <= y
    a = _atan_unit(jnp.where(steep, x / y, y / x))
    return jnp.where(steep, 0.5 * jnp.pi - a, jnp.where(x > 0, a, a + jnp.pi))


def log_ratio_integrals(t, w, r1, r2):
    """(Re, Im) of L_k = ∫_{r1}^{r2} dr / (i r - s_k) = -i log((i r2 - s_k) / (i r1 - s_k)).

    The band integral of one pole's partial fraction, from which the exact RMS
    criteria are summed (module doc, docs/model.md §6). With s_k = -t + i w (t > 0) and
    d_j = r_j - w, i r - s_k = t + i (r - w) lies in the right half-plane, so
    L_k = [arg(t + i d2) - arg(t + i d1)] - i log|(t + i d2)/(t + i d1)| exactly: the
    argument difference is atan2(t (r2 - r1), t² + d1 d2) in (0, pi) and the log is
    log1p((r2 - r1)(d1 + d2) / (t² + d1²)), both without cancellation, in real
    arithmetic (vectorised arctan and log1p). For r2 = inf the divergent -i log(r2) is
    dropped: it cancels in every combination L_k + conj(L_j) of the RMS sums. Jittable;
    no input checks (inside the criteria's programs).

    Parameters
    ----------
    t, w : arrays
        Minus the real part (> 0) and the imaginary part of the poles s_k = -t + i w, in
        units of omega_s (dimensionless); broadcast together.
    r1, r2 : arrays
        The band, 0 <= r1 < r2 <= inf, in units of omega_s.

    Returns
    -------
    (Re L_k, Im L_k)
        Arrays of the broadcast shape (dimensionless).

    Examples
    --------
    >>> import jax.numpy as jnp
    >>> re, im = log_ratio_integrals(jnp.array(1.0), jnp.array(0.0), 0.0, 1.0)
    >>> round(float(re), 12), round(float(im), 12)  # -i log(1 + i): pi/4 - i log(2)/2
    (0.785398163397, -0.34657359028)
    """
    finite = jnp.isfinite(r2)
    r2 = jnp.where(finite, r2, r1 + 1.0)
    d1, d2 = r1 - w, r2 - w
    m1 = t * t + d1 * d1
    arg = _atan2_upper(jnp.where(finite, t * (r2 - r1), t), jnp.where(finite, t * t + d1 * d2, d1))
    log = 0.5 * jnp.log1p(jnp.where(finite, (r2 - r1) * (d1 + d2) / m1, 1.0 / m1 - 1.0))
    return arg, -log


def _compact_form(rho, d, gram, big_l, r1, r2):
    """∫ |d + sum_k rho_k / (i r - s_k)|² dr from the modal residues rho_k (complex (n,)).

    |F|² = d² + 2 d Re sum_k rho_k / (i r - s_k) + sum_kj rho_k conj(rho_j) / ((i r - s_k)(-i r - conj s_j)),
    and 1 / ((i r - s_k)(-i r - conj s_j)) = [1/(i r - s_k) + 1/(-i r - conj s_j)] G_kj with
    the Hermitian G_kj = -1 / (s_k + conj s_j), so the double sum is
    2 Re sum_k rho_k L_k (G conj(rho))_k. The residues rho_k = A(s_k) / Q'(s_k) stay
    O(1) for lightly damped poles, so no large terms cancel (unlike partial fractions
    of |F|² itself).
    """
    v = jnp.sum(gram * jnp.conj(rho)[None, :], axis=-1)
    rho_l = rho * big_l
    total = 2.0 * jnp.sum(rho_l * v).real + 2.0 * d * jnp.sum(rho_l).real
    return total + _constant_part(d, r1, r2)


def _constant_part(d, r1, r2):
    """∫ d² dr over the range (0 where d = 0, so that r2 = inf is allowed then)."""
    width = jnp.where(jnp.isfinite(r2), r2 - r1, jnp.inf)
    return jnp.where(d == 0, 0.0, d * d * width)


def _checked(design, r1, r2):
    """(validity, safe r1, safe r2, Q, numerators) of the sanitised design (`polynomials`)."""
    design, ok = sanitise(design)
    ok = ok & (r1 >= 0) & (r2 > r1) & ~jnp.isnan(r2)
    r1, r2 = jnp.where(ok, r1, 0.0), jnp.where(ok, r2, 1.0)
    q, nums = polynomials(design)
    for a in nums.values():
        if a.shape[0] > q.shape[0]:
            raise AssertionError("improper transfer function")
    return ok, r1, r2, q, nums


def _direct_term(a, q):
    """d of A/Q = d + sum_k rho_k / (s - s_k): the quotient when the degrees match, else 0."""
    return a[-1] / q[-1] if a.shape[0] == q.shape[0] else jnp.zeros(())


def _integrals_one(design, r1, r2, *, roots="auto"):
    """The three integrals for one scalar design; NaN if the design or range is invalid.

    Compact (complex arrays over the poles): small to trace and compile, for single
    designs, small batches and the optimisers (which vmap it). ``roots`` as in
    `traced_poly_roots`; ``"auto"`` takes eigenvalues for batches under
    ``WIDE_BATCH`` designs and the certified factorisation above.
    """
    ok, r1, r2, q, nums = _checked(design, r1, r2)
    z = traced_poly_roots(q, roots)
    dq = polyval(polyder(q.astype(z.dtype)), z)
    big_l = jax.lax.complex(*log_ratio_integrals(-z.real, z.imag, r1, r2))
    gram = -1.0 / (z[:, None] + jnp.conj(z)[None, :])
    out = []
    for name in ("u", "eta", "tau"):
        rho = polyval(nums[name].astype(z.dtype), z) / dq
        val = _compact_form(rho, _direct_term(nums[name], q), gram, big_l, r1, r2)
        out.append(jnp.where(ok, val, jnp.nan))
    return SquaredIntegrals(*out)


# The wide layout, for large batches: complex numbers are (re, im) pairs of real arrays
# with the pole index leading and the batch after it; per-pole work is elementwise, and
# the sums over pairs of poles run over Python lists of single-pole slices, so the CPU
# compiler sees same-shape elementwise work only. Broadcasting the pole axis against
# itself instead (as the compact layout does) makes it recompute the fused producers
# for every pair: 5-7x slower on a 256 x 256 grid (benchmarks/rms_throughput.py).


def _cmul(x, y):
    return x[0] * y[0] - x[1] * y[1], x[0] * y[1] + x[1] * y[0]


def _horner_at(c, z):
    """Real ascending coefficients c (m + 1, B) at the complex pair z (n, B)."""
    re, im = jnp.zeros_like(z[0]) + c[-1], jnp.zeros_like(z[0])
    for k in range(c.shape[0] - 2, -1, -1):
        re, im = re * z[0] - im * z[1] + c[k], re * z[1] + im * z[0]
    return re, im


def _hermitian_form(z, big_l):
    """{(k, j): M_kj} for k <= j, M_kj = G_kj (L_k + conj L_j), G_kj = -1 / (s_k + conj s_j).

    M is Hermitian, so the upper triangle (diagonal included) serves, the off-diagonal
    entries doubled; each entry is a pair of (B,) arrays.
    """
    n = z[0].shape[0]
    form = {}
    for k in range(n):
        for j in range(k, n):
            sr, sd = z[0][k] + z[0][j], z[1][k] - z[1][j]
            w = (1.0 if k == j else 2.0) / (sr * sr + sd * sd)
            lsum = (big_l[0][k] + big_l[0][j], big_l[1][k] - big_l[1][j])
            form[k, j] = _cmul((-sr * w, sd * w), lsum)
    return form


def _wide_form(rho, d, form, big_l, r1, r2):
    """`_compact_form` in the wide layout: the double sum as the Hermitian form
    sum_kj rho_k conj(rho_j) M_kj (`_hermitian_form`, shared by the three criteria).
    ``d=None`` for a strictly proper F (d = 0): its terms are then left out, not
    computed and multiplied by zero."""
    pr, pi = rho
    total = 0.0 if d is None else 2.0 * d * jnp.sum(pr * big_l[0] - pi * big_l[1], axis=0)
    for (k, j), (mr, mi) in form.items():
        p_re, p_im = pr[k] * pr[j] + pi[k] * pi[j], pi[k] * pr[j] - pr[k] * pi[j]
        total = total + (p_re * mr - p_im * mi)
    return total if d is None else total + _constant_part(d, r1, r2)


def _integrals_wide(design, r1, r2):
    """`_integrals_one` for a flat batch (fields (B,)) in the wide layout, certified roots.

    The roots of the whole batch first (so that the eigenvalue fallback is one call),
    then the sums block by block (`blocked_map`), so that their intermediates stay in
    cache."""
    q = _checked(design, r1, r2)[3]
    z = traced_poly_roots(q.T, "iterate")
    z = (
        tuple(z[:, k].real for k in range(z.shape[1])),
        tuple(z[:, k].imag for k in range(z.shape[1])),
    )
    return blocked_map(lambda dz: _wide_from_roots(*dz, r1, r2), (design, z))


def _wide_from_roots(design, z, r1, r2):
    """The sums of `_integrals_wide` for a flat batch and its roots, z = (real parts,
    imaginary parts), each a tuple of (B,) arrays, one per root."""
    ok, r1, r2, q, nums = _checked(design, r1, r2)  # q: (m + 1, B), coefficients first
    z = (jnp.stack(z[0]), jnp.stack(z[1]))
    powers = jnp.arange(1.0, q.shape[0])[:, None]
    dr, di = _horner_at(q[1:] * powers, z)
    inv_dq = (dr / (dr * dr + di * di), -di / (dr * dr + di * di))
    big_l = log_ratio_integrals(-z[0], z[1], r1, r2)
    form = _hermitian_form(z, big_l)
    out = []
    for name in ("u", "eta", "tau"):
        rho = _cmul(_horner_at(nums[name], z), inv_dq)
        d = _direct_term(nums[name], q) if nums[name].shape[0] == q.shape[0] else None
        val = _wide_form(rho, d, form, big_l, r1, r2)
        out.append(jnp.where(ok, val, jnp.nan))
    return SquaredIntegrals(*out)


@lazy_jit(static_argnames="roots")
def _integrals(design, r1, r2, *, roots="auto"):
    flat, shape = broadcast_design(design)
    if flat.eps1.shape[0] >= WIDE_BATCH and roots in ("auto", "iterate"):
        out = _integrals_wide(flat, r1, r2)
    else:
        one = functools.partial(_integrals_one, roots=roots)
        out = jax.vmap(one, in_axes=(0, None, None))(flat, r1, r2)
    return jax.tree_util.tree_map(lambda x: x.reshape(shape), out)


@lazy_jit(static_argnames="roots")
def _rms(design, r1, r2, *, roots="auto"):
    i = _integrals(design, r1, r2, roots=roots)
    width = r2 - r1
    return RMS(
        U=jnp.sqrt(i.u2 / width), Phi=jnp.sqrt(i.eta2 / width), gamma=jnp.sqrt(i.tau2 / width)
    )


def traced_rms(design, r1, r2, *, roots: str = "auto") -> RMS:
    """`rms` for a caller that traces it into its own program (a sweep's chunk, say).

    No eager check and no batch padding: ``design`` may be traced, with fields of any
    broadcast shape B, and ``r1``, ``r2`` are the range's ends (scalars). An invalid
    design or range gives NaN in every field, as `rms` under `jax.jit`.

    Parameters
    ----------
    design
        a `Design` or `ConventionalDesign`, fields of broadcast shape B.
    r1, r2
        the frequency range, dimensionless, ``0 <= r1 < r2 < inf``.
    roots
        as `jaxsusp.model.polynomials.traced_poly_roots`; a batch of
        `jaxsusp.model.polynomials.WIDE_BATCH` designs or more takes the wide layout.

    Returns
    -------
    RMS
        each field of shape B.

    Examples
    --------
    >>> import jax, jaxsusp
    >>> f = jax.jit(lambda e4: traced_rms(jaxsusp.Design(0.15, 5.18, 0.2, e4), 0.0, 20.0).U)
    >>> round(float(f(1.8)), 6)
    2.384622
    """
    return _rms(design, r1, r2, roots=roots)


def traced_squared_integrals(design, r1, r2, *, roots: str = "auto") -> SquaredIntegrals:
    """The integrals of `squared_integrals` for ONE scalar design, for a caller's own trace.

    The compact layout of the module doc, small to trace and compile: what an optimiser
    vmaps over its candidates and differentiates. No eager check; an invalid design or
    range gives NaN in every field.

    Parameters
    ----------
    design
        a `Design` or `ConventionalDesign` with scalar (possibly traced) fields.
    r1, r2
        the frequency range, dimensionless, ``0 <= r1 < r2`` (r2 may be inf where the
        integral converges).
    roots
        as `jaxsusp.model.polynomials.traced_poly_roots`.

    Returns
    -------
    SquaredIntegrals
        scalar fields.

    Examples
    --------
    >>> import jax, jaxsusp
    >>> d = jaxsusp.ConventionalDesign(1 / 3, 0.27, 0.15)
    >>> i = jax.jit(lambda r2: traced_squared_integrals(d, 0.0, r2))(float("inf"))
    >>> round(float(i.u2), 9)
    38.785094489
    """
    return _integrals_one(design, r1, r2, roots=roots)


def _split_range(r_range, allow_inf=False):
    if not is_traced(r_range):
        r1, r2 = r_range
        if allow_inf and float(r2) == float("inf"):
            check_range("r_range", (r1, float(r1) + 1.0))
        else:
            check_range("r_range", r_range)
    r1, r2 = r_range
    return jnp.asarray(r1, dtype=float), jnp.asarray(r2, dtype=float)


@first_call_notice("squared_integrals")
def squared_integrals(design, r_range=(0.0, 20.0)) -> SquaredIntegrals:
    """Exact integrals over r in r_range of u², eta² and tau² (see the module doc).

    Unlike `rms`, r_range may be ``(r1, inf)`` (the integrals then converge
    except tau², which tends to 1 at high frequency and gives inf).

    Raises
    ------
    ValueError
        outside jit, as `rms`.

    Examples
    --------
    >>> import jaxsusp
    >>> i = jaxsusp.squared_integrals(jaxsusp.ConventionalDesign(1 / 3, 0.27, 0.15),
    ...                               (0.0, float("inf")))
    >>> round(float(i.u2), 9)
    38.785094489
    """
    design, restore = padded_design(check_design(design))
    r1, r2 = _split_range(r_range, allow_inf=True)
    return restore(_integrals(design, r1, r2))


@first_call_notice("rms")
def rms(design, r_range=(0.0, 20.0)) -> RMS:
    """RMS criteria U, Phi, gamma of docs/model.md §6, computed exactly.

    ``X = sqrt( 1/(r2 - r1) ∫_{r1}^{r2} x(r)² dr )`` for x = u (ride), eta
    (wheel travel) and tau (handling), by exact partial fractions of the squared
    transfer functions (no frequency grid; relative error ~1e-12).

    Parameters
    ----------
    design
        a `Design` or `ConventionalDesign`, with scalar fields or
        broadcastable arrays of batch shape B.
    r_range
        ``(r1, r2)`` with ``0 <= r1 < r2 < inf``, dimensionless
        frequency omega / omega_s. Default (0, 20).

    Returns
    -------
    RMS
        `RMS` with fields ``U, Phi, gamma`` (dimensionless), each of shape B.

    Raises
    ------
    ValueError
        outside jit, if eps2 <= 1, any parameter is not positive and
    finite, or the range is reversed, empty, negative or infinite; the
    message names the parameter and its allowed range. Inside `jax.jit`
    (and under vmap/grad) no exception can be raised: an invalid design
    or range gives NaN in every field, never a plausible number.

    Works under `jax.jit`, `jax.vmap` and `jax.grad` (gradients are exact: the
    poles are differentiated implicitly). Pass a batch as array fields rather than
    vmapping `rms` over designs: a batch of 4096 designs or more then takes the
    wide layout of the module docstring, about twice as fast per design.

    Examples
    --------
    >>> import jaxsusp
    >>> c = jaxsusp.rms(jaxsusp.Design(0.15, 5.18, 0.2, 1.8))
    >>> round(float(c.U), 6), round(float(c.Phi), 6), round(float(c.gamma), 6)
    (2.384622, 2.652292, 2.737744)
    """
    design, restore = padded_design(check_design(design))
    r1, r2 = _split_range(r_range)
    return restore(_rms(design, r1, r2))
