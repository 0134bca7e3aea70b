"""The worst error of each optimiser's converged answers against an independent reference.

For every solver whose ``converged`` is a first-order certificate (issue 29), this
recomputes the first-order residual at the returned points with code that shares
nothing with jaxsusp, and prints the worst over a set of problems beside the
solver's stated tolerance (docs/optimisation.md, "Convergence certificates"):

- lines of minima, conventional optimum, crossing, Pareto front: SciPy quad of the
  transfer functions (tests/test_optimise.py), differenced in the log coordinate
  (Richardson-extrapolated central differences, h = 1e-3): |df/dt| / f, the estimated
  distance |df/dt| / (d²f/dt²), and for the front the Lagrangian's gradient
  |grad U + mu grad Phi| / U with the returned multiplier mu;
- comfort optimum: SciPy ``minimize_scalar`` (bounded, xatol 1e-10) on its criterion,
  the distance in log eps4;
- ``--orifice``: the orifice optimum of issue 29 (Table 1 car, Z = 3 mm, ride over
  0.8-3 Hz) against LSODA from rest (80 periods), the parabola through log C +- 0.01:
  the distance in log C (about 3 minutes on 2 shared cores).

Run: ``python benchmarks/certificates.py [--orifice]``
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

import jax  # noqa: E402

jax.config.update("jax_enable_x64", True)

from numpy.polynomial import Polynomial as Poly  # noqa: E402
from scipy.optimize import minimize_scalar  # noqa: E402
from test_optimise_studies import _air, _reference_rms  # noqa: E402

import jaxsusp  # noqa: E402
from jaxsusp.criteria import road_criterion  # noqa: E402
from jaxsusp.optimise import (  # noqa: E402
    comfort_optimum,
    conventional_optimum,
    minima_line,
    optimum_orifice,
    pareto_front,
    ride_handling_optimum,
)

PAIRS = [(0.15, 0.2), (0.2, 0.15), (0.175439, 0.689525)]
NAME = {"ride": "u", "handling": "tau", "travel": "eta"}


def derivs(f, t, h=1e-3):
    """f, f' (Richardson) and f'' (central) at t."""
    f0, fp, fm, fp2, fm2 = f(t), f(t + h), f(t - h), f(t + 2 * h), f(t - 2 * h)
    g = (4.0 * (fp - fm) / (2 * h) - (fp2 - fm2) / (4 * h)) / 3.0
    return f0, g, (fp - 2 * f0 + fm) / h**2


def lines():
    res, dist, n = 0.0, 0.0, 0
    eps2 = np.geomspace(1.05, 20.0, 8)
    for e1, e3 in PAIRS:
        for crit in ("ride", "handling", "travel"):
            line = minima_line(e1, e3, eps2, crit)
            for k in np.flatnonzero(np.asarray(line.converged) & ~np.asarray(line.on_bound)):
                f = lambda b, k=k, e1=e1, e3=e3, c=crit: _air(e1, eps2[k], e3, math.exp(b), NAME[c])  # noqa: E731
                f0, g, h = derivs(f, math.log(float(line.eps4[k])))
                res, dist, n = max(res, abs(g) / f0), max(dist, abs(g) / h), n + 1
    return res, dist, n


def conventional():
    res, dist, n = 0.0, 0.0, 0
    for e1, e3 in PAIRS:
        for crit in ("ride", "handling"):
            opt = conventional_optimum(e1, e3, crit)
            if not bool(opt.converged) or bool(opt.on_bound):
                continue

            def f(t, e1=e1, e3=e3, crit=crit):
                return _reference_rms(
                    e1, e3, Poly([1.0, 2.0 * math.exp(t)]), Poly([1.0]), NAME[crit]
                )

            f0, g, h = derivs(f, math.log(float(opt.xi)))
            res, dist, n = max(res, abs(g) / f0), max(dist, abs(g) / h), n + 1
    return res, dist, n


def crossing():
    res, n = 0.0, 0
    for e1, e3 in PAIRS:
        o = ride_handling_optimum(e1, e3, warn=False)
        if not bool(o.converged):
            continue
        for name in ("u", "tau"):

            def f(b, name=name, e1=e1, e3=e3, o=o):
                return _air(e1, float(o.eps2), e3, math.exp(b), name)

            f0, g, _ = derivs(f, math.log(float(o.eps4)))
            res, n = max(res, abs(g) / f0), n + 1
    return res, n


def front():
    e1, e3 = PAIRS[0]
    fr = pareto_front(e1, e3, "ride", n=8)
    lo = np.array([math.log(0.02), math.log(0.01)])
    hi = np.array([math.log(19.0), math.log(50.0)])
    res, con, n = 0.0, 0.0, 0
    for k in range(1, 8):  # point 0 is the degenerate least-Phi point
        if not bool(fr.converged[k]):
            continue
        x = np.array([math.log(float(fr.eps2[k]) - 1.0), math.log(float(fr.eps4[k]))])
        mu = float(fr.multiplier[k])
        U0 = _air(e1, float(fr.eps2[k]), e3, float(fr.eps4[k]), "u")
        for j in range(2):
            if bool(fr.on_bound[k, j]) or x[j] <= lo[j] or x[j] >= hi[j]:
                continue

            def along(t, name, j=j, x=x):
                y = x.copy()
                y[j] = t
                return _air(e1, 1.0 + math.exp(y[0]), e3, math.exp(y[1]), name)

            gU = derivs(lambda t: along(t, "u"), x[j], 1e-4)[1]
            gP = derivs(lambda t: along(t, "eta"), x[j], 1e-4)[1]
            res = max(res, abs(gU + mu * gP) / U0)
        phi = _air(e1, float(fr.eps2[k]), e3, float(fr.eps4[k]), "eta")
        con, n = max(con, abs(phi - float(fr.level[k])) / float(fr.level[k])), n + 1
    return res, con, n


def comfort():
    car = jaxsusp.QuarterCar.paper_table1()
    worst, n = 0.0, 0
    for crit in ("comfort_iso2631", "travel", "tyre_load"):
        o = comfort_optimum(car, "B", [20.0], criterion=crit, xtol=1e-6)
        if not bool(o.converged[0]) or bool(o.on_bound[0]):
            continue
        f = road_criterion(crit, car, "B", 20.0)

        def fun(x, f=f):
            return float(f(jaxsusp.Design(car.eps1, car.eps2, car.eps3, math.exp(x))))

        lo, hi = math.log(0.01), math.log(100.0)
        r = minimize_scalar(fun, bounds=(lo, hi), method="bounded", options={"xatol": 1e-10})
        worst, n = max(worst, abs(math.log(float(o.eps4[0])) - r.x)), n + 1
    return worst, n


def orifice():
    from test_optimise_orifice_certificate import BAND, CAR, Z, ref_offset

    o = optimum_orifice(CAR, Z, BAND, "ride")
    offset, J0 = ref_offset(o.C, BAND, 80)
    return o, offset, J0


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--orifice", action="store_true", help="also the orifice optimum vs LSODA")
    args = p.parse_args()
    t = time.time()
    r, d, n = lines()
    print(f"minima_line          {n:3d} points  |f'|/f {r:.2e} (tol 1e-8)  |f'|/f'' {d:.2e}")
    r, d, n = conventional()
    print(f"conventional_optimum {n:3d} points  |f'|/f {r:.2e} (tol 1e-8)  |f'|/f'' {d:.2e}")
    r, n = crossing()
    print(f"ride_handling_opt.   {n:3d} slopes  |f'|/f {r:.2e} (tol 1e-8)")
    r, c, n = front()
    print(f"pareto_front         {n:3d} points  |grad L|/U {r:.2e} (tol 1e-8)  |Phi-L|/L {c:.2e}")
    d, n = comfort()
    print(f"comfort_optimum      {n:3d} criteria |log eps4 - ref| {d:.2e} (xtol 1e-6)")
    if args.orifice:
        o, offset, J0 = orifice()
        print(
            f"optimum_orifice      C {o.C:.6e}  log_C_error {o.log_C_error:.2e}  LSODA offset "
            f"{offset:.2e} (xtol 1e-3)  J {o.value:.8f} vs {J0:.8f}  newton {o.newton_iterations}"
        )
    print(f"({time.time() - t:.0f} s)")


if __name__ == "__main__":
    main()
