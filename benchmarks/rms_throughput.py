"""Throughput, accuracy and first-call time of `jaxsusp.rms`: root iteration vs eigenvalues.

Times U, Phi and gamma on a 256 x 256 (eps2, eps4) grid at eps1 = 0.15, eps3 = 0.2,
after compilation, with no XLA flag set, for

- ``new``: the default path, which a batch this large takes: the wide layout (real
  pairs, one array per pole) with the certified Bairstow factorisation of Q,
  eigenvalues only for the designs it cannot certify (the count is printed);
- ``old``: the compact layout (complex arrays over the poles, vmapped per design) with
  every root from companion-matrix eigenvalues (the private switch ``roots="eig"``),
  which is what a single design or a batch under 4096 designs takes, in the same run;
- ``numpy``: a NumPy-vectorised trapezoid rule on 4001 points of r in [0, 20], timed
  on a block of grid rows (designs/s).

Beside each: the largest relative error of U, Phi, gamma against a tight
scipy.integrate.quad reference on a sample of designs (grid corners and the lightly
damped design of docs/model.md §6). Then, unless ``--no-first-call``, the first call
of ``rms`` on one design in a fresh process with an empty compilation cache (import
excluded), for both paths. The load average is printed: on a shared machine the
absolute rates scale with the CPU share this process gets, the ratios much less.

    python benchmarks/rms_throughput.py [--n 256] [--repeat 7] [--no-first-call]
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import jax

jax.config.update("jax_enable_x64", True)

import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402

import jaxsusp  # noqa: E402
from jaxsusp.model import polynomials as P  # noqa: E402
from jaxsusp.model.design import broadcast_design  # noqa: E402

RMS = sys.modules["jaxsusp.criteria.rms"]
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from reference import rms_ref, transfer_polys  # noqa: E402

FIRST_CALL = r"""
import json, sys, time
import jax
jax.config.update("jax_enable_x64", True)
import jaxsusp
rms_mod = sys.modules["jaxsusp.criteria.rms"]
d = jaxsusp.Design(0.15, 5.0, 0.2, 0.3)
t, c = time.perf_counter(), time.process_time()
if sys.argv[1] == "new":
    jax.block_until_ready(jaxsusp.rms(d))
else:
    jax.block_until_ready(rms_mod._rms(d, 0.0, 20.0, roots="eig"))
print(json.dumps({"wall": time.perf_counter() - t, "cpu": time.process_time() - c}))
"""


def trapezoid_rms(e1, e2, e3, e4, n_points=4001, r_range=(0.0, 20.0)):
    """NumPy baseline: the transfer functions on a uniform grid, trapezoid rule, vectorised."""
    r = np.linspace(*r_range, n_points)
    s = 1j * r
    e2, e4 = e2[..., None], e4[..., None]
    N = 1 + e4 * s
    P_ = e2 + e4 * s
    Q = e1 * e3 * s**4 * P_ + (1 + e1) * e3 * s**2 * N + s**2 * P_ + N
    u2 = np.abs(s**2 * N / Q) ** 2
    eta2 = np.abs(s**2 * P_ / Q) ** 2
    tau2 = np.abs(e3 * s**2 * (e1 * s**2 * P_ + (1 + e1) * N) / Q) ** 2
    w = r_range[1] - r_range[0]
    return tuple(np.sqrt(np.trapezoid(x, r, axis=-1) / w) for x in (u2, eta2, tau2))


def times(fn, repeat):
    """(min, median) wall seconds and the median process CPU seconds of `repeat` runs."""
    walls, cpus = [], []
    for _ in range(repeat):
        t, c = time.perf_counter(), time.process_time()
        jax.block_until_ready(fn())
        walls.append(time.perf_counter() - t)
        cpus.append(time.process_time() - c)
    return min(walls), statistics.median(walls), statistics.median(cpus)


def first_call(path):
    """Wall and CPU seconds of the first `rms` call in a fresh process, empty cache."""
    with tempfile.TemporaryDirectory(prefix="jaxsusp-cache-") as d:
        env = dict(os.environ, JAXSUSP_CACHE_DIR=d, JAX_COMPILATION_CACHE_DIR=d)
        res = subprocess.run(
            [sys.executable, "-c", FIRST_CALL, path],
            env=env,
            capture_output=True,
            text=True,
            timeout=600,
        )
    if res.returncode != 0:
        return None
    return json.loads(res.stdout.strip().splitlines()[-1])


def errors(samples):
    """Largest relative error against quad for the new path, the old path and NumPy."""
    err = {"new": 0.0, "old": 0.0, "numpy": 0.0}
    for d in samples:
        ref = np.array(rms_ref(transfer_polys(*d)))
        design = jaxsusp.Design(*d)
        for key, roots in (("new", "iterate"), ("old", "eig")):
            got = np.array(RMS._rms(design, 0.0, 20.0, roots=roots))
            err[key] = max(err[key], float(np.max(np.abs(got - ref) / ref)))
        trap = np.array(trapezoid_rms(d[0], np.array(d[1]), d[2], np.array(d[3])))
        err["numpy"] = max(err["numpy"], float(np.max(np.abs(trap - ref) / ref)))
    return err


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=256, help="grid points per axis")
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--numpy-rows", type=int, default=16, help="grid rows the NumPy rule times")
    ap.add_argument("--no-first-call", action="store_true")
    args = ap.parse_args()
    print(
        f"XLA_FLAGS={os.environ.get('XLA_FLAGS', '')!r}  cpus={os.cpu_count()}  "
        f"load average {os.getloadavg()[0]:.1f}"
    )
    e2, e4 = np.meshgrid(
        np.geomspace(1.05, 20.0, args.n), np.geomspace(0.02, 20.0, args.n), indexing="ij"
    )
    n = e2.size
    design = jaxsusp.Design(0.15, jnp.asarray(e2), 0.2, jnp.asarray(e4))
    r1, r2 = jnp.asarray(0.0), jnp.asarray(20.0)
    rows = {}
    for key, roots in (("new", "iterate"), ("old", "eig")):
        jax.block_until_ready(RMS._rms(design, r1, r2, roots=roots))  # compile
        rows[key] = times(lambda roots=roots: RMS._rms(design, r1, r2, roots=roots), args.repeat)
    k = args.numpy_rows
    t_np = times(lambda: trapezoid_rms(0.15, e2[:k], 0.2, e4[:k]), max(1, args.repeat // 3))
    rows["numpy"] = tuple(x * n / e2[:k].size for x in t_np)
    q = jax.vmap(lambda d: P.polynomials(d)[0])(broadcast_design(design)[0])
    fallback = int(np.sum(~np.asarray(P.poly_roots_status(q)[1])))
    samples = [(0.15, 1.05, 0.2, 0.02), (0.15, 5.18, 0.2, 1.8)]
    samples += [(0.15, a, 0.2, b) for a in (1.05, 20.0) for b in (0.02, 20.0)]
    err = errors(samples)
    print(f"designs: {n} ({args.n} x {args.n}), devices: {jax.devices()}")
    print(f"new path: {fallback} of {n} designs took the eigenvalue fallback")
    print(
        f"{'path':6s} {'designs/s (best)':>17s} {'(median)':>10s} {'cpu/wall':>9s} {'max rel err':>12s}"
    )
    for key, (best, median, cpu) in rows.items():
        print(f"{key:6s} {n / best:17.4g} {n / median:10.4g} {cpu / median:9.2f} {err[key]:12.2e}")
    print(
        f"ratio new / old: {rows['old'][0] / rows['new'][0]:.2f} (best), "
        f"{rows['old'][1] / rows['new'][1]:.2f} (median); new / numpy: "
        f"{rows['numpy'][0] / rows['new'][0]:.0f}"
    )
    if not args.no_first_call:
        for key in ("new", "old"):
            fc = first_call(key)
            print(
                f"first call, one design, fresh process, empty cache, {key}: "
                + ("failed" if fc is None else f"{fc['wall']:.2f} s wall, {fc['cpu']:.2f} s cpu")
            )
    print(f"load average at the end: {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
