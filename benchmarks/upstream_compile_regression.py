"""Upstream-style reproducer: XLA CPU compile time on jax 0.9.2 against jax 0.12.

Standalone (jax, and diffrax for the first two programs; no jaxsusp). Two kinds of program:

- ``plain`` and ``jvp`` (jax + diffrax): the shape of jaxsusp's periodic shooting
  step: 16 lanes of a forced nonlinear 2-DOF oscillator with 4 quadrature states, one
  period with `diffrax.Dopri8`, a PID controller (rtol = atol = 1e-8), a boolean event
  and ``throw=False``, differentiated in forward mode (`jax.jvp` vmapped over the 5
  unit tangents, `diffrax.ForwardMode`), and the same solve without tangents.
- ``newton`` and ``derivs`` (jax only): the shape of jaxsusp's line-of-minima kernel:
  64 lanes (`jax.vmap`) of a deep elementwise closed-form criterion f(t) in one
  log coordinate: five complex poles in closed form, their residues for three
  numerators, the exact integrals over r in [0, 20] of dr / (i r - s_k) (`arctan2`,
  `log1p`) and the Hermitian double sum over the poles, the numerator picked by a
  dynamic index. ``newton`` runs 20 passes of a `jax.lax.fori_loop` of safeguarded
  Newton steps on f'(t) with f' and f'' by forward mode (`jax.jvp` of `jax.jvp`),
  keeping the best point; ``derivs`` is (f, f', f'') of the 64 lanes alone.
- ``fusions`` (jax only): 100 independent ``sum(sin(c x))`` of 64 values, a few small
  fusions each: the code generation of many small fusions holding a transcendental
  function (the line kernel's program holds about a hundred fusions); jax 0.12.1's XLA
  compiles it about 4x slower than 0.9.2's at the default options, 2.6x at level 0.

Each is traced, lowered and compiled with the public AOT API
(``jax.jit(f).trace(...).lower().compile(...)``, ``jax.jit(f).lower`` on jax without
``trace``), and the CPU seconds of the process (every thread) for each stage are
printed (each program and option in a fresh process), for XLA's default options and
for each option set that the installed XLA takes (``name=value`` pairs joined by
``,``): ``xla_cpu_use_fusion_emitters=False`` (jax <= 0.9, removed from later XLA,
whose fusion emitters are then the only code path), ``xla_backend_optimization_level``
0 and 1, and both. The CPU seconds of one call (after compilation, least of 5) are
printed beside them.

``--python PY [PY ...]`` runs the same script under other interpreters (stacks), one
after the other in one session, e.g.
``python benchmarks/upstream_compile_regression.py --python python /work/venv313/bin/python``;
``--programs newton derivs --repeat 3`` times the jax-only programs three times each,
the stacks interleaved, and prints the least and the median.
"""

import argparse
import json
import statistics
import subprocess
import sys

CHILD = r"""
import json, sys, time
import jax
jax.config.update("jax_enable_x64", True)
import jax.numpy as jnp


def diffrax_programs():
    import diffrax

    lanes = 16

    def field(t, y, args):
        c, f = args
        w = 2 * jnp.pi * f
        road = 0.5 * jnp.sin(w * t)
        x = y[0] - y[2]
        spring = x + 0.3 * x ** 3 + c * jnp.tanh(50.0 * (y[1] - y[3])) * jnp.abs(y[1] - y[3]) ** 0.5
        dy = jnp.stack([y[1], -spring - 0.1 * y[4], y[3], 10 * spring - 100 * (y[2] - road), -y[4] + x])
        q = w * jnp.stack([y[0] * jnp.sin(w * t), y[0] * jnp.cos(w * t), y[2] * jnp.sin(w * t), y[2] * jnp.cos(w * t)])
        return jnp.concatenate([dy, q])

    def event(t, y, args, **kw):
        return jnp.any(~jnp.isfinite(y)) | (jnp.abs(y[0]) > 1e3)

    def period(y5, c, f):
        sol = diffrax.diffeqsolve(
            diffrax.ODETerm(field), diffrax.Dopri8(), 0.0, 1.0 / f, 1.0 / (64 * f),
            jnp.concatenate([y5, jnp.zeros(4)]), args=(c, f), saveat=diffrax.SaveAt(t1=True),
            stepsize_controller=diffrax.PIDController(rtol=1e-8, atol=1e-8),
            event=diffrax.Event(event), max_steps=20000, throw=False, adjoint=diffrax.ForwardMode(),
        )
        return sol.ys[-1], sol.result

    def newton(y5, c, f):
        jvp = lambda t: jax.jvp(lambda y: period(y, c, f)[0], (y5,), (t,))
        return jax.vmap(jvp, out_axes=(None, 0))(jnp.eye(5))

    args = (jnp.full((lanes, 5), 0.01), jnp.linspace(0.1, 1.0, lanes), jnp.linspace(0.5, 8.0, lanes))
    return {"jvp": (jax.vmap(newton), args),
            "plain": (jax.vmap(lambda y, c, f: period(y, c, f)[0]), args)}


def criterion_programs():
    lanes, r2 = 64, 20.0
    k = jnp.arange(1.0, 6.0)

    def criterion(t, a, idx):
        # f(t) = integral over r in [0, r2] of |A(i r) / Q(i r)|^2 in modal form, with
        # closed-form poles s_k(x = exp t) and residues of three numerators A.
        x = jnp.exp(t)
        wn = a * k
        zeta = 0.05 * k + x / k
        s = jax.lax.complex(-zeta * wn, wn * jnp.sqrt(jnp.maximum(1.0 - zeta * zeta, 1e-3)))
        dq = s * (s + 2.0) + x * (1.0 + 0.1 * s * s)
        nums = jnp.stack([1.0 + 0.3 * s, x * s * s, 1.0 + x * s - 0.2 * s * s * s])
        rho = nums[idx] / dq
        tt, w = -s.real, s.imag
        d1, d2 = -w, r2 - w
        arg = jnp.arctan2(tt * r2, tt * tt + d1 * d2)
        log = 0.5 * jnp.log1p(r2 * (d1 + d2) / (tt * tt + d1 * d1))
        big_l = jax.lax.complex(arg, -log)
        gram = -1.0 / (s[:, None] + jnp.conj(s)[None, :])
        v = jnp.sum(gram * jnp.conj(rho)[None, :], axis=-1)
        return 2.0 * jnp.sum(rho * big_l * v).real + 0.01 * (t - 1.0) ** 2

    def derivs(t, a, idx):
        fg = lambda t: jax.jvp(lambda t: criterion(t, a, idx), (t,), (1.0,))
        (f, g), (_, h) = jax.jvp(fg, (t,), (1.0,))
        return f, g, h

    def newton(a, idx):
        def body(i, state):
            t, best_t, best_g = state
            f, g, h = jax.vmap(derivs)(t, a, idx)
            better = jnp.abs(g) < jnp.abs(best_g)
            best_t, best_g = jnp.where(better, t, best_t), jnp.where(better, g, best_g)
            step = jnp.where(h > 0, -g / h, -jnp.sign(g))
            return jnp.clip(t + jnp.clip(step, -1.0, 1.0), -4.0, 4.0), best_t, best_g

        z = jnp.zeros(lanes)
        return jax.lax.fori_loop(0, 20, body, (z, z, jnp.inf + z))[1:]

    def fusions(x):
        # 100 independent small kernels (a reduction ends each fusion), each with a sin:
        # the code generation of small transcendental fusions.
        return jnp.stack([jnp.sum(jnp.sin(x * (i + 1.0))) for i in range(100)])

    a = jnp.linspace(1.0, 3.0, lanes)
    idx = jnp.zeros(lanes, dtype=jnp.int32)
    return {"newton": (newton, (a, idx)),
            "derivs": (jax.vmap(derivs), (jnp.linspace(-2.0, 2.0, lanes), a, idx)),
            "fusions": (fusions, (jnp.linspace(0.0, 1.0, lanes),))}


pname, oname = sys.argv[1], sys.argv[2]
fun, args = (criterion_programs() if pname in ("newton", "derivs", "fusions") else diffrax_programs())[pname]
opts = None
if oname != "default":
    opts = {}
    for pair in oname.split(","):
        name, value = pair.split("=")
        opts[name] = {"False": False, "True": True}.get(value, value)
    try:
        jax.jit(lambda x: x + 1).lower(1.0).compile(compiler_options=opts)
    except Exception:
        print(json.dumps(None))
        sys.exit()
jitted = jax.jit(fun)
c0 = time.process_time()
traced = jitted.trace(*args) if hasattr(jitted, "trace") else None
c1 = time.process_time()
lowered = traced.lower() if traced is not None else jitted.lower(*args)
c2 = time.process_time()
compiled = lowered.compile(compiler_options=opts) if opts else lowered.compile()
c3 = time.process_time()
jax.block_until_ready(compiled(*args))
runs = []
for _ in range(5):
    t = time.process_time()
    jax.block_until_ready(compiled(*args))
    runs.append(time.process_time() - t)
print(json.dumps({"jax": jax.__version__, "row": [c1 - c0, c2 - c1, c3 - c2, min(runs)]}))
"""

OPTIONS = {
    "diffrax": [
        "default",
        "xla_cpu_use_fusion_emitters=False",
        "xla_backend_optimization_level=1",
        "xla_backend_optimization_level=0",
    ],
    "criterion": [
        "default",
        "xla_cpu_use_fusion_emitters=False",
        "xla_backend_optimization_level=0",
        "xla_backend_optimization_level=0,xla_cpu_use_fusion_emitters=False",
        "xla_backend_optimization_level=1",
    ],
}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--python", nargs="+", default=[sys.executable])
    ap.add_argument(
        "--programs", nargs="+", default=["jvp", "plain", "newton", "derivs", "fusions"]
    )
    ap.add_argument(
        "--options",
        nargs="+",
        default=None,
        help="option sets (name=value pairs joined by ','); default: per program kind",
    )
    ap.add_argument("--repeat", type=int, default=1, help="fresh processes per cell")
    args = ap.parse_args()
    with open("/proc/loadavg") as f:
        print(f"load average at start: {f.read().split()[0]} (CPU seconds are less sensitive)")
    print(
        f"{'jax':7s} {'program':8s} {'XLA options':66s} "
        f"{'trace cpu':>9s} {'lower cpu':>9s} {'compile cpu':>17s} {'run cpu':>7s}"
    )
    print(f"{'':94s} {'(least/median)':>17s}")
    for prog in args.programs:
        kind = "criterion" if prog in ("newton", "derivs", "fusions") else "diffrax"
        for opt in args.options or OPTIONS[kind]:
            rows = {py: [] for py in args.python}
            skip = set()
            for _ in range(args.repeat):
                for py in args.python:  # the stacks interleaved
                    if py in skip:
                        continue
                    res = subprocess.run(
                        [py, "-c", CHILD, prog, opt], capture_output=True, text=True, timeout=1800
                    )
                    if res.returncode != 0:
                        print(f"{py}: failed: {res.stderr.strip().splitlines()[-1]}")
                        skip.add(py)
                        continue
                    r = json.loads(res.stdout.strip().splitlines()[-1])
                    if r is None:
                        print(f"{py:7s} {prog:8s} {opt:66s} (option not in this XLA)")
                        skip.add(py)
                        continue
                    rows[py].append((r["jax"], r["row"]))
            for got in rows.values():
                if not got:
                    continue
                comp = [row[2] for _, row in got]
                tr, lo, run = (min(row[i] for _, row in got) for i in (0, 1, 3))
                spread = f"{min(comp):.2f}/{statistics.median(comp):.2f}"
                print(
                    f"{got[0][0]:7s} {prog:8s} {opt:66s} {tr:9.2f} {lo:9.2f} {spread:>17s} {run:7.3f}"
                )


if __name__ == "__main__":
    main()
