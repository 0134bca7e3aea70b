"""Benchmark: lines of minima and Pareto fronts, against SciPy, optax and pymoo NSGA-II.

Measures in one process, after compilation (least of 3 runs, `jax.block_until_ready`),
with the first call's time (tracing and compilation included) beside it:

- `minima_line` (ride, eps1 = 0.15, eps3 = 0.2) on 200 values of eps2, by the default
  Newton path and by ``refine="optax"`` (the first version's L-BFGS path);
- `pareto_front` (same pair, n = 64), both paths;
- the same line by a SciPy loop: `minimize_scalar` (bounded, log eps4, xatol 1e-10)
  per point on U from `scipy.integrate.quad` of docs/model.md §4's transfer functions
  written with numpy.polynomial (no jaxsusp code), timed on a subset and scaled;
- pymoo NSGA-II (population 100, 200 generations, seed 1) on the same ride front over
  the same box in (log(eps2 - 1), log eps4), with a jitted `jaxsusp.rms` evaluating
  each generation (compiled before the clock starts): its time, and a check that the
  exact front lies on or below every NSGA-II point to 1e-9 (the exact least U at each
  point's Phi is solved for directly, by `alternatives`' equal-Phi point of that design),
  with NSGA-II's largest and median gap above it.

``--baseline DIR`` also times the line and the front of another copy of the package
(DIR holds its ``jaxsusp/``; e.g. the version before a change, from ``git archive``)
in a subprocess, so old and new figures come from the same run.

Run: python benchmarks/optimise.py [--points 200] [--scipy-points 40] [--baseline DIR]
"""

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time

import jax
import numpy as np
from numpy.polynomial import Polynomial as Poly
from scipy.integrate import quad
from scipy.optimize import minimize_scalar

E1, E3 = 0.15, 0.2
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

TIMING = r"""
import json, sys, time
import jax
jax.config.update("jax_enable_x64", True)
import numpy as np
import jaxsusp.optimise as opt
n, kw = int(sys.argv[1]), json.loads(sys.argv[2])
eps2 = np.geomspace(1.05, 20.0, n)
out = {}
for name, f in [
    ("line", lambda: opt.minima_line(0.15, 0.2, eps2, "ride", **kw)),
    ("front", lambda: opt.pareto_front(0.15, 0.2, "ride", n=64, **kw)),
]:
    t = time.perf_counter()
    r = jax.block_until_ready(f())
    first = time.perf_counter() - t
    warm = []
    for _ in range(3):
        t = time.perf_counter()
        jax.block_until_ready(f())
        warm.append(time.perf_counter() - t)
    out[name] = {"first": first, "warm": min(warm), "converged": int(np.sum(r.converged))}
    out[name + "_eps4"] = np.asarray(r.eps4).tolist()
print(json.dumps(out))
"""


def timings(points, kw, pythonpath=None):
    """Line and front timings of one package version, in a fresh subprocess."""
    env = dict(os.environ)
    # This checkout's jaxsusp unless another copy is named (the child runs elsewhere).
    env["PYTHONPATH"] = pythonpath or ROOT
    res = subprocess.run(
        [sys.executable, "-c", TIMING, str(points), json.dumps(kw)],
        env=env,
        capture_output=True,
        text=True,
        cwd=tempfile.gettempdir(),
        timeout=1800,
    )
    if res.returncode != 0:
        raise RuntimeError(res.stderr[-2000:])
    return json.loads(res.stdout.strip().splitlines()[-1])


def u_rms(e1, e2, e3, e4, r2=20.0):
    s = Poly([0.0, 1.0])
    n, p = Poly([1.0, e4]), Poly([e2, e4])
    q = e1 * e3 * s**4 * p + (1 + e1) * e3 * s**2 * n + s**2 * p + n
    a = s**2 * n
    peaks = sorted(abs(z) for z in q.roots() if abs(z) < r2)
    val, _ = quad(
        lambda r: abs(a(1j * r) / q(1j * r)) ** 2,
        0.0,
        r2,
        points=peaks,
        limit=200,
        epsabs=0.0,
        epsrel=1e-12,
    )
    return math.sqrt(val / r2)


def scipy_line(e1, e3, eps2):
    out = []
    for e2 in eps2:
        res = minimize_scalar(
            lambda b, e2=e2: u_rms(e1, e2, e3, math.exp(b)),
            bounds=(-4.6, 3.9),
            method="bounded",
            options={"xatol": 1e-10},
        )
        out.append(math.exp(res.x))
    return np.array(out)


def nsga2(seed=1):
    """pymoo NSGA-II (100 x 200) on (U, Phi) over the box: (time s, U, Phi of its front,
    and its points in (log(eps2 - 1), log eps4))."""
    import jax.numpy as jnp
    from pymoo.algorithms.moo.nsga2 import NSGA2
    from pymoo.core.problem import Problem
    from pymoo.optimize import minimize

    import jaxsusp

    lo = np.array([math.log(0.02), math.log(0.01)])
    hi = np.array([math.log(19.0), math.log(50.0)])

    @jax.jit
    def objectives(x):
        c = jaxsusp.rms(jaxsusp.Design(E1, 1.0 + jnp.exp(x[:, 0]), E3, jnp.exp(x[:, 1])))
        return jnp.stack([c.U, c.Phi], axis=1)

    class Ride(Problem):
        def __init__(self):
            super().__init__(n_var=2, n_obj=2, xl=lo, xu=hi)

        def _evaluate(self, x, out, *args, **kwargs):
            out["F"] = np.asarray(objectives(jnp.asarray(x)))

    jax.block_until_ready(objectives(jnp.zeros((100, 2))))
    t = time.perf_counter()
    res = minimize(Ride(), NSGA2(pop_size=100), ("n_gen", 200), seed=seed, verbose=False)
    elapsed = time.perf_counter() - t
    return elapsed, res.F[:, 0], res.F[:, 1], res.X


def exact_at(phi, x, front):
    """The exact least U subject to Phi <= phi, solved for at each NSGA-II point.

    Below the Phi of the least U (the front's last level) the constraint is active, so
    the least U subject to Phi <= phi is the least U at Phi = phi: the paper's point 3
    of that NSGA-II design (`alternatives`' ``same_Phi``: equal Phi, least criterion,
    refined by the Newton-KKT core from its own grid start). Beyond it the least U
    over the box is the front's last value. f*(L) does not increase with L, so where
    a solve does not converge the least converged value at a level <= phi (the
    front's own levels included) bounds it from above.
    """
    import jaxsusp
    from jaxsusp.optimise import alternatives

    top = float(front.Phi[-1])
    value, converged = np.full(len(phi), float(front.value[-1])), np.ones(len(phi), bool)
    for i in np.flatnonzero(phi < top):
        d = jaxsusp.Design(E1, 1.0 + math.exp(x[i, 0]), E3, math.exp(x[i, 1]))
        alt = alternatives(d, "ride")
        value[i], converged[i] = float(alt.value[2]), bool(alt.converged[1])
    known_l = np.concatenate([np.asarray(front.Phi), phi[converged]])
    known_u = np.concatenate([np.asarray(front.value), value[converged]])
    bound = np.array([known_u[known_l <= p * (1 + 1e-15)].min() for p in phi])
    return np.where(converged, value, bound), converged


def best_of(f, repeat=3):
    t = time.perf_counter()
    jax.block_until_ready(f())
    first = time.perf_counter() - t
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        jax.block_until_ready(f())
        times.append(time.perf_counter() - t)
    return first, min(times)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--points", type=int, default=200)
    ap.add_argument("--scipy-points", type=int, default=40)
    ap.add_argument("--baseline", default=None, help="directory holding another jaxsusp")
    args = ap.parse_args()
    jax.config.update("jax_enable_x64", True)
    sys.path.insert(0, ROOT)  # this checkout's jaxsusp, as the subprocesses use
    from jaxsusp.optimise import minima_line, pareto_front

    with open("/proc/loadavg") as f:
        print(f"load average at start: {f.read().split()[0]} on {os.cpu_count()} CPUs")
    eps2 = np.geomspace(1.05, 20.0, args.points)
    rows = []
    for refine in ("newton", "optax"):
        kw = dict(refine=refine)
        t_l = best_of(lambda kw=kw: minima_line(E1, E3, eps2, "ride", **kw))
        t_f = best_of(lambda kw=kw: pareto_front(E1, E3, "ride", n=64, **kw))
        rows.append((f"this tree, refine={refine}", t_l, t_f))
    if args.baseline:
        b = timings(args.points, {}, args.baseline)
        rows.append(
            (
                "baseline",
                (b["line"]["first"], b["line"]["warm"]),
                (b["front"]["first"], b["front"]["warm"]),
            )
        )
    print(
        f"{'version':28s} {'line first':>10s} {'line warm':>10s} {'front first':>12s} {'front warm':>11s}"
    )
    for name, (l1, lw), (f1, fw) in rows:
        print(f"{name:28s} {l1:9.2f}s {lw:9.3f}s {f1:11.2f}s {fw:10.3f}s")

    line = minima_line(E1, E3, eps2, "ride")
    front = pareto_front(E1, E3, "ride", n=64)
    print(
        f"converged: line {int(np.sum(line.converged))}/{args.points}, "
        f"front {int(np.sum(front.converged))}/64"
    )
    if args.baseline:
        d_line = np.max(np.abs(np.asarray(line.eps4) / np.asarray(b["line_eps4"]) - 1))
        d_front = np.max(np.abs(np.asarray(front.eps4) / np.asarray(b["front_eps4"]) - 1))
        print(f"max rel. diff from the baseline: line eps4 {d_line:.1e}, front eps4 {d_front:.1e}")

    k = np.linspace(0, args.points - 1, args.scipy_points).round().astype(int)
    t = time.perf_counter()
    ref = scipy_line(E1, E3, eps2[k])
    t_scipy = (time.perf_counter() - t) * args.points / args.scipy_points
    err = np.max(np.abs(np.asarray(line.eps4)[k] - ref) / ref)
    t_line = rows[0][1][1]
    print(
        f"SciPy loop (minimize_scalar on quad U): {t_scipy:.2f} s for {args.points} points "
        f"(timed on {args.scipy_points}); ratio SciPy / jaxsusp line {t_scipy / t_line:.0f}x; "
        f"max rel. diff in eps4 {err:.1e}"
    )

    t_nsga, u_n, phi_n, x_n = nsga2()
    u_exact, ok = exact_at(phi_n, x_n, front)
    gap = u_n / u_exact - 1.0
    below = bool(np.all(u_exact <= u_n * (1.0 + 1e-9)))
    print(
        f"pymoo NSGA-II (100 x 200): {t_nsga:.2f} s, {len(u_n)} points; exact front (64 "
        f"levels, warm) {rows[0][2][1]:.3f} s; exact front on or below every NSGA-II point "
        f"to 1e-9: {below} (exact solves converged {int(np.sum(ok))}/{len(ok)}); "
        f"NSGA-II above it by at most {gap.max():.1e}, median {np.median(gap):.1e}"
    )


if __name__ == "__main__":
    main()
