"""Regression tests for the CPU thread-pool deadlock (issue 11).

jaxlib 0.10.0 to 0.11.1 run batched LAPACK kernels (LU in ``jnp.linalg.solve``,
``eig``) with ``ParallelBatchMap`` on XLA's intra-op pool and block the pool thread
that called it until its share of the batch is done. When the thunk executor runs two
such kernels at once they take every pool thread and wait forever. jaxsusp's
dependency specification excludes those releases (0.9.2 for Python 3.11, >= 0.11.2
for Python >= 3.12). Each check runs in fresh subprocesses with a timeout and a faulthandler
watchdog, so that a hang fails in bounded time and leaves every thread's stack.
"""

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

pytestmark = pytest.mark.alone  # each test's work runs in subprocesses of its own

_WATCHDOG = """
import faulthandler, sys
faulthandler.dump_traceback_later({budget}, exit=True, file=sys.stderr)
"""

# The smallest program that wedged jaxlib 0.10.2 here: two independent batched solves.
_MINIMAL = """
import jax, jax.numpy as jnp
jax.config.update("jax_enable_x64", True)

@jax.jit
def f(a, b, c, d):
    return jnp.linalg.solve(a, b).sum() + jnp.linalg.solve(c, d).sum()

k = jax.random.split(jax.random.PRNGKey(0), 4)
eye = 10.0 * jnp.eye(25)
a = jax.random.normal(k[0], (256, 25, 25)) + eye
c = jax.random.normal(k[1], (256, 25, 25)) + eye
b = jax.random.normal(k[2], (256, 25, 1))
d = jax.random.normal(k[3], (256, 25, 1))
for i in range(600):
    float(f(a, b, c, d + i))
print("DONE")
"""

# A new user's first study, as reported: it hung in 9 of 11 processes on jaxlib 0.10.2.
_STUDY = """
import numpy as np
import jaxsusp
from jaxsusp import criteria, nonlinear, optimise

car = jaxsusp.QuarterCar.paper_table1()
for eps2 in (1.5, 2.0, 2.5):
    hw = jaxsusp.size_hardware(car, eps2, 0.3478)
    c = car.with_reservoir(hw.V_20)
    fr = nonlinear.frequency_response(
        c, nonlinear.Orifice(hw.C), np.array([[1e-3], [5e-3]]), np.linspace(0.5, 8.0, 8)
    )
    rr = criteria.road_response(c.design(hw.R_F), c, "C", 25.0)
    co = optimise.comfort_optimum(c, "C", 25.0)
    assert np.all(np.isfinite(np.asarray(fr.z_s))), fr.z_s
    assert np.isfinite(float(rr.acc_wk_rms)) and np.isfinite(float(co.eps4))
print("DONE")
"""


def _run_concurrently(body: str, n: int, budget: float):
    """Start n fresh interpreters at once; each must print DONE within `budget` seconds."""
    code = textwrap.dedent(_WATCHDOG.format(budget=budget)) + textwrap.dedent(body)
    env = {k: v for k, v in os.environ.items() if k != "XLA_FLAGS"}
    procs = [
        subprocess.Popen(
            [sys.executable, "-c", code],
            cwd=ROOT,
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        for _ in range(n)
    ]
    for p in procs:
        try:
            out, err = p.communicate(timeout=budget + 30)
        except subprocess.TimeoutExpired:
            p.kill()
            out, err = p.communicate()
        assert p.returncode == 0 and "DONE" in out, (
            f"subprocess hung or failed (rc={p.returncode}); stacks and stderr:\n{err[-6000:]}"
        )


def test_two_batched_solves_do_not_deadlock():
    _run_concurrently(_MINIMAL, n=3, budget=120)


def test_new_users_study_loop_finishes():
    # The first process compiles the study's programs into the shared on-disk cache;
    # the next two run the same executables at the same time. The deadlock is in the
    # execution of the LAPACK kernels, not in compilation, so three processes still
    # run the loop; only two of them no longer compile it again.
    _run_concurrently(_STUDY, n=1, budget=420)
    _run_concurrently(_STUDY, n=2, budget=420)


def test_no_xla_flag_is_set_by_the_test_suite():
    assert "multi_thread_eigen" not in os.environ.get("XLA_FLAGS", "")
