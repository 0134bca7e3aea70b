"""Benchmark: `design_hardware` with verification on the nonlinear car, 2 loads x 2 road cases.

The issue-26 car (a datasheet rolling-lobe spring, 350 and 650 kg levelled, 45 kg
unsprung, k_t = 2.5e5 N/m), the road cases class B at 25 m/s and class C at 5 m/s,
travel limit 25 mm RMS and tyre-load limit 0.35 RMS, minimising the worst Wk-weighted
acceleration. In one run:

- **new**: ``model="equivalent", verify=True`` (the defaults; 16 SDE paths of 20 s per
  load and case, the equivalent-linear car as control variate);
- **old**: ``model="tangent", verify=False`` (the linear design of before).

Each is timed from a fresh process (a subprocess: imports, compilation and the call;
wall seconds, with an empty compilation cache and then with the cache it filled), and
warm (the least of ``--repeat`` calls in one process after a first). The SDE standard
errors of the new result are reported against 1 % of each limit, with its verdict.
Targets (issue 26): fresh <= 60 s, warm <= 15 s, SE <= 1 % of each limit.

Each result also counts the calls of the design's compiled model program (one chunk of
rows a call: the Python-level round trips; `HardwareDesign.evaluations`) and the seconds
spent in the SDE verification (its `jaxsusp.nonlinear.simulate_road` calls); the first
call of a fresh process is split into JAX's tracing, lowering, XLA compilation and
compilation-cache loads (`jax.monitoring` events: wall seconds, summed over threads), with
the SDE's share of the call (the verification's own `simulate_road` calls, not the
background head start that compiles its program while the model is solved), and the
process CPU seconds to the first result are printed beside the wall seconds (on a loaded
machine they move much less).
``--tree DIR`` runs another checkout's jaxsusp (say the main branch, for before and
after in one run); ``--no-cold`` skips the empty-cache process; ``--cache DIR`` keeps
the filled cache between runs.

Run: python benchmarks/design_hardware.py [--repeat 2] [--paths 16] [--duration 20]
     [--tree DIR] [--only new|old] [--no-cold] [--cache DIR] [--grid N]
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

CASE = r"""
import collections, json, sys, threading, time
t0 = time.perf_counter()
import jax
events = collections.defaultdict(float)
_KEEP = {"jaxpr_trace_duration": "trace", "jaxpr_to_mlir_module_duration": "lower",
         "backend_compile_duration": "compile", "cache_retrieval_time_sec": "cache_load"}


def _listen(name, secs, **kw):
    key = _KEEP.get(name.rsplit("/", 1)[-1])
    if key:
        events[key] += secs


jax.monitoring.register_event_duration_secs_listener(_listen)
import numpy as np
import jaxsusp
from jaxsusp.model.spring import AirSpring
from jaxsusp.optimise.hardware_design import design_hardware

import jaxsusp.nonlinear as nl_api

cfg = json.loads(sys.argv[1])
if cfg["cache"]:
    jaxsusp.enable_compilation_cache(cfg["cache"])
counts = dict(kernel_calls=0, sde_s=0.0)
_simulate_road = nl_api.simulate_road


def timed(*a, **k):
    t = time.perf_counter()
    try:
        return _simulate_road(*a, **k)
    finally:  # the verification's own calls (not the background head start's)
        if threading.current_thread() is threading.main_thread():
            counts["sde_s"] += time.perf_counter() - t


nl_api.simulate_road = timed  # design_hardware's verification calls it through the module
height = np.linspace(0.10, 0.22, 13)
gauge = np.array([3e5, 5e5, 7e5])
d = height - 0.16
forces = np.round(gauge[:, None] * (0.0170 - 0.090 * d + 0.6 * d**2 - 4.0 * d**3), -1)
spring = AirSpring.from_datasheet(height, gauge, forces, 0.0030 + 0.0172 * d + 0.02 * d**2)
car = jaxsusp.QuarterCar(spring=spring, h_0=0.16, m_s=350.0, m_u=45.0, k_t=2.5e5)
LIMITS = dict(travel_limit=0.025, tyre_load_limit=0.35)
kw = dict(roads=[("B", 25.0), ("C", 5.0)], objective="acc_wk_rms", V_20_bounds=(2e-3, 3e-2),
          C_bounds=(1e-9, 3e-7), **LIMITS, **cfg["kw"])
if kw.get("verify", True):  # end stops 45 mm either side, inside the spring's table
    kw["contacts"] = jaxsusp.nonlinear.Contacts(bump_travel=0.045, rebound_travel=0.045)
times, per_call = [], []
for i in range(cfg["calls"]):
    counts.update(kernel_calls=0, sde_s=0.0)
    events.clear()
    t = time.perf_counter()
    r = design_hardware(car, [350.0, 650.0], **kw)
    times.append(time.perf_counter() - t)
    counts["kernel_calls"] = getattr(r, "evaluations", None)  # None: a tree before it
    counts.update(events)
    per_call.append(dict(counts))
    if i == 0:
        first, first_cpu = time.perf_counter() - t0, time.process_time()
out = dict(process_to_result=first, process_cpu=first_cpu, calls=times, counts=per_call, V_20=r.V_20, C=r.C, status=int(r.status),
           verified=bool(r.verified), message=r.message, rounds=r.rounds)
if r.nonlinear is not None:
    nl = r.nonlinear
    out["se_over_limit"] = {
        "travel_rms": float(np.max(nl.travel_rms_se) / LIMITS["travel_limit"]),
        "tyre_load_ratio": float(np.max(nl.tyre_load_ratio_se) / LIMITS["tyre_load_limit"]),
    }
    out["variance_reduction"] = float(np.min(nl.variance_reduction))
    out["nonlinear_tyre"] = np.asarray(nl.tyre_load_ratio).tolist()
    out["model_tyre"] = np.asarray(r.responses.tyre_load_ratio).tolist()
print("RESULT " + json.dumps(out))
"""


def run(kw, calls, cache, paths, duration, tree=ROOT):
    cfg = dict(kw=kw, calls=calls, cache=cache)
    if kw.get("verify", True):
        cfg["kw"] = dict(kw, verify_paths=paths, verify_duration=duration)
    env = dict(os.environ, PYTHONPATH=tree, TF_CPP_MIN_LOG_LEVEL="3")
    t = time.perf_counter()
    # cwd=tree: ``python -c`` puts the working directory first on sys.path
    p = subprocess.run([sys.executable, "-c", CASE, json.dumps(cfg)], capture_output=True,
                       text=True, env=env, cwd=tree)  # fmt: skip
    wall = time.perf_counter() - t
    line = [x for x in p.stdout.splitlines() if x.startswith("RESULT ")]
    if not line:
        raise RuntimeError(p.stderr[-3000:])
    out = json.loads(line[0][7:])
    out["wall"] = wall
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--paths", type=int, default=16)
    ap.add_argument("--duration", type=float, default=20.0)
    ap.add_argument("--tree", default=ROOT, help="checkout whose jaxsusp is timed")
    ap.add_argument("--only", choices=("new", "old"), default=None)
    ap.add_argument("--no-cold", action="store_true", help="skip the empty-cache process")
    ap.add_argument("--cache", default=None, help="compilation cache kept between runs")
    ap.add_argument(
        "--grid", type=int, default=None, help="grid points per axis (default: the function's)"
    )
    a = ap.parse_args()
    print("uptime:", os.popen("uptime").read().strip(), "| tree:", a.tree)
    cases = {"old (tangent, verify=False)": dict(model="tangent", verify=False),
             "new (equivalent, verify=True)": dict(model="equivalent", verify=True)}  # fmt: skip
    for name, kw in cases.items():
        if a.only and not name.startswith(a.only):
            continue
        if a.grid is not None:
            kw = dict(kw, grid=a.grid)
        with tempfile.TemporaryDirectory() as tmp:
            cache = a.cache or tmp
            cold = None if a.no_cold else run(kw, 1, cache, a.paths, a.duration, a.tree)
            cached = run(kw, 1 + a.repeat, cache, a.paths, a.duration, a.tree)
        warm = min(cached["calls"][1:])
        print(f"\n{name}")
        splits = [("empty cache", cold), ("filled cache", cached)]
        if cold is not None:
            print(f"  fresh process, empty cache: {cold['wall']:.1f} s wall "
                  f"(call {cold['calls'][0]:.1f} s; process CPU to the result "
                  f"{cold['process_cpu']:.1f} s)")  # fmt: skip
        else:
            cold = cached
        print(f"  fresh process, filled cache: {cached['process_to_result']:.1f} s to the "
              f"result (call {cached['calls'][0]:.1f} s; process CPU "
              f"{cached['process_cpu']:.1f} s)")  # fmt: skip
        for label, run_ in splits:
            if run_ is not None:
                c = run_["counts"][0]
                print(f"    first call, {label}: " + ", ".join(
                    f"{k} {c.get(k, 0.0):.1f} s" for k in ("trace", "lower", "compile", "cache_load", "sde_s")))  # fmt: skip
        print(f"  warm: {warm:.2f} s (least of {a.repeat}); per call: "
              + ", ".join(f"{c['kernel_calls']} model-program calls, SDE {c['sde_s']:.1f} s"
                          for c in cached["counts"]))  # fmt: skip
        print(
            f"  V_20 = {cold['V_20'] * 1e3:.3g} L, C = {cold['C']:.3g} m³/(s Pa), "
            f"status {cold['status']}, verified {cold['verified']}, rounds {cold['rounds']}"
        )
        if "se_over_limit" in cold:
            se = cold["se_over_limit"]
            ok = all(v <= 0.01 for v in se.values())
            print(
                "  SDE SE / limit: "
                + ", ".join(f"{k} {v * 100:.2f} %" for k, v in se.items())
                + (" (<= 1 %: met)" if ok else " (> 1 %: not met; see the message)")
            )
            print(
                f"  variance reduction (least): {cold['variance_reduction']:.1f}x; "
                f"tyre load model {cold['model_tyre']}, SDE {cold['nonlinear_tyre']}"
            )
        print(f"  message: {cold['message']}")


if __name__ == "__main__":
    main()
