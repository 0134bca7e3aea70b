"""The first-call notice (jaxsusp._cache.first_call_notice) and the public functions it wraps.

A first call that runs past the threshold prints one line to stderr while it runs; a
fast first call prints nothing, and no later call prints anything. The wrapped public
functions keep their identity across re-exports, their signature and docstring, and
work under the user's jax.jit, jax.vmap and jax.grad (checked against eager calls and
a central finite difference).
"""

import inspect
import os
import subprocess
import sys
import time
import uuid

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxsusp
import jaxsusp.nonlinear
import jaxsusp.optimise
from jaxsusp._cache import first_call_notice

NOTICE = "is compiling its programs"

PUBLIC = [
    (jaxsusp.optimise, "minima_line"),
    (jaxsusp.optimise, "pareto_front"),
    (jaxsusp.optimise, "alternatives"),
    (jaxsusp.optimise, "ride_handling_optimum"),
    (jaxsusp.optimise, "optimum_locus"),
    (jaxsusp.optimise, "conventional_optimum"),
    (jaxsusp, "rms"),
    (jaxsusp, "squared_integrals"),
    (jaxsusp.nonlinear, "frequency_response"),
    (jaxsusp.optimise, "comfort_optimum"),
]


def _unique():
    return f"f_{uuid.uuid4().hex}"


def _compile():
    """Compile a new XLA program (a constant never seen before: a persistent-cache miss)."""
    c = float(uuid.uuid4().int % 10**9) + 0.5
    with jax.ensure_compile_time_eval():  # concrete even inside the user's jit or vmap
        jax.jit(lambda x: x * c + 1.0)(jnp.float64(2.0)).block_until_ready()


def _notices(text, name):
    return sum(1 for line in text.splitlines() if line.startswith(f"jaxsusp: {name} {NOTICE}"))


def test_slow_first_call_notices_once(capfd, monkeypatch):
    monkeypatch.delenv("JAXSUSP_FIRST_CALL_NOTICE_S", raising=False)
    name = _unique()

    @first_call_notice(name, after_s=0.05)
    def slow(x):
        _compile()
        time.sleep(0.5)
        return 2 * x

    assert slow(3) == 6
    err = capfd.readouterr().err
    assert _notices(err, name) == 1, err
    for _ in range(2):  # later calls, as slow, never print
        assert slow(4) == 8
    time.sleep(0.2)
    assert NOTICE not in capfd.readouterr().err


def test_fast_first_call_prints_nothing(capfd, monkeypatch):
    monkeypatch.delenv("JAXSUSP_FIRST_CALL_NOTICE_S", raising=False)
    name = _unique()

    @first_call_notice(name, after_s=0.3)
    def fast(x):
        return x + 1

    @first_call_notice(_unique(), after_s=0.3)
    def slow_later(x, wait):
        time.sleep(wait)
        return x

    assert fast(1) == 2
    assert slow_later(1, 0.0) == 1  # fast first call ...
    assert slow_later(1, 0.6) == 1  # ... so a slow second one stays quiet
    time.sleep(0.5)  # past the threshold: the first call's timer was cancelled
    assert NOTICE not in capfd.readouterr().err


def test_a_slow_first_call_that_only_loads_from_the_cache_is_silent(capfd, monkeypatch):
    """With the persistent cache on (conftest), a first call that compiles nothing (its
    programs load from the cache, or it is slow for other reasons) says nothing; the same
    call after a cache miss does."""
    monkeypatch.delenv("JAXSUSP_FIRST_CALL_NOTICE_S", raising=False)
    assert jax.config.jax_compilation_cache_dir
    jitted = jax.jit(lambda x: x * 3.0 - 1.0)
    jitted(jnp.float64(1.0))  # compiled (or loaded) before the decorated call
    quiet_name, loud_name = _unique(), _unique()
    quiet = first_call_notice(quiet_name, after_s=0.05)(
        lambda: (float(jitted(jnp.float64(2.0))), time.sleep(0.4))
    )
    quiet()
    assert NOTICE not in capfd.readouterr().err
    loud = first_call_notice(loud_name, after_s=0.05)(
        lambda: (time.sleep(0.2), _compile(), time.sleep(0.3))
    )
    loud()  # the miss comes after the threshold: the notice follows it
    assert _notices(capfd.readouterr().err, loud_name) == 1


def test_environment_threshold_and_silence(capfd, monkeypatch):
    monkeypatch.setenv("JAXSUSP_FIRST_CALL_NOTICE_S", "inf")
    quiet = first_call_notice(_unique(), after_s=0.01)(lambda: time.sleep(0.2))
    quiet()
    assert NOTICE not in capfd.readouterr().err
    monkeypatch.setenv("JAXSUSP_FIRST_CALL_NOTICE_S", "0.01")
    name = _unique()
    loud = first_call_notice(name, after_s=100.0)(lambda: (_compile(), time.sleep(0.3)))
    loud()
    assert _notices(capfd.readouterr().err, name) == 1


def test_nested_and_traced_calls(capfd, monkeypatch):
    monkeypatch.delenv("JAXSUSP_FIRST_CALL_NOTICE_S", raising=False)
    inner_name, outer_name = _unique(), _unique()

    @first_call_notice(inner_name, after_s=0.05)
    def inner(x):
        _compile()
        time.sleep(0.3)
        return x * 2.0

    @first_call_notice(outer_name, after_s=0.05)
    def outer(x):
        return inner(x) + 1.0

    # A traced call (the user's jit) passes through and is not the first call.
    assert float(jax.jit(inner)(jnp.float64(1.0))) == 2.0
    assert NOTICE not in capfd.readouterr().err
    traced_name = _unique()
    traced = first_call_notice(traced_name, after_s=0.05)(
        lambda x: (_compile(), time.sleep(0.3), x)[2]
    )
    assert float(jax.vmap(traced)(jnp.ones(2))[0]) == 1.0
    assert NOTICE not in capfd.readouterr().err
    assert traced(1.0) == 1.0  # the first eager call still gets its notice
    assert _notices(capfd.readouterr().err, traced_name) == 1
    assert outer(1.0) == 3.0  # inner runs inside outer's first call: one notice only
    err = capfd.readouterr().err
    assert _notices(err, outer_name) == 1 and _notices(err, inner_name) == 0, err
    assert inner(1.0) == 2.0  # inner's programs came with outer's first call
    assert NOTICE not in capfd.readouterr().err


@pytest.mark.parametrize("module, name", PUBLIC)
def test_public_functions_are_wrapped_transparently(module, name):
    fn = getattr(module, name)
    plain = fn.__wrapped__  # set by functools.wraps
    assert fn.__name__ == name and fn.__doc__ == plain.__doc__ and fn.__doc__
    assert inspect.signature(fn) == inspect.signature(plain)
    assert fn.__module__ == plain.__module__ and fn.__module__.startswith("jaxsusp.")
    assert getattr(sys.modules[fn.__module__], name) is fn
    for pkg in (jaxsusp, jaxsusp.criteria, jaxsusp.optimise):
        if hasattr(pkg, name):
            assert getattr(pkg, name) is fn


def test_rms_under_jit_vmap_grad():
    e4 = np.array([0.3, 1.8, 6.0])
    eager = [jaxsusp.rms(jaxsusp.Design(0.15, 5.18, 0.2, float(v))) for v in e4]
    u_eager = np.array([float(c.U) for c in eager])

    def u_of(v):
        return jaxsusp.rms(jaxsusp.Design(0.15, 5.18, 0.2, v)).U

    u_jit = np.array([float(jax.jit(u_of)(jnp.float64(v))) for v in e4])
    u_vmap = np.asarray(jax.vmap(u_of)(jnp.asarray(e4)))
    np.testing.assert_allclose(u_jit, u_eager, rtol=1e-13)
    np.testing.assert_allclose(u_vmap, u_eager, rtol=1e-13)
    g = np.asarray(jax.vmap(jax.grad(u_of))(jnp.asarray(e4)))
    h = 1e-5 * e4
    up = np.array([float(u_of(v)) for v in e4 + h])
    dn = np.array([float(u_of(v)) for v in e4 - h])
    np.testing.assert_allclose(g, (up - dn) / (2 * h), rtol=1e-6)
    i = jax.jit(jaxsusp.squared_integrals)(jaxsusp.Design(0.15, 5.18, 0.2, 1.8))
    np.testing.assert_allclose(float(i.u2) / 20.0, float(eager[1].U) ** 2, rtol=1e-12)


CHILD = """
import sys
import jaxsusp
d = jaxsusp.Design(0.15, 5.18, 0.2, 1.8)
print(float(jaxsusp.rms(d).U))
print(float(jaxsusp.rms(jaxsusp.Design(0.15, [5.0, 6.0, 7.0], 0.2, 1.8)).U[0]))  # recompiles
print(float(jaxsusp.rms(d).U))
"""


def test_fresh_process_rms():
    # A fresh process with no compilation cache: the first rms call compiles (far more
    # than 10 ms); the second shape compiles again but says nothing, nor does the third.
    env = {k: v for k, v in os.environ.items() if "COMPILATION_CACHE" not in k}
    env["JAXSUSP_FIRST_CALL_NOTICE_S"] = "0.01"
    res = subprocess.run(
        [sys.executable, "-c", CHILD], env=env, capture_output=True, text=True, timeout=300
    )
    assert res.returncode == 0, res.stderr
    assert _notices(res.stderr, "rms") == 1, res.stderr
    assert res.stderr.count(NOTICE) == 1
    u = [float(x) for x in res.stdout.split()]
    assert abs(u[0] - 2.384622) < 1e-6 and u[0] == u[2]  # the rms doctest's value
