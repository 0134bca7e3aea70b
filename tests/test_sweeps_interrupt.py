"""Interrupts are clean (issue 27): Ctrl-C or SIGTERM prints one line, stops everything, resumes.

The command line is run in its own session and the signal goes to the whole
process group, as a terminal's Ctrl-C does (Dask's worker processes get it too).
Its stderr must be exactly one line naming what was saved and the command that
resumes; no process of the session may be left running; and ``--resume`` must
finish the store with the bits of an uninterrupted run.
"""

import os
import shlex
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from jaxsusp import cli
from jaxsusp.sweeps import load_sweep, sweep

N2, N4, CHUNK = 200, 300, 500
TOML = f"""
[axes]
eps2 = {{ geomspace = [1.05, 20.0, {N2}] }}
eps4 = {{ geomspace = [0.02, 20.0, {N4}] }}
[fixed]
eps1 = 0.15
eps3 = 0.2
"""
ROOT = Path(__file__).resolve().parents[1]
# jaxsusp's own warning about jaxlib 0.12.1 is printed at every import on that jaxlib; it is
# not what this test is about (the quiet-by-default tests own it).
QUIET = "ignore:jaxlib 0.12.1 can deadlock:RuntimeWarning"


@pytest.fixture(scope="module")
def expected():
    return sweep(
        {"eps2": np.geomspace(1.05, 20.0, N2), "eps4": np.geomspace(0.02, 20.0, N4)},
        {"eps1": 0.15, "eps3": 0.2},
        chunk_size=CHUNK,  # the same chunks (the root finder's fallback batch is per chunk)
        progress=False,
    )


def _saved(out: Path) -> int:
    if out.suffix == ".zarr":
        done = out / ".jaxsusp" / "done"
        return sum(p.name.isdigit() for p in done.iterdir()) if done.is_dir() else 0
    ckpt = out.with_name(out.name + ".ckpt")
    return len(list(ckpt.glob("chunk_*.npy"))) if ckpt.is_dir() else 0


def _alive(session: int) -> list[str]:
    """Processes of the session ``session`` that are still running (zombies excepted)."""
    ps = subprocess.run(["ps", "-e", "-o", "pid=,sid=,stat=,args="], capture_output=True, text=True)
    rows = [line.split(None, 3) for line in ps.stdout.splitlines()]
    return [" ".join(r) for r in rows if len(r) >= 3 and r[1] == str(session) and "Z" not in r[2]]


def _interrupt(tmp_path, out: Path, sig, extra=()) -> tuple[str, list[str]]:
    spec = tmp_path / "spec.toml"
    spec.write_text(TOML)
    cmd = [sys.executable, "-m", "jaxsusp", "sweep", str(spec), "-o", str(out)]
    cmd += ["--chunk-size", str(CHUNK), "--no-progress", *extra]
    env = {**os.environ, "PYTHONPATH": str(ROOT), "PYTHONWARNINGS": QUIET}
    proc = subprocess.Popen(
        cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True, env=env
    )
    try:
        deadline = time.monotonic() + 400
        while _saved(out) < 2:
            assert proc.poll() is None, proc.communicate()
            assert time.monotonic() < deadline, "no chunk saved in time"
            time.sleep(0.01)
        os.killpg(proc.pid, sig)
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    time.sleep(0.5)
    left = _alive(proc.pid)
    assert proc.returncode == 130, err.decode()
    return err.decode(), left


def _check(err: str, left, out: Path, sig, expected, extra=()):
    lines = err.splitlines()
    assert len(lines) == 1, err
    (line,) = lines
    name = signal.Signals(sig).name
    assert line.startswith(f"jaxsusp sweep: interrupted ({name}): "), line
    assert "chunks are saved in" in line and "Traceback" not in err
    assert not left, left
    saved = int(line.split("): ")[1].split()[0])
    assert 2 <= saved <= _saved(out), (line, _saved(out))
    resume = shlex.split(line.split("resume with: ")[1])
    assert resume[:2] == ["jaxsusp", "sweep"] and "--resume" in resume and str(out) in resume
    assert tuple(extra) == tuple(resume[len(resume) - len(extra) :])
    # The command it names finishes the run (in-process here), with the uninterrupted bits.
    assert cli.main([*resume[1:], "--no-progress"]) == 0
    got = load_sweep(out)
    for f in ("U", "Phi", "gamma"):
        assert np.array_equal(getattr(got, f), getattr(expected, f)), f


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
@pytest.mark.parametrize("suffix", [".npz", ".zarr"])
def test_an_in_process_run_stops_with_one_line_and_resumes(tmp_path, expected, sig, suffix):
    out = tmp_path / f"out{suffix}"
    err, left = _interrupt(tmp_path, out, sig)
    _check(err, left, out, sig, expected)


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_a_run_on_two_dask_workers_stops_with_one_line_and_resumes(tmp_path, expected, sig):
    out = tmp_path / "out.zarr"
    err, left = _interrupt(tmp_path, out, sig, ("--workers", "2"))
    _check(err, left, out, sig, expected, ("--workers", "2"))
