"""Soak: repeat the heaviest vmapped programs and a new user's study loop, with a watchdog.

A child process (fresh, no XLA flag set) runs these programs in rotation until the time
is up, compiling each once (with the jaxsusp compilation cache unless ``--no-cache``):

- ``rms_grid``: `jaxsusp.rms` on a 512 x 512 (eps2, eps4) grid;
- ``road_batch``: `jaxsusp.criteria.road_response` of 4096 designs on a class C road at 25 m/s;
- ``comfort``: `jaxsusp.optimise.comfort_optimum` of the paper's car at 8 speeds;
- ``nonlinear``: `jaxsusp.nonlinear.frequency_response`, 2 amplitudes x 4 frequencies;
- ``study``: for eps2 in (1.5, 2.0, 2.5): `size_hardware(car, eps2, 0.3478)`,
  `car.with_reservoir`, `nonlinear.frequency_response` (2 amplitudes x 8 frequencies),
  `criteria.road_response(car.design(R_F), ..., "C", 25.0)`, `optimise.comfort_optimum(..., "C", 25.0)`.

Every call is guarded by `faulthandler.dump_traceback_later` (``--call-timeout`` s): a
call that hangs has every thread's stack written to stderr and the child exits; the
parent also kills the child past its own deadline. The report gives, per program, the
iterations and the first (compile) and median later times, then any hang with its
stacks, and the child's peak resident memory.

    python benchmarks/soak.py [--minutes 3] [--call-timeout 300] [--no-cache]
"""

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import time

CHILD = r"""
import faulthandler, json, resource, sys, time, warnings
import jax
jax.config.update("jax_enable_x64", True)
import numpy as np
import jaxsusp
import jaxsusp.nonlinear as nonlinear
from jaxsusp import criteria, optimise

deadline, call_timeout, use_cache = float(sys.argv[1]), float(sys.argv[2]), sys.argv[3] == "1"
if use_cache:
    jaxsusp.enable_compilation_cache()
warnings.simplefilter("ignore")
car = jaxsusp.QuarterCar.paper_table1()
e2, e4 = np.meshgrid(np.geomspace(1.05, 20.0, 512), np.geomspace(0.02, 20.0, 512), indexing="ij")
grid = jaxsusp.Design(0.15, e2, 0.2, e4)
batch = jaxsusp.Design(car.eps1, np.geomspace(1.1, 10.0, 4096), car.eps3, 1.0)
amps = np.array([2e-3, 5e-3])[:, None]


def study():
    out = []
    for eps2 in (1.5, 2.0, 2.5):
        hw = jaxsusp.size_hardware(car, eps2, 0.3478)
        c2 = car.with_reservoir(hw.V_20)
        fr = nonlinear.frequency_response(c2, nonlinear.Orifice(hw.C), amps, np.geomspace(0.5, 15.0, 8)[None, :])
        out += [fr, criteria.road_response(c2.design(hw.R_F), c2, "C", 25.0), optimise.comfort_optimum(c2, "C", 25.0)]
    return out


hw0 = jaxsusp.size_hardware(car, 2.0, 0.3478)
programs = {
    "rms_grid": lambda: jaxsusp.rms(grid),
    "road_batch": lambda: criteria.road_response(batch, car, "C", 25.0),
    "comfort": lambda: optimise.comfort_optimum(car, "C", np.linspace(5.0, 40.0, 8)),
    "nonlinear": lambda: nonlinear.frequency_response(
        car.with_reservoir(hw0.V_20), nonlinear.Orifice(hw0.C), amps, np.array([1.0, 2.0, 5.0, 10.0])[None, :]
    ),
    "study": study,
}
it = 0
while time.time() < deadline:
    for name, fn in programs.items():
        if time.time() >= deadline:
            break
        faulthandler.dump_traceback_later(call_timeout, exit=True)
        t = time.perf_counter()
        jax.block_until_ready(fn())
        dt = time.perf_counter() - t
        faulthandler.cancel_dump_traceback_later()
        rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
        print(json.dumps({"program": name, "iteration": it, "seconds": dt, "rss_mib": rss}), flush=True)
    it += 1
print(json.dumps({"done": True}), flush=True)
"""


def run(minutes, call_timeout, use_cache):
    env = {k: v for k, v in os.environ.items() if k != "XLA_FLAGS"}
    deadline = time.time() + 60.0 * minutes
    proc = subprocess.Popen(
        [sys.executable, "-c", CHILD, str(deadline), str(call_timeout), "1" if use_cache else "0"],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    hung = False
    try:
        out, err = proc.communicate(timeout=60.0 * minutes + call_timeout + 60.0)
    except subprocess.TimeoutExpired:
        hung = True
        proc.kill()
        out, err = proc.communicate()
    return proc.returncode, hung, out, err


def report(rc, hung, out, err, wall):
    records = [json.loads(line) for line in out.splitlines() if line.startswith("{")]
    done = any(r.get("done") for r in records)
    calls = [r for r in records if "program" in r]
    print(f"child exit code {rc}, wall {wall:.0f} s, finished cleanly: {done and rc == 0}")
    print(
        f"{'program':11s} {'runs':>5s} {'first s':>8s} {'median later s':>15s} {'max later s':>12s}"
    )
    for name in dict.fromkeys(r["program"] for r in calls):
        t = [r["seconds"] for r in calls if r["program"] == name]
        later = t[1:] or [float("nan")]
        print(
            f"{name:11s} {len(t):5d} {t[0]:8.2f} {statistics.median(later):15.3f} {max(later):12.3f}"
        )
    peak = max([r["rss_mib"] for r in calls] or [0.0])
    children = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    print(f"peak RSS: {peak:.0f} MiB (child's own report), {children:.0f} MiB (getrusage)")
    stacks = "Thread 0x" in err or "Current thread" in err
    if hung or stacks or not done:
        print("HANG or abnormal exit: " + ("parent timeout" if hung else "watchdog fired"))
        print("\n".join(line for line in err.splitlines() if "cpu_aot_loader" not in line)[-8000:])
    else:
        print("no hang")
    return 0 if (done and rc == 0) else 1


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--minutes", type=float, default=3.0)
    ap.add_argument("--call-timeout", type=float, default=300.0, help="watchdog per call, s")
    ap.add_argument("--no-cache", action="store_true", help="compile without the cache")
    args = ap.parse_args()
    print(
        f"XLA_FLAGS in the child: unset; load average {os.getloadavg()[0]:.1f}; cpus {os.cpu_count()}"
    )
    t = time.perf_counter()
    rc, hung, out, err = run(args.minutes, args.call_timeout, not args.no_cache)
    status = report(rc, hung, out, err, time.perf_counter() - t)
    print(f"load average at the end: {os.getloadavg()[0]:.1f}")
    sys.exit(status)


if __name__ == "__main__":
    main()
