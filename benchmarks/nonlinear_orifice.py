"""The orifice optimised on the nonlinear model against the linear optimum mapped to C.

For road amplitudes of 1, 2 and 5 mm and the band 0.5-8 Hz (16 points), the
conductance C* minimising the ride criterion (RMS of r² |Z_s/Z|) of the
nonlinear periodic response (`jaxsusp.optimise.optimum_orifice`: gradients by
the implicit function theorem through the shooting fixed point, optax Adam),
beside the linear model's optimal R_F mapped to C through the paper's secant
resistance (eq. 21) and through the tangent (small-amplitude) resistance; the
nonlinear criterion at each of the three conductances, and the run time.

Run: python benchmarks/nonlinear_orifice.py [--criterion ride] [--amplitudes 1e-3 2e-3 5e-3]
"""

import argparse
import time

import jax
import jax.numpy as jnp
import numpy as np

jax.config.update("jax_enable_x64", True)

import jaxsusp  # noqa: E402
from jaxsusp import nonlinear as nl  # noqa: E402
from jaxsusp.optimise import optimum_orifice  # noqa: E402

CAR = jaxsusp.QuarterCar()


def criterion(C, Z, f, name):
    fr = nl.frequency_response(CAR, nl.Orifice(C), Z, f, tol=1e-7, rtol=1e-9, atol=1e-9)
    r = 2 * np.pi * np.asarray(f) / float(CAR.omega_s)
    q = {"ride": r**2 * fr.z_s, "travel": fr.travel, "handling": fr.tyre_force}[name]
    return float(np.sqrt(np.mean(np.asarray(q) ** 2))), bool(np.all(fr.converged))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--criterion", default="ride")
    ap.add_argument("--amplitudes", type=float, nargs="+", default=[1e-3, 2e-3, 5e-3])
    opt = ap.parse_args()
    jaxsusp.enable_compilation_cache()
    f = jnp.linspace(0.5, 8.0, 16)
    print(f"criterion {opt.criterion}, band 0.5-8 Hz (16 points), Table 1 car, b = 0.3")
    print(
        "| Z (mm) | C* nonlinear (1e-9 m³/(s Pa)) | J(C*) | C secant | J | C tangent | J | iters | s |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for Z in opt.amplitudes:
        t = time.perf_counter()
        o = optimum_orifice(CAR, Z, f, opt.criterion)
        s = time.perf_counter() - t
        Js, _ = criterion(o.C_secant, Z, f, opt.criterion)
        Jt, _ = criterion(o.C_tangent, Z, f, opt.criterion)
        print(
            f"| {Z * 1e3:g} | {o.C * 1e9:.3f} | {o.value:.5f} | {o.C_secant * 1e9:.3f} | {Js:.5f} "
            f"| {o.C_tangent * 1e9:.3f} | {Jt:.5f} | {o.iterations}{'' if o.converged else ' (not converged)'} "
            f"| {s:.0f} |"
        )
    print(f"linear optimum R_F = {o.R_F_linear:.4g} Pa/(kg/s) (the same for every amplitude)")


if __name__ == "__main__":
    main()
