"""Where the linear random-road result stops holding: the nonlinear SDE against Lyapunov.

For the Table 1 car with the orifice C = 5e-9 m³/(s Pa) (b = 0.3, a = 0.999),
runs `jaxsusp.nonlinear.random_road_response` over ISO 8608 classes A-D and a
few speeds and divides its acc_wk_rms and travel_rms by the exact linear
values (`jaxsusp.road.random_road_response`) with the tangent resistance
(the small-amplitude limit) and with eq. 21's secant resistance. Prints the
agreement at small roughness (with standard errors), the table of ratios,
and saves docs/gallery/nonlinear_random_road.png.

    python benchmarks/nonlinear_random_road.py [--paths 16] [--duration 12]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import jax
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import jaxsusp  # noqa: E402
from jaxsusp import criteria  # noqa: E402
from jaxsusp.criteria import ROAD_CLASSES  # noqa: E402
from jaxsusp.nonlinear import (  # noqa: E402
    Orifice,
    random_road_response,
    secant_resistance,
    tangent_resistance,
)

CLASSES = ("A", "B", "C", "D")
SPEEDS = (1.0, 3.0, 10.0, 30.0)
LOW_SPEEDS = (1e-3, 1e-2, 0.1, 0.3)  # class A only: where the linear result still holds
FIELDS = ("acc_rms", "acc_wk_rms", "travel_rms", "tyre_force_rms", "tyre_load_ratio")
OUT = Path(__file__).resolve().parents[1] / "docs" / "gallery" / "nonlinear_random_road.png"


def _agreement(car, orifice, run):
    r_t = float(tangent_resistance(car, orifice))
    nl = random_road_response(car, orifice, "A", 1e-3, key=jax.random.key(0), **run)
    lin = criteria.road_response(car.design(r_t), car, "A", 1e-3)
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
        nl = random_road_response(car, orifice, c, v, key=jax.random.key(1), **run)
        jax.block_until_ready(nl.acc_wk_rms)
        row = dict(cls=c, speed=v, n_ok=int(np.sum(nl.ok)), s=time.perf_counter() - t0)
        for kind, r_f in r_lin.items():
            lin = criteria.road_response(car.design(r_f), car, c, v)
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


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--paths", type=int, default=16)
    p.add_argument("--duration", type=float, default=12.0)
    a = p.parse_args()
    car = jaxsusp.QuarterCar.paper_table1()
    orifice = Orifice(5e-9)
    run = dict(duration=a.duration, n_paths=a.paths, burn_in=2.0, dt=1e-3)
    _agreement(car, orifice, run)
    rows = _ratios(car, orifice, run)
    _print(rows, a.paths)
    _figure(rows)


if __name__ == "__main__":
    main()
