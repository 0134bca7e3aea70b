"""Benchmark: time to the first result of the optimisers in a fresh process.

Each case runs in its own fresh subprocess with an empty JAX compilation cache (a new
temporary directory in ``JAXSUSP_CACHE_DIR`` and ``JAX_COMPILATION_CACHE_DIR``); the
import of jaxsusp is excluded from the time. For each case it prints:

- ``cold``: the first call (tracing, compilation and the run), empty cache, in wall
  seconds and in CPU seconds of the process (less sensitive to other load);
- ``cache``: the first call of a second fresh process sharing the now-filled cache
  (tracing and a cache load, no compilation);
- ``warm``: the least of 3 further calls in the first process (after compilation).

Cases: ``rms`` (one design), ``line`` (a 200-point ride line of minima, eps1 = 0.15,
eps3 = 0.2), ``front`` (a 64-point ride Pareto front, same pair), ``alternatives``
(the paper's points 2 and 3 of the design (0.15, 5.18, 0.2, 1.8)), ``line-optax``,
``front-optax`` and ``alternatives-optax`` (the same with ``refine="optax"``, where the
installed jaxsusp has it), and ``nsga2`` (pymoo NSGA-II, 100 x 200, on the same front with a jitted
`jaxsusp.rms`, from `benchmarks/optimise.py`; its compile is in the cold time).

``rms-new-batch``: after `rms` of two designs, `rms` of three (a new batch shape).
``sweep-new-size``: after a sweep of 3 x 7 designs, one of 5 x 10 (a new grid size).
``comfort``: `optimise.comfort_optimum` of the comfort criterion at two speeds;
``comfort-new``: after that, the travel criterion at three speeds.

``points``: the transmissibility (600 frequencies) and unit-step response (400 times)
of three designs written as floats, JAX scalars and NumPy scalars.

Nonlinear cases (the paper's car): ``simulate`` (a 10 mm step, two orifices, 2 s, 201
saves), ``frequency_response`` (2 orifices x 6 frequencies, rtol = atol = 1e-9),
``sim-new-shape`` (after ``simulate``, the first call with three orifices and 241 saves),
``fr-16`` (2 orifices x 8 frequencies at the default settings),
``fr-new-tol`` (after one such call, the first call with rtol = atol = 1e-8: whether a
new tolerance compiles again) and ``optimum_orifice`` (3 frequencies, 2 iterations).
Targets of issue 14: line cold <= 3 s, front cold <= 5 s; warm line <= 0.3 s, front
<= 0.5 s.

``--baseline DIR [DIR ...]`` times other copies of the package (each DIR holds its
``jaxsusp/``, e.g. ``git archive <commit> jaxsusp | tar -x -C DIR``) case by case in
the same run, each labelled by its directory's name; ``--baseline-python PY`` runs them
under another interpreter (another jax), e.g. ``/work/venv313/bin/python
benchmarks/first_call.py --baseline /tmp/old --baseline-python python``.

Run: python benchmarks/first_call.py [--cases line front] [--repeat 1] [--baseline DIR]
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

CHILD = r"""
import json, sys, time
import jax
jax.config.update("jax_enable_x64", True)
import numpy as np
import jaxsusp
import jaxsusp.optimise as opt
case = sys.argv[1]
eps2 = np.geomspace(1.05, 20.0, 200)
kw = {}
if case.endswith("-optax"):
    kw["refine"] = "optax"
    case = case[: -len("-optax")]
sys.path.insert(0, sys.argv[2])  # benchmarks/, for optimise.nsga2
calls = {
    "nsga2": lambda: __import__("optimise").nsga2(),
    "rms": lambda: jaxsusp.rms(jaxsusp.Design(0.15, 5.0, 0.2, 0.3)),
    "line": lambda: opt.minima_line(0.15, 0.2, eps2, "ride", **kw),
    "front": lambda: opt.pareto_front(0.15, 0.2, "ride", n=64, **kw),
    "alternatives": lambda: opt.alternatives(jaxsusp.Design(0.15, 5.18, 0.2, 1.8), **kw),
}

def points():
    # Three points of one study, written as a user would: floats, JAX and NumPy scalars.
    import jax.numpy as jnp

    pts = [
        jaxsusp.Design(0.15, 5.18, 0.2, 1.8),
        jaxsusp.Design(0.15, jnp.asarray(3.0), 0.2, jnp.asarray(0.9)),
        jaxsusp.Design(np.float64(0.15), np.float64(8.0), np.float64(0.2), np.float64(2.5)),
    ]
    r, t = np.linspace(0.0, 12.0, 600), np.linspace(0.0, 40.0, 400)
    return [(jaxsusp.transmissibility(d, r).mu, jaxsusp.step_response(d, t).z_s) for d in pts]


calls["points"] = points
calls["rms-new-batch"] = lambda: jaxsusp.rms(
    jaxsusp.Design(0.15, np.array([3.0, 5.0, 8.0]), 0.2, 0.3)
)
if case == "rms-new-batch":
    jaxsusp.rms(jaxsusp.Design(0.15, np.array([5.0, 9.0]), 0.2, 0.3))  # 2 first, then 3


def sweep(n2, n4):
    axes = {"eps2": np.geomspace(1.1, 9.0, n2), "eps4": np.geomspace(0.05, 5.0, n4)}
    return jaxsusp.sweep(axes, {"eps1": 0.15, "eps3": 0.2}, progress=False).U


calls["sweep-new-size"] = lambda: sweep(5, 10)
if case == "sweep-new-size":
    sweep(3, 7)  # 21 designs first, then 50
calls["comfort-new"] = lambda: jaxsusp.optimise.comfort_optimum(
    jaxsusp.QuarterCar.paper_table1(), "B", [15.0, 20.0, 25.0], criterion="travel"
).eps4
calls["comfort"] = lambda: jaxsusp.optimise.comfort_optimum(
    jaxsusp.QuarterCar.paper_table1(), "C", [10.0, 30.0]
).eps4
if case == "comfort-new":
    calls["comfort"]()
car = jaxsusp.QuarterCar.paper_table1()
NONLINEAR = (
    "simulate", "sim-new-shape", "frequency_response", "fr-16", "fr-new-tol", "optimum_orifice"
)
if case in NONLINEAR:
    from jaxsusp import nonlinear as nl

    def fr(tol):
        o = nl.Orifice(np.array([[5e-9], [8e-8]]))
        return nl.frequency_response(car, o, 2e-3, np.linspace(0.5, 8, 6), rtol=tol, atol=tol)

    calls.update({
        "simulate": lambda: nl.simulate(
            car, nl.Orifice(np.array([5e-9, 8e-8])), nl.step(0.01, 0.02), 2.0, n_save=201
        ).z_s,
        "sim-new-shape": lambda: nl.simulate(
            car, nl.Orifice(np.array([5e-9, 3e-8, 8e-8])), nl.step(0.01, 0.02), 2.0, n_save=241
        ).z_s,
        "frequency_response": lambda: fr(1e-9).z_s,
        "fr-16": lambda: nl.frequency_response(
            car, nl.Orifice(np.array([[5e-9], [8e-8]])), 2e-3, np.linspace(0.5, 8, 8)
        ).z_s,
        "fr-new-tol": lambda: fr(1e-8).z_s,
        "optimum_orifice": lambda: opt.optimum_orifice(
            car, 1e-3, [0.8, 1.5, 3.0], max_iterations=2
        ).C,
    })
    if case == "sim-new-shape":
        calls["simulate"]()  # 2 orifices, 201 saves; the timed call has 3 and 241
    if case == "fr-new-tol":
        fr(1e-9)  # compiled with one tolerance; the timed call uses another
f = calls[case]
c = time.process_time()
t = time.perf_counter()
out = jax.block_until_ready(f())
first = time.perf_counter() - t
first_cpu = time.process_time() - c
warm = []
for _ in range(3):
    t = time.perf_counter()
    jax.block_until_ready(f())
    warm.append(time.perf_counter() - t)
conv = getattr(out, "converged", None)
conv = None if conv is None else int(np.sum(conv))
print(json.dumps({"first": first, "cpu": first_cpu, "warm": min(warm), "converged": conv}))
"""


def run_child(case, cache_dir, pythonpath=None, python=sys.executable):
    env = dict(os.environ)
    # This checkout's jaxsusp unless another copy is named (the child runs elsewhere).
    env["PYTHONPATH"] = pythonpath or ROOT
    env["JAXSUSP_CACHE_DIR"] = cache_dir
    env["JAX_COMPILATION_CACHE_DIR"] = cache_dir
    env["JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS"] = "0"
    res = subprocess.run(
        [python, "-c", CHILD, case, os.path.dirname(os.path.abspath(__file__))],
        env=env,
        capture_output=True,
        text=True,
        timeout=900,
        cwd=tempfile.gettempdir(),
    )
    if res.returncode != 0:
        return None, res.stderr.strip().splitlines()[-1] if res.stderr else "failed"
    return json.loads(res.stdout.strip().splitlines()[-1]), None


def measure(case, repeat, pythonpath, python=sys.executable):
    """(cold wall, cold cpu, cache wall, warm, converged) for one case, or an error line."""
    rows = []
    for _ in range(repeat):
        with tempfile.TemporaryDirectory(prefix="jaxsusp-cache-") as d:
            cold, err = run_child(case, d, pythonpath, python)
            if cold is None:
                return err
            again, err = run_child(case, d, pythonpath, python)
            if again is None:
                return err
        warm = min(cold["warm"], again["warm"])
        rows.append((cold["first"], cold["cpu"], again["first"], warm, cold["converged"]))
    return tuple(min(r[k] for r in rows) for k in range(4)) + (rows[0][4],)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--cases", nargs="+", default=["rms", "line", "front"])
    ap.add_argument("--repeat", type=int, default=1, help="fresh cold runs per case (min kept)")
    ap.add_argument(
        "--baseline",
        nargs="+",
        default=[],
        help="directories each holding another jaxsusp package (e.g. the version before "
        "a change, from git archive), timed beside this checkout's, case by case",
    )
    ap.add_argument(
        "--baseline-python",
        default=sys.executable,
        help="the interpreter (stack) that runs the --baseline copies, e.g. an older jax",
    )
    args = ap.parse_args()
    with open("/proc/loadavg") as f:
        load = f.read().split()[0]
    print(f"load average at start: {load} on {os.cpu_count()} CPUs (wall times scale with it)")
    print(
        f"{'case':14s} {'version':9s} {'cold s':>8s} {'cold cpu':>9s} {'cache s':>8s} {'warm s':>8s}  conv"
    )
    named = [(os.path.basename(os.path.normpath(d))[:9], d) for d in args.baseline]
    versions = [("this tree", None, sys.executable)]
    versions += [(name, d, args.baseline_python) for name, d in named]
    for case in args.cases:
        for name, path, python in versions:
            r = measure(case, args.repeat, path, python)
            if isinstance(r, str):
                print(f"{case:14s} {name:9s} error: {r}")
                continue
            print(f"{case:14s} {name:9s} {r[0]:8.2f} {r[1]:9.2f} {r[2]:8.2f} {r[3]:8.3f}  {r[4]}")


if __name__ == "__main__":
    main()
