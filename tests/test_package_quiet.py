"""Quiet by default (issue 27): no C++/XLA log line, and a compile notice only when compiling.

A script that imports jax before jaxsusp (so that XLA's logging starts before jaxsusp
can set ``TF_CPP_MIN_LOG_LEVEL``) enables the compilation cache in a fresh folder and
runs the criteria and a sweep to a file (and, in the slow test, a nonlinear response),
twice. The notices'
threshold is 0 s, so every first call that compiles says so: the cold run must, the
warm one, whose programs all load from the cache, must not. On a jax that caches
every program (>= 0.11) the warm run's stderr is empty; on older ones (host-callback
programs are not cached) it still holds no C++ log line.
"""

import os
import re
import subprocess
import sys
from pathlib import Path

import jax
import pytest

SCRIPT = """
import sys
import jax
import jaxsusp
from jaxsusp.nonlinear import Orifice, frequency_response
from jaxsusp.sweeps import run_spec

jaxsusp.enable_compilation_cache(sys.argv[1])
print(float(jaxsusp.rms(jaxsusp.Design(0.15, 3.0, 0.2, 1.0)).U))
if sys.argv[3] == "nonlinear":
    fr = frequency_response(jaxsusp.QuarterCar(), Orifice(5e-9, 0.3), 0.01, 2.0, tol=1e-3,
                            max_periods=12)
    print(float(fr.z_s))
spec = {"axes": {"eps4": [0.5, 1.0, 2.0]}, "fixed": {"eps1": 0.15, "eps2": 3.0, "eps3": 0.2}}
print(run_spec(spec, sys.argv[2], overwrite=True).result.U.shape)
"""
ROOT = Path(__file__).resolve().parents[1]
CPP_LOG = re.compile(r"^[IWEF]\d{4} \d\d:\d\d:\d\d\.\d+\s+\d+ \S+:\d+\]", re.M)
# jaxsusp's import warning for a deadlocking jaxlib is about the install, not log noise;
# it is filtered so that the test does not depend on which jaxlib this stack has.
QUIET = "ignore:jaxlib 0.12.1 can deadlock:RuntimeWarning"


def _run(tmp_path, env, parts):
    res = subprocess.run(
        [sys.executable, "-c", SCRIPT, str(tmp_path / "cache"), str(tmp_path / "s.npz"), parts],
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert res.returncode == 0, res.stderr
    return res.stdout, res.stderr


@pytest.mark.parametrize(
    "parts",
    ["linear", pytest.param("nonlinear", marks=pytest.mark.slow)],  # slow: its periodic programs
)
def test_a_script_run_twice_with_the_cache_is_quiet_the_second_time(tmp_path, parts):
    env = {k: v for k, v in os.environ.items() if not k.startswith(("JAX_", "TF_CPP"))}
    env.update(PYTHONPATH=str(ROOT), JAXSUSP_FIRST_CALL_NOTICE_S="0", PYTHONWARNINGS=QUIET)
    out1, err1 = _run(tmp_path, env, parts)
    assert "rms is compiling its programs" in err1, err1  # the notices work: cold run
    assert not CPP_LOG.search(err1), err1
    # jax sets TF_CPP_MIN_LOG_LEVEL=1 in a parent that imported it; children inherit it.
    out2, err2 = _run(tmp_path, {**env, "TF_CPP_MIN_LOG_LEVEL": "1"}, parts)
    assert out2 == out1
    assert not CPP_LOG.search(err2), err2
    assert "rms is compiling" not in err2 and "sweep" not in err2, err2
    major_minor = tuple(int(p) for p in jax.__version__.split(".")[:2])
    if major_minor >= (0, 11):
        assert err2 == "", err2


def test_the_cpp_log_pattern_matches_xla_lines():
    line = (
        "W1224 09:27:37.889707   11219 pjrt_executable.cc:642] Assume version compatibility. "
        "PjRt-IFRT does not track XLA executable versions."
    )
    assert CPP_LOG.search("before\n" + line + "\n")
    assert not CPP_LOG.search("jaxsusp: rms is compiling its programs")
