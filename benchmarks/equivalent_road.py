"""The equivalent-linear road response: its speed, and its error against the nonlinear SDE.

(a) Times `jaxsusp.nonlinear.equivalent_road_response` on 1,000 designs (a 40 x 25
grid of conductance C from 3e-9 to 1e-7 m³/(s Pa) and reservoir V_20 from 4 to
30 L, the Table 1 car, class B at 20 m/s) in one call, after compilation
(minimum of ``--repeat`` runs), against two baselines in the same run: the exact
linear `road_response` with the tangent resistance on the same designs, and one
case of the nonlinear SDE (`simulate_road`) per path-second.

Then the first calls from a fresh process (no compilation cache): one design, its
gradient (`jax.jacfwd` over V_20 and log C, the program design_hardware compiles),
and the 1,000 designs (first call and warm), for this tree and for the baseline
``--baseline-ref`` (default ``main``), each in its own subprocess on that commit's
tree, in the same run (the load average printed beside each).

(b) Prints the error table of the equivalent-linear fields against the SDE, with the
SDE's standard error, over the cases of docs/nonlinear.md ("Equivalent
linearisation"): classes A-D, 5-40 m/s, C 3e-9 to 1e-7, V_20 4-30 L, the Table 1
car and a datasheet spring at 350 and 650 kg. Each SDE case is 32 paths of 60 s at
1 ms steps, 20 s burn-in (over 5 time constants of the most lightly damped body mode
here; 3 s biased those rows low), key 1000 + case index, with the equivalent-linear
car at its R_eq on the same road as a control variate (`simulate_road`'s
``control``: unbiased, and SEs of 0.1-0.5 % where the car is nearly linear); about
ten minutes on two shared cores. ``--cases 0,3`` runs a few; ``--no-table`` skips it.

    python benchmarks/equivalent_road.py [--repeat 5] [--cases all|i,j,...] [--no-table]
        [--baseline-ref main]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

import jaxsusp
from jaxsusp.criteria import road_response
from jaxsusp.model.spring import AirSpring
from jaxsusp.nonlinear import (
    Orifice,
    equivalent_road_response,
    simulate_road,
    tangent_resistance,
)

FIELDS = ("acc_rms", "acc_wk_rms", "travel_rms", "tyre_force_rms", "tyre_load_ratio")
SHORT = dict(acc_rms="a", acc_wk_rms="a_w", travel_rms="travel", tyre_force_rms="F_t")
SHORT["tyre_load_ratio"] = "F_t/W"


def datasheet_spring():
    """Notebook 07's rolling-lobe spring: forces at 3, 5, 7 bar gauge over 13 heights."""
    height = np.linspace(0.10, 0.22, 13)
    gauge = np.array([3e5, 5e5, 7e5])
    d = height - 0.16
    forces = np.round(gauge[:, None] * (0.0170 - 0.090 * d + 0.6 * d**2 - 4.0 * d**3), -1)
    return AirSpring.from_datasheet(height, gauge, forces, 0.0030 + 0.0172 * d + 0.02 * d**2)


def car_of(kind, V_20, m_s):
    """The Table 1 car ("T1"), or the datasheet spring's car ("DS", levelled at m_s)."""
    if kind == "T1":
        return jaxsusp.QuarterCar(V_20=V_20)
    spring = datasheet_spring()
    return jaxsusp.QuarterCar(spring=spring, h_0=0.16, m_s=m_s, m_u=45.0, k_t=2.5e5, V_20=V_20)


# (car, m_s kg, V_20 L, class, speed m/s, C m³/(s Pa))
CASES = [
    ("T1", 285, 12, "A", 10, 3e-8),
    ("T1", 285, 12, "A", 40, 3e-9),
    ("T1", 285, 12, "B", 5, 1e-8),
    ("T1", 285, 12, "B", 20, 3e-8),
    ("T1", 285, 12, "B", 20, 3e-9),
    ("T1", 285, 12, "B", 20, 1e-7),
    ("T1", 285, 12, "B", 40, 1e-8),
    ("T1", 285, 12, "C", 5, 3e-8),
    ("T1", 285, 12, "C", 10, 1e-7),
    ("T1", 285, 12, "C", 20, 3e-8),
    ("T1", 285, 12, "D", 5, 3e-8),
    ("T1", 285, 12, "D", 10, 1e-7),
    ("T1", 285, 4, "B", 20, 3e-8),
    ("T1", 285, 30, "B", 20, 3e-8),
    ("T1", 285, 30, "C", 10, 1e-8),
    ("T1", 285, 4, "A", 20, 3e-9),
    ("T1", 285, 30, "B", 30, 1e-7),
    ("DS", 350, 30, "B", 20, 8.96e-8),
    ("DS", 650, 30, "B", 20, 8.96e-8),
    ("DS", 350, 8, "C", 10, 3e-8),
    ("DS", 650, 8, "A", 40, 1e-8),
    ("DS", 350, 20, "D", 5, 1e-7),
    ("DS", 350, 4, "B", 40, 3e-9),
    ("DS", 650, 12, "C", 20, 3e-8),
]
SDE_RUN = dict(duration=60.0, n_paths=32, burn_in=20.0, dt=1e-3)


def _best(fn, repeat):
    jax.block_until_ready(fn())  # compile
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        jax.block_until_ready(fn())
        times.append(time.perf_counter() - t)
    return min(times)


def timing(repeat):
    car0 = jaxsusp.QuarterCar.paper_table1()
    C = np.geomspace(3e-9, 1e-7, 40)[:, None]
    V_20 = np.linspace(0.004, 0.030, 25)[None, :]
    car = car0.with_reservoir(np.broadcast_to(V_20, (40, 25)))
    orifice = Orifice(np.broadcast_to(C, (40, 25)))
    n = 1000

    def equivalent():
        return equivalent_road_response(car, orifice, "B", 20.0)

    R_t = np.asarray(tangent_resistance(car0, orifice))
    designs = car.design(R_t)

    def tangent():
        return road_response(designs, car0, "B", 20.0)

    t_eq = _best(equivalent, repeat)
    t_lin = _best(tangent, repeat)
    r = equivalent()
    ok = np.asarray(r.converged)
    # One SDE case (the Table 1 car, C = 3e-8), 8 paths of 10 s: its cost per path-second.
    run = dict(duration=10.0, n_paths=8, burn_in=2.0)

    def sde():
        return simulate_road(car0, Orifice(3e-8), "B", 20.0, key=jax.random.key(0), **run)

    t_sde = _best(sde, 1)
    print(f"uptime: {os.getloadavg()}")
    print(
        f"(a) {n} designs (C x V_20 grid, Table 1 car, class B at 20 m/s), warm, best of {repeat}:"
    )
    print(f"  equivalent_road_response : {t_eq * 1e3:8.1f} ms  = {t_eq / n * 1e3:.3f} ms/design")
    print(f"  road_response (tangent)  : {t_lin * 1e3:8.1f} ms  = {t_lin / n * 1e3:.4f} ms/design")
    print(f"  ratio equivalent / tangent linear: {t_eq / t_lin:.1f}")
    print(f"  converged: {int(ok.sum())}/{n}, largest residual {float(np.max(r.residual)):.1e}, "
          f"Newton steps {int(np.min(r.iterations))}-{int(np.max(r.iterations))}")  # fmt: skip
    path_s = run["n_paths"] * run["duration"]
    print(f"  one SDE case, {run['n_paths']} paths x {run['duration']:g} s: {t_sde:.2f} s "
          f"({t_sde / path_s * 1e3:.1f} ms per path-second; {t_sde / (t_eq / n):.0f} x one "
          f"equivalent design)")  # fmt: skip


_FRESH_SCRIPT = r"""
import json, os, sys, time
t0 = time.perf_counter()
import jax, jax.numpy as jnp, numpy as np
jax.config.update("jax_enable_x64", True)
import jaxsusp
from jaxsusp.nonlinear import Orifice, equivalent_road_response
repeat = int(sys.argv[1])
car0 = jaxsusp.QuarterCar.paper_table1()
out = dict(file=jaxsusp.__file__, load=os.getloadavg()[0], import_s=time.perf_counter() - t0)
t = time.perf_counter()
r = equivalent_road_response(car0, Orifice(3e-8), "B", 20.0)
jax.block_until_ready(r.acc_wk_rms)
out["first_s"] = time.perf_counter() - t

def fields(x):
    e = equivalent_road_response(car0.with_reservoir(x[0]), Orifice(jnp.exp(x[1])), "B", 20.0)
    return jnp.stack([e.acc_wk_rms, e.travel_rms, e.tyre_load_ratio])

x = jnp.array([0.012, np.log(3e-8)])
t = time.perf_counter()
g = jax.block_until_ready(jax.jit(jax.jacfwd(fields))(x))
out["grad_first_s"] = time.perf_counter() - t
C = np.geomspace(3e-9, 1e-7, 40)[:, None]
V_20 = np.linspace(0.004, 0.030, 25)[None, :]
car = car0.with_reservoir(np.broadcast_to(V_20, (40, 25)))
orifice = Orifice(np.broadcast_to(C, (40, 25)))
t = time.perf_counter()
jax.block_until_ready(equivalent_road_response(car, orifice, "B", 20.0).acc_wk_rms)
out["batch_first_s"] = time.perf_counter() - t
warm = []
for _ in range(repeat):
    t = time.perf_counter()
    b = equivalent_road_response(car, orifice, "B", 20.0)
    jax.block_until_ready(b.acc_wk_rms)
    warm.append(time.perf_counter() - t)
out["warm_ms_per_design"] = min(warm)  # s per 1000 designs = ms per design
out["a_w"] = float(r.acc_wk_rms)
out["grad"] = np.asarray(g).tolist()
out["converged"] = int(np.sum(b.converged))
print(json.dumps(out))
"""


def _fresh(tree, repeat):
    """`_FRESH_SCRIPT` in a fresh process importing jaxsusp from ``tree``."""
    env = {
        "PYTHONPATH": str(tree),
        "PATH": "/usr/bin:/bin",
        "JAX_ENABLE_COMPILATION_CACHE": "false",
    }
    out = subprocess.run(
        [sys.executable, "-c", _FRESH_SCRIPT, str(repeat)],
        env=env,
        cwd=str(tree),  # python -c puts the working directory first
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    return json.loads(out.strip().splitlines()[-1])


def fresh(ref, repeat):
    """First calls from fresh processes: this tree against commit ``ref``'s tree."""
    root = Path(__file__).resolve().parents[1]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        if ref:
            archive = subprocess.run(
                ["git", "-C", str(root), "archive", ref, "jaxsusp"], check=True, capture_output=True
            ).stdout
            subprocess.run(["tar", "-x", "-C", tmp], input=archive, check=True)
            rows.append((f"baseline {ref}", _fresh(tmp, repeat)))
        rows.append(("this tree", _fresh(root, repeat)))
    print("\n(a') fresh process, no compilation cache (wall s; load = 1-min load average):")
    print(f"{'':16s} {'load':>5s} {'1 design':>9s} {'gradient':>9s} {'1000 first':>11s} "
          f"{'warm ms/design':>15s} {'a_w':>9s}  converged")  # fmt: skip
    for name, r in rows:
        print(f"{name:16s} {r['load']:5.1f} {r['first_s']:9.2f} {r['grad_first_s']:9.2f} "
              f"{r['batch_first_s']:11.2f} {r['warm_ms_per_design']:15.3f} {r['a_w']:9.6f}  "
              f"{r['converged']}/1000")  # fmt: skip
    if len(rows) == 2:
        g0, g1 = (np.asarray(r["grad"]) for _, r in rows)
        print(f"  largest relative gradient difference: {np.max(np.abs(g1 / g0 - 1)):.1e}")


def table(indices):
    print("\n(b) equivalent-linear / SDE - 1, with the SDE's relative standard error in ()")
    head = " | ".join(SHORT[f] for f in FIELDS)
    print(
        f"| car | m_s | V_20 L | class | V m/s | C | SDE paths ok | {head} | mean travel mm "
        "| stops in reach |"
    )
    for i in indices:
        kind, m_s, V, rc, speed, C = CASES[i]
        car = car_of(kind, V * 1e-3, m_s)
        eq = equivalent_road_response(car, Orifice(C), rc, float(speed))
        sde = simulate_road(car, Orifice(C), rc, float(speed), key=jax.random.key(1000 + i),
                            control=float(eq.R_eq), **SDE_RUN)  # fmt: skip
        cells = []
        for f in FIELDS:
            v, se = float(getattr(sde, f)), float(getattr(sde, f + "_se"))
            cells.append(f"{float(getattr(eq, f)) / v - 1:+.3f} ({se / v:.3f})" if v == v else "–")
        print(f"| {kind} | {m_s} | {V} | {rc} | {speed} | {C:.3g} | {int(jnp.sum(sde.ok))}/"
              f"{SDE_RUN['n_paths']} | " + " | ".join(cells)
              + f" | {float(eq.mean_travel) * 1e3:.2f} | {bool(eq.stops_within_reach)} |",
              flush=True)  # fmt: skip


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--cases", default="all", help="'all' or comma-separated indices")
    ap.add_argument("--no-table", action="store_true")
    ap.add_argument("--baseline-ref", default="main", help="'' to skip the baseline")
    ap.add_argument("--no-fresh", action="store_true", help="skip the fresh-process timings")
    args = ap.parse_args()
    timing(args.repeat)
    if not args.no_fresh:
        fresh(args.baseline_ref, args.repeat)
    if not args.no_table:
        idx = range(len(CASES)) if args.cases == "all" else [int(x) for x in args.cases.split(",")]
        table(idx)


if __name__ == "__main__":
    main()
