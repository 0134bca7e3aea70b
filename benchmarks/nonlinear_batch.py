"""Batched nonlinear periodic steady states: diffrax shooting (vmap) vs a solve_ivp loop.

256 cases (16 frequencies x 4 road amplitudes x 4 orifice conductances) solved by
`jaxsusp.nonlinear.frequency_response` in one call: the default
``method="shooting"`` (Newton on the Poincaré map, monodromy by forward mode,
Broyden updates, cases dropped from the batch as they converge) and
``method="integrate"`` (period by period, contraction-rate stopping rule).
The baseline is a plain SciPy loop doing the previous default algorithm (same
start, period-by-period integration with the same harmonic quadratures and the
1e-4 change-per-period test) with `solve_ivp(method=..., rtol=atol=1e-10)` on
the same scaled states; it is timed on an evenly spread subset of the cases and
extrapolated per case (said in the output). Every result is compared with the
true periodic state, a tight shooting solve (rtol = atol = 1e-11, tol = 1e-8):
the largest relative error of |Z_s/Z|, |Z_u/Z|, travel and tyre force.
Also the 5.5 Hz, Z = 4 mm, C = 30e-9 case of issue 13 (truth 0.1758449).

Run: python benchmarks/nonlinear_batch.py [--subset 16] [--method DOP853]
"""

import argparse
import time

import jax
import jax.numpy as jnp
import numpy as np
from scipy.integrate import solve_ivp

jax.config.update("jax_enable_x64", True)

import jaxsusp  # noqa: E402
from jaxsusp import nonlinear as nl  # noqa: E402

CAR = jaxsusp.QuarterCar()
RTOL = ATOL = 1e-10
FIELDS = ("z_s", "z_u", "travel", "tyre_force")


def cases():
    f = np.geomspace(0.5, 8.0, 16)
    Z = np.array([1e-5, 1e-4, 1e-3, 2e-3])
    C = np.array([5e-9, 10e-9, 20e-9, 80e-9])
    F, A, K = np.meshgrid(f, Z, C, indexing="ij")
    return F.ravel(), A.ravel(), K.ravel()


def run_diffrax(f, Z, C, repeats=3, **kw):
    args = (CAR, nl.Orifice(jnp.asarray(C)), jnp.asarray(Z), jnp.asarray(f))
    t = time.perf_counter()
    out = jax.block_until_ready(nl.frequency_response(*args, **kw))
    compile_s = time.perf_counter() - t
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        out = jax.block_until_ready(nl.frequency_response(*args, **kw))
        times.append(time.perf_counter() - t)
    return out, compile_s, min(times, default=float("nan"))


def rel_err(out, truth, idx=slice(None)):
    return max(
        float(
            np.max(
                np.abs(np.asarray(getattr(out, k))[idx] / np.asarray(getattr(truth, k))[idx] - 1)
            )
        )
        for k in FIELDS
    )


# ------------------------------------------------------------------ SciPy baseline (numpy RHS)

K = {k: float(getattr(CAR, k)) for k in ("P_A", "n", "R", "T_0", "rho_ANR", "T_ANR")}
K.update({k: float(getattr(CAR, k)) for k in ("A_0", "alpha", "v", "V_10", "V_20")})
K.update({k: float(getattr(CAR, k)) for k in ("m_s", "m_u", "k_t", "P_0", "C_2", "k_v1")})
K["w"] = float(CAR.omega_s)


def flow(P_1, P_2, C, b=0.3, a=0.999):
    P_U, P_D = max(P_1, P_2), min(P_1, P_2)
    x = P_D / P_U
    k = C * K["rho_ANR"] * np.sqrt(K["T_ANR"] / (K["T_0"] * (P_U / K["P_0"]) ** (1 - 1 / K["n"])))
    if x > a:
        return k * np.sqrt(1 - ((a - b) / (1 - b)) ** 2) / (1 - a) * (P_1 - P_2)
    phi = 1.0 if x <= b else np.sqrt(1 - ((x - b) / (1 - b)) ** 2)
    return np.sign(P_1 - P_2) * k * P_U * phi


def rhs(t, y, Z, omega, C, L, mc):
    """Same scaled mass-form states as jaxsusp.nonlinear, written out in numpy."""
    x = L * (y[0] - y[2])
    rho0 = K["P_0"] / (K["R"] * K["T_0"])
    dm = mc * y[4]
    V_1 = K["V_10"] + K["v"] * x
    A = K["A_0"] + K["alpha"] * x
    P_1 = K["P_0"] * ((rho0 * K["V_10"] + dm) / (rho0 * V_1)) ** K["n"]
    P_2 = K["P_0"] * ((rho0 * K["V_20"] - dm) / (rho0 * K["V_20"])) ** K["n"]
    F = (P_1 - K["P_0"]) * A + (K["P_0"] - K["P_A"]) * K["alpha"] * x
    G = flow(P_1, P_2, C)
    tyre = K["k_t"] * (Z * np.sin(omega * t) - L * y[2])
    s, c = np.sin(omega * t), np.cos(omega * t)
    w = K["w"]
    return [
        w * y[1],
        F / K["m_s"] / (L * w),
        w * y[3],
        (-F + tyre) / K["m_u"] / (L * w),
        -G / mc,
        omega * y[0] * s,
        omega * y[0] * c,
        omega * y[2] * s,
        omega * y[2] * c,
    ]


def start(f, Z, C):
    omega = 2 * np.pi * f
    R = float(nl.describing_resistance(CAR, nl.Orifice(C), Z, f))
    lin = nl.linear_frequency_response(CAR, R, f)
    X_s, X_u = (
        complex(a * np.exp(1j * b)) for a, b in ((lin.z_s, lin.phase_z_s), (lin.z_u, lin.phase_z_u))
    )
    # The reservoir's pressure phasor of the same linear model (per m of road).
    s, rho0 = 1j * omega, K["P_0"] / (K["R"] * K["T_0"])
    C_1 = K["V_10"] / (K["n"] * K["R"] * K["T_0"])
    p_1 = -rho0 * K["v"] * (X_s - X_u) / (C_1 + K["C_2"] / (1 + s * R * K["C_2"]))
    p_2 = p_1 / (1 + s * R * K["C_2"])
    L, mc, w = Z, K["C_2"] * K["k_v1"] * Z / K["A_0"], K["w"]
    rho0 = K["P_0"] / (K["R"] * K["T_0"])
    dm2 = rho0 * K["V_20"] * ((1 + (p_2 * Z).imag / K["P_0"]) ** (1 / K["n"]) - 1)
    y0 = [
        (X_s * Z).imag / L,
        (X_s * Z).real * omega / (L * w),
        (X_u * Z).imag / L,
        (X_u * Z).real * omega / (L * w),
        -dm2 / mc,
    ]
    return np.array(y0), L, mc


def run_scipy_case(f, Z, C, method, tol=1e-4, max_periods=200):
    """The previous default: periods until |Z_s/Z| changes by < tol; returns the 4 ratios."""
    y, L, mc = start(f, Z, C)
    omega, T = 2 * np.pi * f, 1 / f
    amp, k = -1.0, 0
    while k < max_periods:
        sol = solve_ivp(
            rhs,
            (0.0, T),
            np.concatenate([y, np.zeros(4)]),
            method=method,
            rtol=RTOL,
            atol=ATOL,
            args=(Z, omega, C, L, mc),
        )
        ye = sol.y[:, -1]
        y = ye[:5]
        X = complex(ye[5], ye[6]) * L / (np.pi * Z)
        Xu = complex(ye[7], ye[8]) * L / (np.pi * Z)
        new = abs(X)
        k += 1
        if k >= 2 and abs(new - amp) < tol * new:
            break
        amp = new
    return dict(z_s=abs(X), z_u=abs(Xu), travel=abs(X - Xu), tyre_force=abs(1 - Xu)), k


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--subset", type=int, default=16, help="SciPy cases timed (spread evenly)")
    ap.add_argument("--method", default="DOP853", help="solve_ivp method (DOP853, LSODA, Radau)")
    opt = ap.parse_args()
    f, Z, C = cases()
    n = f.size
    truth, _, _ = run_diffrax(f, Z, C, repeats=0, rtol=1e-11, atol=1e-11, tol=1e-8, max_periods=20)
    print(
        f"cases: {n}; truth: shooting at rtol=atol=1e-11, tol=1e-8, all ok: {bool(jnp.all(truth.ok))}"
    )
    results, outs = {}, {}
    for name, kw in [("shooting", {}), ("integrate", dict(method="integrate"))]:
        out, compile_s, jax_s = run_diffrax(f, Z, C, **kw)
        results[name], outs[name] = jax_s / n, out
        print(
            f"diffrax {name} (defaults): compile+first run {compile_s:.1f} s; batched run "
            f"(min of 3) {jax_s:.2f} s = {jax_s / n * 1e3:.2f} ms per case; all ok "
            f"{bool(jnp.all(out.ok))}; periods max {int(out.periods.max())}, mean "
            f"{float(out.periods.mean()):.1f}; max rel. error vs truth {rel_err(out, truth):.2e}"
        )
    idx = np.linspace(0, n - 1, opt.subset).round().astype(int)
    t = time.perf_counter()
    errs, periods = [], []
    for i in idx:
        got, k = run_scipy_case(f[i], Z[i], C[i], opt.method)
        errs.append(max(abs(got[key] / float(getattr(truth, key)[i]) - 1) for key in FIELDS))
        periods.append(k)
    per_sp = (time.perf_counter() - t) / len(idx)
    print(
        f"solve_ivp ({opt.method}, rtol=atol={RTOL:g}, old 1e-4 test) loop over {len(idx)} of {n} "
        f"cases: {per_sp * 1e3:.1f} ms per case (extrapolated); periods {periods}; "
        f"max rel. error vs truth {max(errs):.2e} (shooting on the same cases: "
        f"{rel_err(outs['shooting'], truth, idx):.2e})"
    )
    for name, per in results.items():
        print(f"ratio per case, solve_ivp loop / diffrax {name}: {per_sp / per:.1f}x")
    one = nl.Orifice(30e-9)
    for name, kw in [("shooting", {}), ("integrate", dict(method="integrate"))]:
        for extra in ({}, dict(tol=1e-4)) if name == "integrate" else ({},):
            fr = nl.frequency_response(CAR, one, 4e-3, [5.5], **kw, **extra)
            print(
                f"5.5 Hz, 4 mm, C = 30e-9, {name} {extra or 'defaults'}: |Z_s/Z| = "
                f"{float(fr.z_s[0]):.7f} (truth 0.1758449, rel. error "
                f"{float(fr.z_s[0]) / 0.1758449 - 1:+.1e}), converged {bool(fr.converged[0])}, "
                f"periods {int(fr.periods[0])}"
            )


if __name__ == "__main__":
    main()
