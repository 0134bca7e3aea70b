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
excluded), for both paths, and of a batch of 4096 designs (the smallest that takes the
wide layout: its compile). The load average is printed: on a shared machine the
absolute rates scale with the CPU share this process gets, the ratios much less; the
designs per CPU second of the process (all its threads) depend far less on the load.

``--baseline DIR`` times another copy of the package (DIR holds its ``jaxsusp/``,
e.g. ``git archive main jaxsusp | tar -x -C DIR``) in the same run: ``--rounds``
rounds, each a fresh process of this tree's then DIR's (the throughput part only), and
the best and median over the rounds of each process' best and median.

    python benchmarks/rms_throughput.py [--n 256] [--repeat 7] [--no-first-call]
    python benchmarks/rms_throughput.py --baseline DIR [--rounds 3] [--no-first-call]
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

RMS = sys.modules["jaxsusp.criteria.integrals"]
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from reference import rms_ref, transfer_polys  # noqa: E402

FIRST_CALL = r"""
import json, sys, time
import jax
jax.config.update("jax_enable_x64", True)
import jaxsusp
rms_mod = sys.modules["jaxsusp.criteria.integrals"]
d = jaxsusp.Design(0.15, 5.0, 0.2, 0.3)
if sys.argv[1] == "wide":
    import numpy as np
    d = jaxsusp.Design(0.15, np.geomspace(1.05, 20.0, 4096), 0.2, 0.3)
t, c = time.perf_counter(), time.process_time()
if sys.argv[1] in ("new", "wide"):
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


def first_call(path, pythonpath=None):
    """Wall and CPU seconds of the first `rms` call in a fresh process, empty cache."""
    with tempfile.TemporaryDirectory(prefix="jaxsusp-cache-") as d:
        env = dict(os.environ, JAXSUSP_CACHE_DIR=d, JAX_COMPILATION_CACHE_DIR=d)
        if pythonpath is not None:
            env["PYTHONPATH"] = pythonpath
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


def measure(args):
    """The throughput rows {path: (best s, median s, median CPU s)}, errors, fallback count."""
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
    return rows, errors(samples), fallback


def print_rows(n, rows, err, fallback):
    print(f"designs: {n} ({int(n**0.5)} x {int(n**0.5)}), devices: {jax.devices()}")
    print(f"new path: {fallback} of {n} designs took the eigenvalue fallback")
    print(
        f"{'path':6s} {'designs/s (best)':>17s} {'(median)':>10s} {'cpu/wall':>9s} "
        f"{'designs/cpu-s':>14s} {'max rel err':>12s}"
    )
    for key, (best, median, cpu) in rows.items():
        print(
            f"{key:6s} {n / best:17.4g} {n / median:10.4g} {cpu / median:9.2f} "
            f"{n / cpu:14.4g} {err[key]:12.2e}"
        )
    print(
        f"ratio new / old: {rows['old'][0] / rows['new'][0]:.2f} (best), "
        f"{rows['old'][1] / rows['new'][1]:.2f} (median); new / numpy: "
        f"{rows['numpy'][0] / rows['new'][0]:.0f}"
    )


def compare(args):
    """This tree against --baseline, process-interleaved rounds of `measure`."""
    here = str(Path(__file__).resolve().parents[1])
    versions = [("this tree", here), (Path(args.baseline).name, str(Path(args.baseline)))]
    cmd = [sys.executable, __file__, "--child", "--n", str(args.n), "--repeat", str(args.repeat)]
    got = {name: [] for name, _ in versions}
    for _ in range(args.rounds):
        for name, path in versions:
            env = dict(os.environ, PYTHONPATH=path)
            res = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=1200)
            if res.returncode != 0:
                print(f"{name}: failed\n{res.stderr[-2000:]}")
                return
            got[name].append(json.loads(res.stdout.strip().splitlines()[-1]))
    n = args.n * args.n
    for name, runs in got.items():
        print(f"{name}: {runs[0]['package']}")
    print(f"new path (the default, wide layout), {args.rounds} rounds, designs/s:")
    print(
        f"{'version':12s} {'best':>10s} {'median':>10s} {'designs/cpu-s':>14s} "
        f"{'cpu/wall':>9s} {'numpy':>9s} {'fallback':>9s} {'max rel err':>12s}"
    )
    for name, runs in got.items():
        best = min(r["rows"]["new"][0] for r in runs)
        median = statistics.median(r["rows"]["new"][1] for r in runs)
        cpu = statistics.median(r["rows"]["new"][2] for r in runs)
        numpy = statistics.median(r["rows"]["numpy"][1] for r in runs)
        print(
            f"{name:12s} {n / best:10.4g} {n / median:10.4g} {n / cpu:14.4g} "
            f"{cpu / median:9.2f} {n / numpy:9.4g} {runs[0]['fallback']:9d} "
            f"{runs[0]['err']['new']:12.2e}"
        )
    if not args.no_first_call:
        for key in ("new", "wide"):
            for name, path in versions:
                fc = first_call(key, path)
                print(
                    f"first call, {'one design' if key == 'new' else '4096 designs'}, fresh "
                    f"process, empty cache, {name}: "
                    + (
                        "failed"
                        if fc is None
                        else f"{fc['wall']:.2f} s wall, {fc['cpu']:.2f} s cpu"
                    )
                )


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=256, help="grid points per axis")
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--numpy-rows", type=int, default=16, help="grid rows the NumPy rule times")
    ap.add_argument("--no-first-call", action="store_true")
    ap.add_argument("--baseline", help="a directory holding another jaxsusp/, timed beside")
    ap.add_argument("--rounds", type=int, default=3, help="interleaved rounds with --baseline")
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        rows, err, fallback = measure(args)
        out = {"rows": rows, "err": err, "fallback": fallback, "package": jaxsusp.__file__}
        print(json.dumps(out))
        return
    print(
        f"XLA_FLAGS={os.environ.get('XLA_FLAGS', '')!r}  cpus={os.cpu_count()}  "
        f"load average {os.getloadavg()[0]:.1f}"
    )
    if args.baseline:
        compare(args)
    else:
        print_rows(args.n * args.n, *measure(args))
        if not args.no_first_call:
            for key, what in (
                ("new", "one design"),
                ("old", "one design"),
                ("wide", "4096 designs"),
            ):
                fc = first_call(key)
                print(
                    f"first call, {what}, fresh process, empty cache, {key}: "
                    + (
                        "failed"
                        if fc is None
                        else f"{fc['wall']:.2f} s wall, {fc['cpu']:.2f} s cpu"
                    )
                )
    print(f"load average at the end: {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
