"""Benchmark: where the first call of a nonlinear entry point spends its time, per program.

Each (stack, case) runs in a fresh subprocess with an empty JAX compilation cache. A
`jax.monitoring` duration listener records, for every program the call builds, jax's
own stage timings (``/jax/core/compile/jaxpr_trace_duration``,
``.../jaxpr_to_mlir_module_duration``, ``.../backend_compile_duration``) and the
process CPU seconds at the end of each stage. The CPU column of the XLA compile is the
process CPU time between the end of the lowering and the end of the compile (the cache
key and XLA's compile, on every thread), that of the lowering the CPU time between the
end of the trace and the end of the lowering. Wall seconds grow with the machine's
load; CPU seconds much less. Also printed: the whole call's wall and CPU seconds.

``--python PY [PY ...]`` names the interpreters (stacks) to compare, ``--tree DIR``
the jaxsusp each one imports (``PY=DIR`` for a tree per interpreter, e.g. an old
stack on ``git archive main``), so both run in the same session, case by case.

``--aot`` instead runs `frequency_response` on 16 cases (which compiles the 16-lane
shooting steps, `_advance_newton` and `_advance_broyden`) in a fresh process per XLA
option, with `jaxsusp._jit.LOOP_COMPILE` set to XLA's default and to
``xla_backend_optimization_level`` 1 and 0, and prints each step's compile CPU seconds
and the warm call: what `jaxsusp._jit.LOOP_COMPILE` buys.

Run: python benchmarks/compile_breakdown.py --python python /work/venv313/bin/python
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

CHILD = r"""
import json, os, sys, time
import jax
jax.config.update("jax_enable_x64", True)
import numpy as np
import jaxsusp
from jaxsusp import nonlinear as nl

events = []

def listener(event, duration, **kw):
    if event.startswith("/jax/core/compile/") or event.startswith("/jax/compilation_cache/"):
        events.append((event, kw.get("fun_name"), duration, time.process_time()))

jax.monitoring.register_event_duration_secs_listener(listener)
level = os.environ.get("LOOP_LEVEL", "")
if level:  # --aot: the loop programs' XLA options at this level
    jaxsusp._jit.LOOP_COMPILE.clear()
    if level != "default":
        jaxsusp._jit.LOOP_COMPILE["xla_backend_optimization_level"] = int(level)
car = jaxsusp.QuarterCar.paper_table1()
case = sys.argv[1]
calls = {
    "frequency_response": lambda: nl.frequency_response(
        car, nl.Orifice(np.array([[5e-9], [8e-8]])), 2e-3, np.linspace(0.5, 8, 6),
        rtol=1e-9, atol=1e-9).z_s,
    "fr-integrate": lambda: nl.frequency_response(
        car, nl.Orifice(np.array([[5e-9], [8e-8]])), 2e-3, np.linspace(0.5, 8, 6),
        method="integrate").z_s,
    "fr-16": lambda: nl.frequency_response(
        car, nl.Orifice(np.linspace(5e-9, 8e-8, 16)), 2e-3, np.linspace(0.5, 8.0, 16),
        rtol=1e-9, atol=1e-9).z_s,
    "simulate": lambda: nl.simulate(
        car, nl.Orifice(np.array([5e-9, 8e-8])), nl.step(0.01, 0.02), 2.0, n_save=201).z_s,
}
c0, t0 = time.process_time(), time.perf_counter()
jax.block_until_ready(calls[case]())
total = (time.perf_counter() - t0, time.process_time() - c0)
n_events = len(events)
warm = []
for _ in range(int(os.environ.get("WARM_RUNS", "2"))):
    t, c = time.perf_counter(), time.process_time()
    jax.block_until_ready(calls[case]())
    warm.append((time.perf_counter() - t, time.process_time() - c))
del events[n_events:]
programs, last_cpu, traced = [], c0, {}
for event, name, dur, cpu in events:
    stage = event.rsplit("/", 1)[-1]
    if stage == "jaxpr_trace_duration":
        traced.setdefault(name, []).append((dur, cpu - last_cpu))
    elif stage in ("jaxpr_to_mlir_module_duration", "backend_compile_duration"):
        # a program is lowered right after its (outermost, last) trace of that name
        if stage.startswith("jaxpr_to"):
            bare = name[4:-1] if name.startswith("jit(") else name
            dur_t, cpu_t = (traced.get(name) or traced.get(bare) or [(0.0, 0.0)])[-1]
            programs.append({"name": name, "trace": dur_t, "trace_cpu": cpu_t})
            programs[-1].update(lower=dur, lower_cpu=cpu - last_cpu)
        else:
            p = next((q for q in reversed(programs) if q["name"] == name), None)
            if p is not None:
                p.update(compile=dur, compile_cpu=cpu - last_cpu)
    if event.startswith("/jax/core/compile/"):
        last_cpu = cpu
n_traces = sum(len(v) for v in traced.values())
trace_total = sum(d for v in traced.values() for d, _ in v)
print(json.dumps({"total": total, "programs": programs, "jax": jax.__version__,
                  "traces": n_traces, "warm": min(warm)}))
"""

AOT_LEVELS = [("default", None), ("level 1", 1), ("level 0", 0)]


def aot(python, tree):
    """The 16-lane shooting steps' XLA compile at each optimisation level, and the warm call.

    Each level runs in a fresh process with an empty cache: `jaxsusp._jit.LOOP_COMPILE`
    (the options of the never-traced loop programs) is set to that level, then the public
    `frequency_response` runs 16 cases, which compiles the two steps at 16 lanes.
    """
    for name, level in AOT_LEVELS:
        r = run(python, tree, "fr-16", loop_level="default" if level is None else str(level))
        wall, cpu = r["warm"]
        for p in r["programs"]:
            if any(s in str(p["name"]) for s in ("_advance_newton", "_advance_broyden")):
                prog = str(p["name"])[4:-1] if str(p["name"]).startswith("jit(") else p["name"]
                print(
                    f"  jax {r['jax']} {prog:17s} XLA {name:8s} compile "
                    f"{p.get('compile_cpu', 0.0):5.2f} CPU s"
                )
        print(
            f"  jax {r['jax']} whole call (16 cases) XLA {name:8s} warm {wall * 1e3:7.1f} ms "
            f"({cpu * 1e3:6.1f} ms CPU, least of 7)"
        )


def run(python, tree, case, xla_flags="", loop_level=""):
    with tempfile.TemporaryDirectory(prefix="jaxsusp-cache-") as d:
        env = dict(os.environ, PYTHONPATH=tree, JAXSUSP_CACHE_DIR=d, JAX_COMPILATION_CACHE_DIR=d)
        env["XLA_FLAGS"] = xla_flags
        env["LOOP_LEVEL"] = loop_level
        env["WARM_RUNS"] = "7" if loop_level else "2"
        env["JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS"] = "0"
        res = subprocess.run(
            [python, "-c", CHILD, case],
            env=env,
            capture_output=True,
            text=True,
            timeout=1200,
            cwd=tempfile.gettempdir(),
        )
    if res.returncode != 0:
        raise RuntimeError(res.stderr[-3000:])
    return json.loads(res.stdout.strip().splitlines()[-1])


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--python", nargs="+", default=[sys.executable])
    ap.add_argument("--cases", nargs="+", default=["frequency_response"])
    ap.add_argument("--tree", default=ROOT, help="the jaxsusp to import (default this checkout)")
    ap.add_argument(
        "--xla-flags",
        nargs="+",
        default=["none"],
        help="XLA options to try, each a run of its own: 'none', or NAME=VALUE[,NAME=VALUE] "
        "without the leading dashes (set as XLA_FLAGS), to measure what an option buys",
    )
    ap.add_argument(
        "--aot",
        action="store_true",
        help="instead: the 16-lane shooting steps compiled with XLA's default and "
        "optimisation levels 1 and 0 (a fresh process each); compile CPU s and warm call",
    )
    args = ap.parse_args()
    with open("/proc/loadavg") as f:
        print(f"load average at start: {f.read().split()[0]} on {os.cpu_count()} CPUs")
    if args.aot:
        for spec in args.python:
            py, _, tree = spec.partition("=")
            aot(py, tree or args.tree)
        return
    for case in args.cases:
        flag_sets = [
            "" if x == "none" else " ".join("--" + f for f in x.split(",")) for x in args.xla_flags
        ]
        for spec, flags in [(s, x) for s in args.python for x in flag_sets]:
            py, _, tree = spec.partition("=")
            r = run(py, tree or args.tree, case, flags)
            wall, cpu = r["total"]
            print(f"\n{case}: jax {r['jax']} ({py}, {tree or args.tree}) XLA_FLAGS={flags!r}")
            print(
                f"  whole call: {wall:.2f} s wall, {cpu:.2f} CPU s; warm {r['warm'][0]:.3f} s, {r['warm'][1]:.3f} CPU s"
            )
            print(
                f"  {'program':28s} {'trace s':>8s} {'lower s':>8s} {'XLA s':>8s} {'XLA cpu':>8s}"
                f" {'lower cpu':>9s}"
            )
            sums = [0.0] * 5
            for p in r["programs"]:
                row = [p.get("trace", 0), p.get("lower", 0), p.get("compile", 0)]
                row += [p.get("compile_cpu", 0), p.get("lower_cpu", 0)]
                sums = [a + b for a, b in zip(sums, row)]
                if max(row) < 0.05:
                    continue
                print(f"  {str(p['name'])[:28]:28s} " + " ".join(f"{v:8.2f}" for v in row))
            label = f"all {len(r['programs'])} programs"
            print(f"  {label:28s} " + " ".join(f"{v:8.2f}" for v in sums))
            print(f"  ({r['traces']} traces in all, nested ones inside their program's)")


if __name__ == "__main__":
    main()
