"""Upstream-style reproducer: XLA CPU compile time of a vmapped diffrax solve, jax 0.9.2 vs 0.12.

Standalone (jax, diffrax; no jaxsusp). The program is the shape of jaxsusp's periodic
shooting step: 16 lanes of a forced nonlinear 2-DOF oscillator with 4 quadrature
states, one period with `diffrax.Dopri8`, a PID controller (rtol = atol = 1e-8), a
boolean event and ``throw=False``, differentiated in forward mode (`jax.jvp` vmapped
over the 5 unit tangents, `diffrax.ForwardMode`), and the same solve without tangents.
Each is traced, lowered and compiled with the public AOT API
(``jax.jit(f).trace(...).lower().compile(...)``, ``jax.jit(f).lower`` on jax without
``trace``), and the CPU seconds of the process (every thread) for each stage are
printed (each program and option in a fresh process), for XLA's default options and
for each option that the installed XLA takes:
``xla_cpu_use_fusion_emitters=False`` (jax <= 0.9, removed from later XLA) and
``xla_backend_optimization_level`` 0 and 1. The CPU seconds of one call (after compilation, least of 5) are
printed beside them.

``--python PY [PY ...]`` runs the same script under other interpreters (stacks), one
after the other in one session, e.g.
``python benchmarks/upstream_compile_regression.py --python python /work/venv313/bin/python``.
"""

import argparse
import json
import subprocess
import sys

CHILD = r"""
import json, sys, time
import jax
jax.config.update("jax_enable_x64", True)
import diffrax
import jax.numpy as jnp

LANES = 16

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

programs = {"jvp": jax.vmap(newton), "plain": jax.vmap(lambda y, c, f: period(y, c, f)[0])}
args = (jnp.full((LANES, 5), 0.01), jnp.linspace(0.1, 1.0, LANES), jnp.linspace(0.5, 8.0, LANES))
pname, oname = sys.argv[1], sys.argv[2]
opts = None
if oname != "default":
    name, value = oname.split("=")
    opts = {name: {"False": False, "True": True}.get(value, value)}
    try:
        jax.jit(lambda x: x + 1).lower(1.0).compile(compiler_options=opts)
    except Exception:
        print(json.dumps(None))
        sys.exit()
jitted = jax.jit(programs[pname])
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
run = min(runs)
print(json.dumps({"jax": jax.__version__, "diffrax": diffrax.__version__,
                  "row": [c1 - c0, c2 - c1, c3 - c2, run]}))
"""


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--python", nargs="+", default=[sys.executable])
    ap.add_argument("--programs", nargs="+", default=["jvp", "plain"])
    ap.add_argument(
        "--options",
        nargs="+",
        default=[
            "default",
            "xla_cpu_use_fusion_emitters=False",
            "xla_backend_optimization_level=1",
            "xla_backend_optimization_level=0",
        ],
    )
    args = ap.parse_args()
    with open("/proc/loadavg") as f:
        print(f"load average at start: {f.read().split()[0]} (CPU seconds are less sensitive)")
    print(
        f"{'jax':7s} {'program':20s} {'XLA options':34s} "
        f"{'trace cpu':>9s} {'lower cpu':>9s} {'compile cpu':>11s} {'run cpu':>7s}"
    )
    for prog in args.programs:
        for opt in args.options:
            for py in args.python:
                res = subprocess.run(
                    [py, "-c", CHILD, prog, opt], capture_output=True, text=True, timeout=1800
                )
                if res.returncode != 0:
                    print(f"{py}: failed: {res.stderr.strip().splitlines()[-1]}")
                    continue
                r = json.loads(res.stdout.strip().splitlines()[-1])
                if r is None:
                    print(f"{py:7s} {prog:20s} {opt:34s} (option not in this XLA)")
                    continue
                tr, lo, co, run = r["row"]
                print(
                    f"{r['jax']:7s} {prog:20s} {opt:34s} {tr:9.2f} {lo:9.2f} {co:11.2f} {run:7.3f}"
                )


if __name__ == "__main__":
    main()
