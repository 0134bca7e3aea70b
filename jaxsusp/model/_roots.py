"""Roots of the transfer-function polynomials (docs/model.md §5): `poly_roots`.

Bairstow factors from the limit-frequency starts, certified by Weierstrass discs; the
companion-matrix eigenvalues only where the certificate fails. Re-exported by
`jaxsusp.model.polynomials`, which holds the polynomials themselves.
"""

from __future__ import annotations

import functools

import jax
import jax.numpy as jnp
from jax.custom_batching import custom_vmap

from .._jit import LazyJit, blocked_map


def polyder(c: jax.Array) -> jax.Array:
    """Ascending coefficients of the derivative (along the last axis)."""
    return c[..., 1:] * jnp.arange(1, c.shape[-1], dtype=c.dtype)


def polyval(c: jax.Array, x: jax.Array) -> jax.Array:
    """Horner evaluation of ascending coefficients `c` at `x`.

    Parameters
    ----------
    c
        coefficients, ascending powers along the *first* axis: shape (n + 1, *b), with b
        broadcasting against x's shape.
    x
        points, any shape broadcasting with b.

    Returns
    -------
    jax.Array
        ``sum_k c[k] x^k``, of the broadcast shape of ``c[0]`` and ``x``.

    Examples
    --------
    >>> import jax.numpy as jnp
    >>> float(polyval(jnp.array([2.0, 3.0, 1.0]), 2.0))  # 2 + 3 x + x², x = 2
    12.0
    """
    out = jnp.zeros_like(x) + c[-1]
    for k in range(c.shape[0] - 2, -1, -1):
        out = out * x + c[k]
    return out


# Roots: Bairstow factors from the limit-frequency starts, certified by Weierstrass discs;
# the companion-matrix eigenvalues only where the certificate fails (see `poly_roots`).

_ITERATIONS = 6  # Bairstow steps for the wheel-hop factor (5 suffice over the box)
_TOL = 1e-10  # certified root error allowed, relative to abs(Re s_k), a resonance half-width
_CUBIC_STEPS = 10  # Newton steps on the remaining cubic (overdamped starts are far)
FALLBACK_SLOTS = 512
"""Uncertified polynomials per batch that the eigenvalue fallback takes as a compacted
gather (`poly_roots_status`); a batch with more falls back on all of its rows."""
WIDE_BATCH = 4096
"""Batch size from which ``method="auto"`` (`traced_poly_roots`) takes the certified
factorisation; smaller batches take the eigenvalues (less to compile, fast enough)."""


def _horner(c, z):
    """Ascending coefficients c (..., n+1) evaluated at z (..., m): shape (..., m)."""
    return polyval(jnp.moveaxis(c, -1, 0)[..., None], z)


def _eig_roots(c):
    """Companion-matrix eigenvalues of ascending c (B, n+1), polished by two Newton steps."""
    b, n = c.shape[0], c.shape[-1] - 1
    comp = jnp.zeros((b, n, n), dtype=c.dtype)
    comp = comp.at[:, 0, :].set(-(c[:, :-1] / c[:, -1:])[:, ::-1])
    comp = comp.at[:, jnp.arange(1, n), jnp.arange(n - 1)].set(1.0)
    z = jnp.linalg.eigvals(comp)
    cc, dc = c.astype(z.dtype), polyder(c).astype(z.dtype)
    for _ in range(2):
        z = z - _horner(cc, z) / _horner(dc, z)
    return z


def _divide(a, u, v):
    """b with a = (s² + u s + v)(b_0 s^(m-2) + ... + b_(m-2)) + b_(m-1) (s + u) + b_m."""
    b = []
    for k, ak in enumerate(a):
        bk = ak - u * b[k - 1] if k >= 1 else ak
        b.append(bk - v * b[k - 2] if k >= 2 else bk)
    return b


def _bairstow(a, u, v, iterations):
    """Bairstow's Newton iteration for a real quadratic factor s² + u s + v of descending a."""
    m = len(a) - 1

    def step(_, uv):
        u, v = uv
        b = _divide(a, u, v)
        c = _divide(b[:-1], u, v)
        det = c[m - 2] * c[m - 2] - c[m - 3] * c[m - 1]
        du = (b[m - 1] * c[m - 2] - b[m] * c[m - 3]) / det
        dv = (b[m] * c[m - 2] - b[m - 1] * c[m - 1]) / det
        return u + du, v + dv

    u, v = jax.lax.fori_loop(0, iterations, step, (u, v))
    return u, v, _divide(a, u, v)[: m - 1]


def _quadratic_roots(u, v):
    """Both roots of s² + u s + v: a conjugate pair, or two reals without cancellation."""
    disc = u * u - 4.0 * v
    root, pair = jnp.sqrt(jnp.abs(disc)), disc < 0
    q = -0.5 * (u + jnp.where(u >= 0, root, -root))
    re = jnp.where(pair, -0.5 * u, q)
    im = jnp.where(pair, 0.5 * root, 0.0)
    other = jnp.where(pair, jax.lax.complex(re, -im), jax.lax.complex(v / q, 0.0 * v))
    return [jax.lax.complex(re, im), other]


def _squared_limits(c_lo, c_mid, c_hi):
    """Both roots T_lo <= T_hi of c_hi T² - c_mid T + c_lo, without cancellation (also the
    squared limit frequencies of `poles.limit_frequencies`)."""
    disc = jnp.sqrt(jnp.maximum(c_mid * c_mid - 4.0 * c_lo * c_hi, 0.0))
    hi = (c_mid + disc) / (2.0 * c_hi)
    return c_lo / (c_hi * hi), hi


def _mode_start(t_open, t_closed, kappa):
    """Start (2 zeta w, w²) of a mode: near it Q is a standard linear solid (s² + w_open²) +
    kappa s (s² + w_closed²), closed-like past X = (kappa w_closed)² = 1, most damped there."""
    x = kappa * kappa * t_closed
    t = (t_open + x * t_closed) / (1.0 + x)
    zeta = 0.5 * (jnp.sqrt(t_closed / t_open) - 1.0) * jnp.sqrt(x) / (1.0 + x)
    return 2.0 * zeta * jnp.sqrt(t), t


def _cubic_real_root(a1, a2, a3, steps=_CUBIC_STEPS):
    """A real root of s³ + a1 s² + a2 s + a3: Cardano's formula for one real root; for three
    (an overdamped body mode), Newton from below them all, -a1/3 - 2 sqrt(q), where the
    cubic is concave and increasing, so the steps rise to the lowest root without overshoot."""
    q = (a1 * a1 - 3.0 * a2) / 9.0
    r = (a1 * (2.0 * a1 * a1 - 9.0 * a2) + 27.0 * a3) / 54.0
    disc = r * r - q * q * q
    y = jnp.abs(r) + jnp.sqrt(jnp.maximum(disc, 0.0))
    t = jnp.exp(jnp.log(y) / 3.0)
    t = t - (t * t * t - y) / (3.0 * t * t)  # cbrt(y) to full precision
    t = jnp.where(r > 0, -t, t)
    x = t + jnp.where(t == 0, 0.0, q / t) - a1 / 3.0
    x = jnp.where(disc < 0, -a1 / 3.0 - 2.0 * jnp.sqrt(jnp.maximum(q, 0.0)), x)
    for _ in range(steps):
        x = x - (((x + a1) * x + a2) * x + a3) / ((3.0 * x + 2.0 * a1) * x + a2)
    return x


def _factor_quintic(c, iterations):
    """Roots of ascending quintics c (B, 6): the wheel-hop factor, then the remaining cubic."""
    a = [c[:, 5 - k] / c[:, 5] for k in range(6)]
    # Even part of Q = open-orifice limit, odd part = closed (docs/model.md §5).
    t_open = _squared_limits(c[:, 0], c[:, 2], c[:, 4])[1]
    t_closed = _squared_limits(c[:, 1], c[:, 3], c[:, 5])[1]
    kappa = c[:, 5] / c[:, 4]  # eps4 / eps2, the orifice time constant at the wheel mode
    u, v, cubic = _bairstow(a, *_mode_start(t_open, t_closed, kappa), iterations)
    return _monic_cubic_roots(cubic) + _quadratic_roots(u, v)


def _monic_cubic_roots(cubic):
    """Roots of the monic cubic with descending coefficients ``[1, a1, a2, a3]``: the real
    root of `_cubic_real_root` first, then the quadratic left (the body mode, in a quintic)."""
    x = _cubic_real_root(*cubic[1:])
    # s² + b1 s + b2 = cubic / (s - x): backward deflation when x is large.
    b1, b2 = cubic[1] + x, cubic[2] + x * (cubic[1] + x)
    b2_back = -cubic[3] / x
    back = x * x > jnp.abs(b2_back)
    b1 = jnp.where(back, (b2_back - cubic[2]) / x, b1)
    body = _quadratic_roots(b1, jnp.where(back, b2_back, b2))
    return [jax.lax.complex(x, 0.0 * x)] + body


def _factor_cubic(c, iterations):
    """Roots of ascending cubics c (B, 4): the real root, then the quadratic left."""
    del iterations  # closed forms
    return _monic_cubic_roots([c[:, 3 - k] / c[:, 3] for k in range(4)])


def _factor_quadratic(c, iterations):
    """Roots of ascending quadratics c (B, 3), without cancellation."""
    del iterations
    return _quadratic_roots(c[:, 1] / c[:, 2], c[:, 0] / c[:, 2])


def _factor_quartic(c, iterations):
    """Roots of ascending quartics c (B, 5): the conventional car, wheel factor first."""
    a = [c[:, 4 - k] / c[:, 4] for k in range(5)]
    t_body, t_wheel = _squared_limits(c[:, 0], c[:, 2], c[:, 4])
    # Light damping: (s² + a1 s + t_body)(s² + a2 s + t_wheel) matches the odd coefficients.
    a2 = (c[:, 3] * t_wheel - c[:, 1]) / (c[:, 4] * (t_wheel - t_body))
    # Heavy damping splits the wheel mode into two real poles far from this start: more steps.
    u, v, body = _bairstow(a, jnp.abs(a2), t_wheel, 4 * iterations)
    return _quadratic_roots(body[1] / body[0], body[2] / body[0]) + _quadratic_roots(u, v)


_FACTORS = {2: _factor_quadratic, 3: _factor_cubic, 4: _factor_quartic, 5: _factor_quintic}


def _weierstrass(c, z):
    """W_k = p(z_k) / (c_n prod_(j != k) (z_k - z_j)), radii n (abs(p(z_k)) + rounding) / ...,
    and whether the discs are disjoint: then each holds one root (Braess and Hadeler).

    Real arithmetic on one (B,) array per root and part: same-shape elementwise work,
    which the CPU compiler fuses without recomputation (unlike (B, n, n) differences).
    """
    n, eps = z.shape[-1], jnp.finfo(c.dtype).eps
    cs = [c[:, i] for i in range(n + 1)]
    zs = [(z[:, k].real, z[:, k].imag) for k in range(n)]
    ws, radii = [], []
    for k, (x, y) in enumerate(zs):
        pr, pi = cs[-1], jnp.zeros_like(x)
        bound = jnp.abs(cs[-1])
        size = jnp.sqrt(x * x + y * y)
        for a in cs[-2::-1]:
            pr, pi = pr * x - pi * y + a, pr * y + pi * x
            bound = bound * size + jnp.abs(a)
        dr, di = cs[-1], jnp.zeros_like(x)
        for j, (u, v) in enumerate(zs):
            if j != k:
                dr, di = dr * (x - u) - di * (y - v), dr * (y - v) + di * (x - u)
        m2 = dr * dr + di * di
        radii.append(n * (jnp.sqrt(pr * pr + pi * pi) + bound * eps) / jnp.sqrt(m2))
        wr, wi = (pr * dr + pi * di) / m2, (pi * dr - pr * di) / m2
        # Real roots stay exactly real (the product's order leaves a rounding-level Im part).
        ws.append(jax.lax.complex(wr, jnp.where(y == 0, 0.0, wi)))
    apart = jnp.ones(c.shape[:1], dtype=bool)
    for k in range(n):
        for j in range(k + 1, n):
            gap = jnp.hypot(zs[k][0] - zs[j][0], zs[k][1] - zs[j][1])
            apart = apart & (radii[k] + radii[j] < gap)
    return jnp.stack(ws, axis=-1), jnp.stack(radii, axis=-1), apart


def _certify(c, z, tol):
    """Two Weierstrass steps: the first polishes what deflation left, the second certifies
    (disjoint discs of radius <= tol abs(Re z_k), each holding one root and its final step)."""
    z = z - _weierstrass(c, z)[0]
    w, radius, apart = _weierstrass(c, z)
    ok = apart & jnp.all(radius <= tol * jnp.abs(z.real), axis=-1)
    return z - w, ok & jnp.all(jnp.isfinite(z), axis=-1)


def _with_fallback(c, z, ok):
    """Companion-matrix roots for the uncertified rows of z, computed only for those rows,
    gathered in a batch of `FALLBACK_SLOTS` or B / 32 rows (else all B), whichever fits."""
    b = c.shape[0]
    tiers = sorted({min(b, FALLBACK_SLOTS), min(b, max(FALLBACK_SLOTS, b // 32))})

    def some(k):
        def gathered():
            idx = jnp.nonzero(~ok, size=k, fill_value=b)[0]
            return z.at[idx].set(_eig_roots(c.at[idx].get(mode="clip")), mode="drop")

        return gathered

    branches = [lambda: z] + [some(k) for k in tiers]
    branches += [lambda: jnp.where(ok[:, None], z, _eig_roots(c))] * (b > tiers[-1])
    bad = jnp.sum(~ok)
    return jax.lax.switch((bad > 0) + sum((bad > k).astype(int) for k in tiers), branches)


@functools.cache
def _batched(method, iterations):
    """(roots, converged) for c (B, n+1) by one method; vmap hands it the whole batch."""

    @custom_vmap
    def roots(c):
        n = c.shape[-1] - 1
        use = method
        if method == "auto":  # decided on the whole batch, as vmap hands it here
            use = "iterate" if c.shape[0] >= WIDE_BATCH else "eig"
        if use == "factor":  # the factorisation alone, judged by the certificate
            z = jnp.stack(_FACTORS[n](c, iterations), axis=-1)
            return z, _certify(c, z, _TOL)[1]
        if use == "eig" or n not in (4, 5):
            return _eig_roots(c), jnp.zeros(c.shape[:1], dtype=bool)
        factor = _FACTORS[n]

        def certified(columns):
            c = jnp.stack(columns, axis=-1)
            return _certify(c, jnp.stack(factor(c, iterations), axis=-1), _TOL)

        # Block by block, one array per coefficient: the factorisation's intermediates
        # stay in cache. The fallback sees the whole batch, so a few uncertified designs
        # cost one compacted call.
        z, ok = blocked_map(certified, tuple(c[:, i] for i in range(n + 1)))
        return _with_fallback(c, z, ok), ok

    @roots.def_vmap
    def _rule(axis_size, in_batched, c):
        # c is (axis_size, B, n+1): solve the axis_size * B polynomials as one batch.
        if not in_batched[0]:
            return roots(c), (False, False)
        z, ok = roots(c.reshape(-1, c.shape[-1]))
        return (z.reshape(c.shape[:-1] + z.shape[-1:]), ok.reshape(c.shape[:-1])), (True, True)

    return roots


def _roots_with_status(c, method="iterate", iterations=_ITERATIONS):
    """(roots, converged) for real c (..., n+1); ``method="eig"`` is the old path for
    every polynomial (kept for benchmarks), ``iterations=0`` forces the fallback."""
    c = jnp.asarray(c)
    z, ok = _batched(method, iterations)(c.reshape(-1, c.shape[-1]))
    return z.reshape(c.shape[:-1] + z.shape[-1:]), ok.reshape(c.shape[:-1])


@functools.partial(jax.custom_jvp, nondiff_argnums=(1, 2))
def _poly_roots(c, method, iterations):
    return _roots_with_status(c, method, iterations)[0]


@_poly_roots.defjvp
def _poly_roots_jvp(method, iterations, primals, tangents):
    (c,), (dc,) = primals, tangents
    z = _poly_roots(c, method, iterations)
    dp = _horner(polyder(c).astype(z.dtype), z)
    return z, -_horner(dc.astype(z.dtype), z) / dp


def traced_poly_roots(c: jax.Array, method: str = "iterate") -> jax.Array:
    """The roots of `poly_roots`, for a caller that traces them into its own program.

    No program of its own is compiled: under a caller's `jax.jit`, `jax.vmap` or
    `jax.grad` it traces into the caller's program, with the same implicit JVP.

    Parameters
    ----------
    c
        real coefficients, ascending powers, shape (..., n + 1).
    method
        ``"iterate"``: the certified Bairstow factorisation with the eigenvalue fallback
        (as `poly_roots`); ``"eig"``: companion-matrix eigenvalues polished by Newton
        steps; ``"auto"``: ``"iterate"`` for a batch (under `jax.vmap`) of `WIDE_BATCH`
        polynomials or more, else ``"eig"``.

    Returns
    -------
    jax.Array
        complex roots, shape (..., n), in no particular order.

    Raises
    ------
    ValueError
        for an unknown method.

    Examples
    --------
    >>> import jax, jax.numpy as jnp
    >>> z = jax.jit(lambda c: traced_poly_roots(c, "eig"))(jnp.array([2.0, 3.0, 1.0]))
    >>> sorted(round(float(x.real), 12) for x in z)
    [-2.0, -1.0]
    """
    if method not in ("iterate", "eig", "auto"):
        raise ValueError(f"method must be 'iterate', 'eig' or 'auto'; got {method!r}")
    return _poly_roots(c, method, _ITERATIONS)


def _iterate_roots(c):
    """`poly_roots` unwrapped, for the programs that call it inside their own trace."""
    return _poly_roots(jnp.asarray(c), "iterate", _ITERATIONS)


# Eager calls run one compiled program per shape, not dozens of operations.
_roots_jit = LazyJit(_iterate_roots)
_status_jit = LazyJit(lambda c: _roots_with_status(jnp.asarray(c)))
_status_options_jit = LazyJit(_roots_with_status, static_argnames=("method", "iterations"))


def poly_roots(c: jax.Array) -> jax.Array:
    """Complex roots of real polynomials with ascending coefficients (leading one non-zero).

    Degrees 5 (the air-spring Q) and 4 (conventional) are factored into real quadratics
    by Bairstow's method from the limit-frequency starts of docs/model.md §5, and every
    root is certified to 1e-10 abs(Re s) by Weierstrass discs. The rest (and other
    degrees) take companion-matrix eigenvalues with two Newton steps; under `jax.vmap`
    only those members of the batch reach the eigenvalue routine (`poly_roots_status`).
    The JVP is the implicit one, ds = -(sum_j dc_j s^j) / p'(s), exact for simple roots.

    Parameters
    ----------
    c
        real coefficients, ascending powers, shape (..., n + 1) with n >= 1.

    Returns
    -------
    jax.Array
        complex roots, shape (..., n), in no particular order.

    Examples
    --------
    >>> import jax.numpy as jnp
    >>> from jaxsusp.model.polynomials import poly_roots
    >>> z = poly_roots(jnp.array([2.0, 3.0, 1.0]))  # (s + 1)(s + 2)
    >>> sorted(round(float(x.real), 12) for x in z)
    [-2.0, -1.0]
    """
    return _roots_jit(c)


def poly_roots_status(
    c: jax.Array, *, method: str = "iterate", iterations: int = _ITERATIONS
) -> tuple[jax.Array, jax.Array]:
    """Roots as `poly_roots`, and whether the fast factorisation certified them.

    Parameters
    ----------
    c
        real coefficients, ascending powers, shape (..., n + 1).
    method
        ``"iterate"`` (default): the factorisation, certified, with the eigenvalue
        fallback for the polynomials it cannot certify (at most `FALLBACK_SLOTS` of a
        batch gathered, else the whole batch); ``"eig"``: companion-matrix eigenvalues
        for every polynomial (the reference path, for tests and benchmarks);
        ``"factor"``: the factorisation alone, as it comes, neither polished nor
        replaced (to see what the fast path gives before its certificate; degrees 2 to
        5). Its roots come in factor order: for degree 5 the real root, the body-mode
        pair, the wheel-hop pair (the Bairstow factor); for 4 the body pair, then the
        wheel pair; for 3 the real root (Cardano's formula, or for three real roots the
        lowest, by Newton steps from below), then the pair left; for 2 the two roots
        of the quadratic formula without cancellation.
    iterations
        Bairstow steps for the wheel-hop factor (static; default 6, 5 suffice over the
        design box); fewer certify fewer polynomials (0: none, so every root comes
        from the fallback).

    Returns
    -------
    roots : jax.Array
        complex, shape (..., n); never an uncertified iterate, except with
        ``method="factor"``.
    converged : jax.Array
        bool, shape (...): True where the factorisation passed the certificate, False
        where the eigenvalue fallback gave the roots (always, for degrees not 4 or 5,
        and for ``method="eig"``). With ``method="factor"``: whether the certificate
        (`certify_roots`) holds from the roots returned.

    Examples
    --------
    >>> import jax.numpy as jnp, jaxsusp
    >>> P = jaxsusp.model.polynomials
    >>> bool(P.poly_roots_status(P.polynomials(jaxsusp.Design(0.15, 3.0, 0.2, 1.0))[0])[1])
    True
    >>> bool(P.poly_roots_status(jnp.array([1.0, 4.0, 6.0, 4.0, 1.0]))[1])  # (s + 1)^4
    False

    >>> z, ok = P.poly_roots_status(jnp.array([2.0, 3.0, 1.0]), method="factor")
    >>> [complex(x) for x in z], bool(ok)  # (s + 1)(s + 2), factored in closed form
    ([(-2+0j), (-1+0j)], True)

    Raises
    ------
    ValueError
        For a method other than "iterate", "eig" or "factor", iterations not an integer
        >= 0, or ``method="factor"`` with a degree not in 2 to 5.
    """
    if method not in ("iterate", "eig", "factor"):
        raise ValueError(f"method must be 'iterate', 'eig' or 'factor'; got {method!r}")
    if isinstance(iterations, bool) or not isinstance(iterations, int) or iterations < 0:
        raise ValueError(f"iterations must be an integer >= 0; got {iterations!r}")
    if method == "factor" and jnp.shape(c)[-1] - 1 not in _FACTORS:
        raise ValueError(
            f"method='factor' takes degrees 2 to 5 (c's last axis of 3 to 6); got c of "
            f"shape {jnp.shape(c)}"
        )
    if method == "iterate" and iterations == _ITERATIONS:
        return _status_jit(c)
    return _status_options_jit(c, method=method, iterations=iterations)


_certify_jit = LazyJit(lambda c, z, tol: _certify(c, z, tol))


def certify_roots(c: jax.Array, z: jax.Array, *, tol: float = _TOL) -> tuple[jax.Array, jax.Array]:
    """Certify approximate roots of real polynomials by Weierstrass inclusion discs.

    Two Weierstrass (Durand-Kerner) corrections ``W_k = p(z_k) / (c_n prod_(j != k)
    (z_k - z_j))`` are taken from ``z``: the first polishes it, the second gives the
    discs of radius ``n (|p(z_k)| + rounding) / |c_n prod_(j != k) (z_k - z_j)|``
    about the polished roots. Disjoint discs hold one root each (Braess and Hadeler);
    the roots are certified when they are disjoint and each radius is at most
    ``tol |Re z_k|`` (a fraction of a resonance's half-width, for a stable root).

    Parameters
    ----------
    c
        real coefficients, ascending powers, shape (..., n + 1), leading one non-zero.
    z
        complex approximate roots, shape (..., n), any order (e.g. from `numpy.roots`).
    tol
        certified error allowed, relative to abs(Re z_k); default 1e-10, the
        certificate of `poly_roots`.

    Returns
    -------
    roots : jax.Array
        complex, shape (..., n): z after the two corrections.
    certified : jax.Array
        bool, shape (...): the discs are disjoint, each within the tolerance, and every
        root finite. Iterates far from the roots, roots on the imaginary axis and
        multiple roots are never certified.

    Raises
    ------
    ValueError
        For shapes that do not match, or tol not a finite number > 0.

    Examples
    --------
    >>> import jax.numpy as jnp
    >>> c = jnp.array([2.0, 3.0, 1.0])  # (s + 1)(s + 2)
    >>> z, ok = certify_roots(c, jnp.array([-1.0000001, -1.9999999]))
    >>> [round(float(x.real), 12) for x in z], bool(ok)
    ([-1.0, -2.0], True)
    >>> bool(certify_roots(c, jnp.array([-1.001, -1.998]))[1])  # not close enough
    False
    """
    c, z = jnp.asarray(c), jnp.asarray(z)
    if c.ndim < 1 or z.shape != c.shape[:-1] + (c.shape[-1] - 1,) or z.shape[-1] < 1:
        raise ValueError(
            f"z must have shape c.shape[:-1] + (n,) for c of shape (..., n + 1), n >= 1; got "
            f"c {c.shape} and z {z.shape}"
        )
    if isinstance(tol, bool) or not (isinstance(tol, (int, float)) and 0 < tol < float("inf")):
        raise ValueError(f"tol must be a finite number > 0; got {tol!r}")
    zz = z.astype(jnp.result_type(c.dtype, jnp.complex64))
    r, ok = _certify_jit(c.reshape(-1, c.shape[-1]), zz.reshape(-1, z.shape[-1]), float(tol))
    return r.reshape(z.shape), ok.reshape(z.shape[:-1])
