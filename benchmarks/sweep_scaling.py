"""Sweep throughput and peak memory against grid size: is the cost linear, is memory bounded?

For each size N in 1e4 ... 1e8 (up to --max) a fresh subprocess runs a 4-D grid of
exactly N designs (10 eps1 x 10 eps3 x eps2 x eps4), after compiling on one warm-up
chunk, and reports designs/s and its peak resident memory (ru_maxrss), beside the
baseline: one bare `jaxsusp.rms` call on a chunk-sized batch, timed in the same
process. The last line is the ratio of time per design at the largest size to
that at 1e5: 1.0 is perfectly linear.

With --zarr, each size also runs `run_spec` to a ``.zarr`` store in-process and,
with --workers N, on a `distributed.LocalCluster` of N single-threaded worker
processes (each warmed up first), reporting time, designs/s, the client's peak
RSS and each worker's, against the in-process in-memory sweep of the same run
(the ``ratio`` column: designs/s over the in-memory rate). Sizes above 1e7 skip
the in-memory run (its result alone is 2.4 GB at 1e8).

With --nonlinear N, it instead runs a nonlinear steady-state sweep of N cases
(16 conductances x N/16 frequencies, Z = 1 cm) in memory and, with --workers,
on the cluster; the ``non-finite`` column then counts unconverged cases.

    python benchmarks/sweep_scaling.py [--max 1e6] [--devices 2] [--chunk-size N]
    python benchmarks/sweep_scaling.py --zarr --workers 2 --max 1e7
    python benchmarks/sweep_scaling.py --nonlinear 1024 --workers 2
"""

import argparse
import json
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time

SIZES = (10_000, 100_000, 1_000_000, 10_000_000, 100_000_000)


def _spec(n: int) -> dict:
    """A 4-D linear spec of exactly n designs."""
    rest = n // 100
    n2 = 10 ** (len(str(rest)) // 2) if rest >= 10 else 1
    n4 = rest // n2
    assert 100 * n2 * n4 == n, n
    return {
        "axes": {
            "eps1": {"linspace": [0.1, 0.25, 10]},
            "eps3": {"geomspace": [0.1, 1.0, 10]},
            "eps2": {"geomspace": [1.05, 20.0, n2]},
            "eps4": {"geomspace": [0.02, 20.0, n4]},
        },
    }


def _nonlinear_spec(n: int) -> dict:
    """A nonlinear spec of n cases: 16 conductances x n/16 road frequencies, Z = 1 cm."""
    assert n % 16 == 0, n
    return {
        "axes": {
            "C": {"geomspace": [1e-9, 1e-7, 16]},
            "frequency": {"geomspace": [0.5, 20.0, n // 16]},
        },
        "fixed": {"amplitude": 0.01},
        "options": {"model": "nonlinear"},
    }


def _warm_nonlinear(cs: int) -> None:
    from jaxsusp.sweeps import sweep

    axes = {"C": {"geomspace": [1e-9, 1e-7, 4]}, "frequency": [1.0, 5.0]}
    sweep(axes, {"amplitude": 0.01}, chunk_size=cs, progress=False, model="nonlinear")


def _peak_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def _baseline(cs: int, n: int) -> float:
    """Seconds per design of one bare `jaxsusp.rms` call on a chunk-sized batch."""
    import jax
    import numpy as np

    import jaxsusp

    m = min(cs, n)
    d = jaxsusp.Design(np.full(m, 0.15), np.geomspace(1.05, 20.0, m), 0.2, np.full(m, 1.0))
    jax.block_until_ready(jaxsusp.rms(d))
    times = []
    for _ in range(5):
        t0 = time.perf_counter()
        jax.block_until_ready(jaxsusp.rms(d))
        times.append((time.perf_counter() - t0) / m)
    return min(times)


def _warm(cs: int) -> None:
    """Compile the sweep kernel for chunks of ``cs`` designs (the grids' padded size)."""
    import numpy as np

    from jaxsusp.sweeps import sweep

    fixed = {"eps1": 0.15, "eps2": 3.0, "eps3": 0.2}
    sweep({"eps4": np.geomspace(0.02, 20.0, cs)}, fixed, chunk_size=cs, progress=False)


def child(n: int, mode: str, chunk_size, repeat: int, workers: int) -> None:
    import jax
    import numpy as np

    from jaxsusp.sweeps import DEFAULT_CHUNK_SIZE, NONLINEAR_CHUNK_SIZE, sweep

    nonlinear = mode.startswith("nl-")
    default = NONLINEAR_CHUNK_SIZE if nonlinear else DEFAULT_CHUNK_SIZE
    cs = min(chunk_size or default, n)
    spec = _nonlinear_spec(n) if nonlinear else _spec(n)
    row = {"n": n, "mode": mode, "chunk_size": cs, "devices": len(jax.devices())}
    if nonlinear:
        row.update(_nonlinear_run(spec, cs, mode, workers))
    elif mode == "memory":
        _warm(cs)
        times = []
        for _ in range(repeat if n <= 100_000 else 1):
            t0 = time.perf_counter()
            r = sweep(spec["axes"], {}, chunk_size=cs, progress=False)
            times.append(time.perf_counter() - t0)
        row.update(seconds=min(times), nonfinite=int(n - np.isfinite(r.U).sum()))
        row["rms_s_per_design"] = _baseline(cs, n)
    else:
        tmp = tempfile.mkdtemp(prefix="sweep_scaling.")
        try:
            row.update(_zarr_run(spec, tmp, cs, workers if mode == "dask" else None))
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
    row["peak_mb"] = _peak_mb()
    print(json.dumps(row))


def _nonlinear_run(spec, cs: int, mode: str, workers: int) -> dict:
    """Seconds of a nonlinear sweep in memory (nl-memory) or to .zarr on workers (nl-dask)."""
    from jaxsusp.sweeps import run_spec, sweep

    if mode == "nl-memory":
        _warm_nonlinear(cs)
        t0 = time.perf_counter()
        r = sweep(spec["axes"], spec["fixed"], chunk_size=cs, progress=False, model="nonlinear")
        return {"seconds": time.perf_counter() - t0, "nonfinite": int((~r.converged).sum())}
    from distributed import Client, LocalCluster

    tmp = tempfile.mkdtemp(prefix="sweep_scaling.")
    try:
        with (
            LocalCluster(
                n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None
            ) as cluster,
            Client(cluster) as client,
        ):
            client.run(_warm_nonlinear, cs)
            t0 = time.perf_counter()
            run = run_spec(
                spec, os.path.join(tmp, "nl.zarr"), chunk_size=cs, progress=False, scheduler=client
            )
            seconds = time.perf_counter() - t0
            worker_mb = sorted(client.run(_peak_mb).values())
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return {"seconds": seconds, "nonfinite": run.nonfinite, "worker_peak_mb": worker_mb}


def _zarr_run(spec, tmp: str, cs: int, workers) -> dict:
    from jaxsusp.sweeps import run_spec

    out = os.path.join(tmp, "out.zarr")
    if workers is None:
        _warm(cs)
        t0 = time.perf_counter()
        run = run_spec(spec, out, chunk_size=cs, progress=False)
        return {"seconds": time.perf_counter() - t0, "nonfinite": run.nonfinite}
    from distributed import Client, LocalCluster

    with (
        LocalCluster(
            n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None
        ) as cluster,
        Client(cluster) as client,
    ):
        client.run(_warm, cs)
        t0 = time.perf_counter()
        run = run_spec(spec, out, chunk_size=cs, progress=False, scheduler=client)
        seconds = time.perf_counter() - t0
        worker_mb = sorted(client.run(_peak_mb).values())
    return {"seconds": seconds, "nonfinite": run.nonfinite, "worker_peak_mb": worker_mb}


def _run_child(n, mode, args, env) -> dict:
    cmd = [sys.executable, __file__, "--child", str(n), "--mode", mode]
    cmd += ["--repeat", str(args.repeat), "--workers", str(args.workers)]
    if args.chunk_size:
        cmd += ["--chunk-size", str(args.chunk_size)]
    out = subprocess.run(cmd, env=env, check=True, capture_output=True, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--max", type=float, default=1e7, help="largest size (default 1e7)")
    p.add_argument("--min", type=float, default=1e4, help="smallest size (default 1e4)")
    p.add_argument("--devices", type=int, default=1, help="forced host devices (XLA_FLAGS)")
    p.add_argument("--chunk-size", type=int, default=None)
    p.add_argument("--repeat", type=int, default=3, help="runs per size for N <= 1e5")
    p.add_argument("--zarr", action="store_true", help="also run_spec to .zarr in-process")
    p.add_argument("--workers", type=int, default=0, help="with --zarr: also on N Dask workers")
    p.add_argument(
        "--nonlinear",
        type=int,
        default=0,
        metavar="N",
        help="instead: a nonlinear sweep of N cases, in memory and (with --workers) on Dask",
    )
    p.add_argument("--child", type=int, default=None, help=argparse.SUPPRESS)
    p.add_argument("--mode", default="memory", help=argparse.SUPPRESS)
    args = p.parse_args()
    if args.child is not None:
        child(args.child, args.mode, args.chunk_size, args.repeat, args.workers)
        return
    env = dict(os.environ)
    if args.devices > 1:
        env["XLA_FLAGS"] = f"--xla_force_host_platform_device_count={args.devices}"
    modes = ["memory"] + (["zarr"] if args.zarr else []) + (["dask"] if args.workers else [])
    sizes = [n for n in SIZES if args.min <= n <= args.max]
    if args.nonlinear:
        modes = ["nl-memory"] + (["nl-dask"] if args.workers else [])
        sizes = [args.nonlinear]
    print(
        f"{'designs':>11} {'mode':>7} {'seconds':>9} {'designs/s':>11} {'ratio':>6}"
        f" {'rms designs/s':>14} {'peak RSS MB':>12} {'worker peak MB':>15}"
    )
    per = {}
    for n in sizes:
        rate0 = None
        for mode in modes:
            if mode == "memory" and n > 10_000_000:
                continue
            r = _run_child(n, mode, args, env)
            rate = n / r["seconds"]
            if mode == "nl-memory":
                rate0 = rate
            if mode == "memory":
                rate0, per[n] = rate, r["seconds"] / n
            base = f"{1 / r['rms_s_per_design']:>14,.0f}" if "rms_s_per_design" in r else " " * 14
            ratio = f"{rate / rate0:>6.2f}" if rate0 else " " * 6
            wmb = "/".join(f"{m:,.0f}" for m in r.get("worker_peak_mb", [])) or "-"
            print(
                f"{n:>11,} {mode:>7} {r['seconds']:>9.2f} {rate:>11,.0f} {ratio}"
                f" {base} {r['peak_mb']:>12,.0f} {wmb:>15}"
                f"  (chunk {r['chunk_size']}, {r['nonfinite']} non-finite)",
                flush=True,
            )
    big = max(per) if per else 0
    if 100_000 in per and big > 100_000:
        print(f"time per design at {big:.0e} / at 1e5: {per[big] / per[100_000]:.2f}")


if __name__ == "__main__":
    main()
