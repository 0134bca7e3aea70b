"""The nonlinear SDE on random roads: its cost, its control variate, its step, and where the
linear result stops holding.

1. Cost per path-second, three trees in one run: the old tree (``--baseline-ref``,
   default the commit before `simulate_road`: `random_road_response` with diffrax's loop
   and a VirtualBrownianTree), main before the SDE speed work (``--main-ref``) and this
   checkout, each in a fresh process with no compilation cache (``--rounds N``
   processes per tree, interleaved), at the same step (``--dt``, default 1 ms) on the
   same cases: "plain" (Table 1 car, C = 3e-8, class B at 20 m/s, 16 paths of 12 s, no
   contacts or control; all three trees) and "verify" (design_hardware's verification
   shape: 2 loads x 2 road cases x 16 paths of 20 s with end stops, a unilateral tyre
   and the control variate, one call; simulate_road's trees). Warm wall and CPU seconds
   (least of ``--repeat`` calls), ms per path-second, the first call (its compile), the
   estimates with their SEs (the same paths on main and this tree), and the ratios.
2. The control variate: per-field variance-reduction factors over the control
   resistance R_c, and the path-seconds each estimate needs for a 1 % standard error.
3. The step: its exact bias of the RMS values for the linear car at several
   resistances and steps (`step_bias`); the nonlinear case at dt = 1 and 2 ms
   (control-variate estimates, with SEs).
4. For C = 5e-9, classes A-D and a few speeds: acc_wk_rms and travel_rms over the
   exact linear values (`road_response`) with the tangent and with eq. 21's secant
   resistance; the agreement at small roughness; docs/gallery/nonlinear_random_road.png.

    python benchmarks/nonlinear_random_road.py [--paths 16] [--duration 12] [--skip-table]
        [--cost-only] [--dt 1e-3] [--rounds 1] [--repeat 3] [--baseline-ref REF] [--main-ref REF]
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
import matplotlib

matplotlib.use("Agg")
import jax.numpy as jnp  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import jaxsusp  # noqa: E402
from jaxsusp.criteria import ROAD_CLASSES, road_response  # noqa: E402
from jaxsusp.nonlinear import (  # noqa: E402
    Orifice,
    road_step_bias,
    secant_resistance,
    simulate_road,
    tangent_resistance,
)

CLASSES = ("A", "B", "C", "D")
SPEEDS = (1.0, 3.0, 10.0, 30.0)
LOW_SPEEDS = (1e-3, 1e-2, 0.1, 0.3)  # class A only: where the linear result still holds
FIELDS = ("acc_rms", "acc_wk_rms", "travel_rms", "tyre_force_rms", "tyre_load_ratio")
OUT = Path(__file__).resolve().parents[1] / "docs" / "gallery" / "nonlinear_random_road.png"


def _agreement(car, orifice, run):
    r_t = float(tangent_resistance(car, orifice))
    nl = simulate_road(car, orifice, "A", 1e-3, key=jax.random.key(0), **run)
    lin = road_response(car.design(r_t), car, "A", 1e-3)
    print("Small roughness (class A at 1 mm/s) against Lyapunov with the tangent resistance:")
    print(f"{'field':16s} {'nonlinear':>12s} {'SE':>10s} {'Lyapunov':>12s} {'(nl-lin)/SE':>12s}")
    for f in FIELDS:
        v, se, ref = (float(getattr(x, f)) for x in (nl, _se(nl), lin))
        print(f"{f:16s} {v:12.5g} {se:10.2g} {ref:12.5g} {(v - ref) / se:12.2f}")


class _se:
    def __init__(self, r):
        self.r = r

    def __getattr__(self, f):
        return getattr(self.r, f + "_se")


def _ratios(car, orifice, run):
    r_lin = {
        "tangent": float(tangent_resistance(car, orifice)),
        "secant": float(secant_resistance(car, orifice)),
    }
    rows = []
    cases = [("A", v) for v in LOW_SPEEDS] + [(c, v) for c in CLASSES for v in SPEEDS]
    for c, v in cases:
        t0 = time.perf_counter()
        nl = simulate_road(car, orifice, c, v, key=jax.random.key(1), **run)
        jax.block_until_ready(nl.acc_wk_rms)
        row = dict(cls=c, speed=v, n_ok=int(np.sum(nl.ok)), s=time.perf_counter() - t0)
        for kind, r_f in r_lin.items():
            lin = road_response(car.design(r_f), car, c, v)
            for f in ("acc_wk_rms", "travel_rms"):
                row[f"{f}/{kind}"] = float(getattr(nl, f)) / float(getattr(lin, f))
                row[f"{f}/{kind} se"] = float(getattr(nl, f + "_se")) / float(getattr(lin, f))
        rows.append(row)
    return rows


def _print(rows, n_paths):
    print("\nnonlinear / linear (tangent | secant R_F), ± standard error; NaN: a path left the")
    print("model's physical range (spring area or volume <= 0)")
    head = f"{'class':5s} {'V m/s':>6s} {'V Gd m³/s':>10s} {'ok':>5s}"
    head += f" {'a_w/tan':>13s} {'a_w/sec':>13s} {'trav/tan':>13s} {'trav/sec':>13s} {'s':>5s}"
    print(head)
    for r in rows:
        cells = []
        for f in ("acc_wk_rms", "travel_rms"):
            for kind in ("tangent", "secant"):
                cells.append(f"{r[f'{f}/{kind}']:6.3f}±{r[f'{f}/{kind} se']:5.3f}")
        vg = r["speed"] * ROAD_CLASSES[r["cls"]]
        ok = f"{r['n_ok']}/{n_paths}"
        print(
            f"{r['cls']:5s} {r['speed']:6.3g} {vg:10.2e} {ok:>5s} " + " ".join(cells),
            f"{r['s']:5.1f}",
        )


def _figure(rows):
    # Only V Gd(n0) enters the SDE (W = (2 pi n0)² Gd(n0) V / 2), so every class and
    # speed lies on one curve against it.
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.2), sharey=True)
    for ax, f, label in zip(axes, ("acc_wk_rms", "travel_rms"), ("ISO 2631 $a_w$", "travel")):
        for kind, fill in (("tangent", True), ("secant", False)):
            for i, c in enumerate(CLASSES):
                rs = [r for r in rows if r["cls"] == c]
                x = np.array([r["speed"] * ROAD_CLASSES[c] for r in rs])
                y = np.array([r[f"{f}/{kind}"] for r in rs])
                e = np.array([r[f"{f}/{kind} se"] for r in rs])
                ax.errorbar(
                    x,
                    y,
                    2 * e,
                    fmt="o" if fill else "s",
                    color=f"C{i}",
                    ms=5,
                    capsize=2,
                    mfc=f"C{i}" if fill else "none",
                    label=f"class {c}, {kind} $R_F$",
                )
        ax.axhline(1.0, color="k", lw=0.8)
        ax.set_xscale("log")
        ax.set_xlabel("roughness x speed, $V G_d(n_0)$ (m³/s)")
        ax.set_title(f"{label}: nonlinear / linear")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel("RMS ratio (error bars: 2 SE)")
    axes[0].legend(fontsize=7, ncol=2, loc="upper left")
    fig.suptitle(
        "Nonlinear car (C = 5e-9) on ISO 8608 roads against the linear Lyapunov result\n"
        "(filled: tangent resistance, open: eq. 21 secant; missing: paths left the physical range)",
        fontsize=10,
    )
    fig.tight_layout()
    OUT.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(OUT, dpi=110)
    print(f"\nsaved {OUT}")


BASELINE_REF = "ff24fe6"  # main before simulate_road (random_road_response, diffrax loop)
MAIN_REF = "36e2164"  # main before issue 26's SDE speed work (simulate_road, Kronecker solves)
# The cost cases. "plain": one case, no contacts or control (all three trees run it);
# "verify": design_hardware's verification shape, 2 loads x 2 road cases with end stops,
# a unilateral tyre and the control variate, as one call (simulate_road's trees only).
COST_CASES = {
    "plain": dict(C=3e-8, road_class="B", speed=20.0, n_paths=16, duration=12.0, burn_in=2.0),
    "verify": dict(C=3e-8, loads=[350.0, 650.0], roads=[["B", 20.0], ["C", 12.0]], n_paths=16,
                   duration=20.0, burn_in=5.0, control=4e6),
}  # fmt: skip

_COST_SCRIPT = """
import json, sys, time, jax
jax.config.update("jax_enable_x64", True)
import numpy as np, jaxsusp
from jaxsusp import nonlinear as nl
cfg = json.loads(sys.argv[1])
car = jaxsusp.QuarterCar.paper_table1()
new = hasattr(nl, "simulate_road")
out = dict(file=jaxsusp.__file__)
for name, c in cfg["cases"].items():
    kw = dict(duration=c["duration"], n_paths=c["n_paths"], burn_in=c["burn_in"], dt=cfg["dt"])
    if "loads" in c:
        if not new:
            continue
        cars = car.with_load(np.array(c["loads"])[:, None])
        cls = np.array([r[0] for r in c["roads"]]); spd = np.array([r[1] for r in c["roads"]])
        ct = nl.Contacts(unilateral_tyre=True, bump_travel=0.05, rebound_travel=0.06)
        args, kw = (cars, nl.Orifice(c["C"]), cls, spd), dict(kw, contacts=ct, control=c["control"])
        n_cases = len(c["loads"]) * len(c["roads"])
    else:
        args, n_cases = (car, nl.Orifice(c["C"]), c["road_class"], c["speed"]), 1
    fn = nl.simulate_road if new else nl.random_road_response
    def run():
        r = fn(*args, key=jax.random.key(0), **kw)
        jax.block_until_ready(r.acc_wk_rms)
        return r
    t = time.perf_counter(); run(); first = time.perf_counter() - t
    wall, cpu = [], []
    for _ in range(cfg["repeat"]):
        t, p = time.perf_counter(), time.process_time(); r = run()
        wall.append(time.perf_counter() - t); cpu.append(time.process_time() - p)
    out[name] = dict(first=first, wall=min(wall), cpu=min(cpu),
                     path_s=n_cases * c["n_paths"] * c["duration"],
                     a_w=np.asarray(r.acc_wk_rms).ravel().tolist(),
                     a_w_se=np.asarray(r.acc_wk_rms_se).ravel().tolist())
print(json.dumps(out))
"""


def _run_tree(ref, dt, repeat):
    """The cost cases on commit ``ref``'s tree (None: this checkout), in a fresh process with
    no compilation cache (the first call compiles)."""
    root = Path(__file__).resolve().parents[1]
    cfg = json.dumps(dict(cases=COST_CASES, dt=dt, repeat=repeat))
    env = {"PATH": "/usr/bin:/bin", "TF_CPP_MIN_LOG_LEVEL": "3"}
    with tempfile.TemporaryDirectory() as tmp:
        tree = str(root)
        if ref:
            archive = subprocess.run(
                ["git", "-C", str(root), "archive", ref, "jaxsusp"], check=True, capture_output=True
            ).stdout
            subprocess.run(["tar", "-x", "-C", tmp], input=archive, check=True)
            tree = tmp
        out = subprocess.run(
            [sys.executable, "-c", _COST_SCRIPT, cfg],
            env=dict(env, PYTHONPATH=tree),
            cwd=tmp,  # not this checkout: python -c puts the working directory first
            check=True,
            capture_output=True,
            text=True,
        ).stdout
    return json.loads(out.strip().splitlines()[-1])


def _cost(refs, dt, repeat, rounds):
    """Cost per path-second of each tree on the cost cases, trees interleaved over rounds."""
    print(
        f"1. Cost per path-second at dt = {1e3 * dt:g} ms, uptime: {os.popen('uptime').read().strip()}"
    )
    for name, c in COST_CASES.items():
        print(f"   {name}: {json.dumps(c)}")
    trees = [("old " + refs[0], refs[0]), ("main " + refs[1], refs[1]), ("this tree", None)]
    trees = [(label, ref) for label, ref in trees if ref != ""]
    best = {}
    for _ in range(rounds):
        for label, ref in trees:
            res = _run_tree(ref, dt, repeat)
            for name in COST_CASES:
                if name not in res:
                    continue
                prev = best.get((label, name))
                keep = dict(res[name])
                if prev:  # least over rounds of the warm times; first call of the first round
                    keep = dict(keep, wall=min(keep["wall"], prev["wall"]),
                                cpu=min(keep["cpu"], prev["cpu"]), first=prev["first"])  # fmt: skip
                best[label, name] = keep
    head = f"{'case':7s} {'tree':22s} {'first s':>8s} {'warm s':>8s} {'cpu s':>8s}"
    print(head + f" {'ms/path-s':>10s} {'cpu ms/path-s':>13s}  a_w (SE)")
    for name in COST_CASES:
        for label, _ in trees:
            r = best.get((label, name))
            if r is None:
                continue
            aw = ", ".join(f"{a:.4f} ({s:.4f})" for a, s in zip(r["a_w"], r["a_w_se"]))
            print(f"{name:7s} {label:22s} {r['first']:8.2f} {r['wall']:8.3f} {r['cpu']:8.3f} "
                  f"{1e3 * r['wall'] / r['path_s']:10.3f} {1e3 * r['cpu'] / r['path_s']:13.3f}  {aw}")  # fmt: skip
        new = best.get(("this tree", name))
        for label, _ in trees[:-1]:
            r = best.get((label, name))
            if r and new:
                print(f"        speed-up of this tree over {label}: {r['wall'] / new['wall']:.1f}x "
                      f"wall, {r['cpu'] / new['cpu']:.1f}x CPU; first call "
                      f"{r['first']:.1f} -> {new['first']:.1f} s")  # fmt: skip


def _control(car, run):
    c = COST_CASES["plain"]
    args = (car, Orifice(c["C"]), c["road_class"], c["speed"])
    orifice = Orifice(c["C"])
    r_t, r_s = float(tangent_resistance(car, orifice)), float(secant_resistance(car, orifice))
    plain = simulate_road(*args, key=jax.random.key(5), **run)
    rcs = np.array([r_t, r_s, 2e6, 4e6, 8e6, 16e6])
    cv = simulate_road(*args, key=jax.random.key(5), control=rcs, **run)
    path_s = run["n_paths"] * (run["duration"] - run["burn_in"])
    print(
        f"\n2. Control variate, same case, {run['n_paths']} paths of {run['duration']} s: "
        "variance of each field's estimate, plain / control (per-field factor), and the "
        "path-seconds (after burn-in) for a 1 % standard error"
    )
    fields = FIELDS[:4]
    print(
        f"{'R_c Pa/(kg/s)':>22s} " + " ".join(f"{f:>15s}" for f in fields) + f" {'1% path-s':>10s}"
    )
    need = (
        max(
            (float(getattr(plain, f + "_se")) / (0.01 * float(getattr(plain, f)))) ** 2
            for f in fields
        )
        * path_s
    )
    print(f"{'plain':>22s} " + " ".join(f"{1.0:15.2f}" for _ in fields) + f" {need:10.0f}")
    for i, rc in enumerate(rcs):
        label = {0: "tangent ", 1: "secant "}.get(i, "") + f"{rc:.3g}"
        fac = [
            (float(getattr(plain, f + "_se")) / float(getattr(cv, f + "_se")[i])) ** 2
            for f in fields
        ]
        need = (
            max(
                (float(getattr(cv, f + "_se")[i]) / (0.01 * float(getattr(cv, f)[i]))) ** 2
                for f in fields
            )
            * path_s
        )
        print(f"{label:>22s} " + " ".join(f"{x:15.2f}" for x in fac) + f" {need:10.0f}")


def _step(car):
    print(
        "\n3. The step: its exact bias of the RMS values for the linear car (the Stein equation "
        "of the ShARK recurrence with the Wk step, `road_step_bias`), in %, largest over the fields"
    )
    orifice = Orifice(3e-8)
    r_t, r_s = float(tangent_resistance(car, orifice)), float(secant_resistance(car, orifice))
    print(f"{'R Pa/(kg/s)':>22s} " + " ".join(f"{f'dt {1e3 * h:g} ms':>11s}" for h in STEPS))
    for label, r in (("tangent", r_t), ("secant", r_s), ("", 4e6), ("", 1.6e7)):
        cells = [100 * float(jnp.max(jnp.abs(road_step_bias(car, r, h)))) for h in STEPS]
        print(f"{(label + ' ' + f'{r:.3g}').strip():>22s} " + " ".join(f"{x:11.4f}" for x in cells))
    print("   Nonlinear (C = 3e-8, class B at 20 m/s, 64 paths of 12 s, control 4e6):")
    for dt in (1e-3, 2e-3):
        r = simulate_road(
            car,
            orifice,
            "B",
            20.0,
            key=jax.random.key(11),
            dt=dt,
            control=4e6,
            duration=12.0,
            n_paths=64,
            burn_in=2.0,
        )
        print(
            f"   dt {1e3 * dt:.0f} ms: "
            + "  ".join(
                f"{f} {float(getattr(r, f)):.5g}±{float(getattr(r, f + '_se')):.2g}"
                for f in FIELDS[:4]
            )
            + f"  step_bias {100 * float(r.step_bias):.3f} %"
        )


STEPS = (5e-4, 1e-3, 2e-3, 4e-3)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--paths", type=int, default=16)
    p.add_argument("--duration", type=float, default=12.0)
    p.add_argument("--baseline-ref", default=BASELINE_REF, help="old tree; '' to skip it")
    p.add_argument("--main-ref", default=MAIN_REF, help="main before the speed work; '' skips")
    p.add_argument("--dt", type=float, default=1e-3, help="step of the cost cases, s")
    p.add_argument("--repeat", type=int, default=3, help="warm calls per process (least kept)")
    p.add_argument("--rounds", type=int, default=1, help="processes per tree, interleaved")
    p.add_argument("--cost-only", action="store_true", help="only part 1")
    p.add_argument("--skip-table", action="store_true", help="only parts 1-3")
    a = p.parse_args()
    car = jaxsusp.QuarterCar.paper_table1()
    _cost((a.baseline_ref, a.main_ref), a.dt, a.repeat, a.rounds)
    if a.cost_only:
        return
    _control(car, dict(duration=a.duration, n_paths=a.paths, burn_in=2.0))
    _step(car)
    if a.skip_table:
        return
    orifice = Orifice(5e-9)
    run = dict(duration=a.duration, n_paths=a.paths, burn_in=2.0)
    _agreement(car, orifice, run)
    rows = _ratios(car, orifice, run)
    _print(rows, a.paths)
    _figure(rows)


if __name__ == "__main__":
    main()
