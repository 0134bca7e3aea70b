"""The jaxsusp command line: the sweep subcommand, its errors, and SIGKILL-then-resume."""

import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from jaxsusp import cli, load_sweep, sweep

SPEC = """
[axes]
eps2 = {{ geomspace = [1.05, 20.0, {n2}] }}
eps4 = {{ geomspace = [0.02, 20.0, {n4}] }}
[fixed]
eps1 = 0.15
eps3 = {eps3}
[options]
r_range = [0.0, 20.0]
"""


def _spec(tmp_path, name="spec.toml", n2=6, n4=5, eps3=0.2):
    path = tmp_path / name
    path.write_text(SPEC.format(n2=n2, n4=n4, eps3=eps3))
    return path


def _expected(n2, n4, eps3=0.2, chunk_size=None):
    return sweep(
        {"eps2": np.geomspace(1.05, 20.0, n2), "eps4": np.geomspace(0.02, 20.0, n4)},
        {"eps1": 0.15, "eps3": eps3},
        chunk_size=chunk_size,
        progress=False,
    )


def _assert_same(a, b):
    assert a.axes == b.axes
    for name in ("U", "Phi", "gamma"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name


def test_sweep_command_writes_the_grid_and_a_summary(tmp_path, capsys):
    out = tmp_path / "out.npz"
    rc = cli.main(["sweep", str(_spec(tmp_path)), "-o", str(out), "--no-progress"])
    assert rc == 0
    text = capsys.readouterr().out
    for word in ("designs", "30", "designs/s", "non-finite  0", str(out)):
        assert word in text, (word, text)
    _assert_same(load_sweep(out), _expected(6, 5))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.npz", "spec.toml"]


def test_bad_spec_fails_before_any_work_naming_the_key(tmp_path, capsys):
    path = tmp_path / "bad.toml"
    path.write_text(
        "[axes]\neps2 = { geomspace = [1.0, 2.0, 4] }\n[fixed]\neps1 = 0.1\neps3 = 0.2\n"
    )
    rc = cli.main(["sweep", str(path), "-o", str(tmp_path / "out.npz"), "--no-progress"])
    err = capsys.readouterr().err
    assert rc == 2 and "error" in err
    assert "eps4 missing" in err
    path.write_text(
        "[axes]\neps2 = { geomspace = [1.0, 2.0, 4] }\n[fixed]\neps1 = 0.1\neps3 = 0.2\neps4 = 1.0\n"
    )
    assert cli.main(["sweep", str(path), "-o", str(tmp_path / "out.npz")]) == 2
    assert "axes.eps2" in capsys.readouterr().err
    assert not (tmp_path / "out.npz").exists() and not (tmp_path / "out.npz.ckpt").exists()


def test_checkpoint_of_another_spec_is_refused(tmp_path, capsys):
    from checkpoints import interrupted_checkpoint

    from jaxsusp import load_spec

    out = tmp_path / "out.npz"
    spec = load_spec(_spec(tmp_path, "a.toml"))
    interrupted_checkpoint(spec, out, 4)
    b = _spec(tmp_path, "b.toml", eps3=0.3)
    assert cli.main(["sweep", str(b), "-o", str(out), "--no-progress"]) == 2
    assert "--resume" in capsys.readouterr().err
    assert cli.main(["sweep", str(b), "-o", str(out), "--resume", "--no-progress"]) == 2
    assert "different spec" in capsys.readouterr().err
    assert not out.exists()


def test_parser_has_subcommands_and_help(capsys):
    with pytest.raises(SystemExit) as exc:
        cli.main(["--help"])
    assert exc.value.code == 0 and "sweep" in capsys.readouterr().out
    with pytest.raises(SystemExit) as exc:
        cli.main([])
    assert exc.value.code == 2


def test_sigkill_then_resume_equals_an_uninterrupted_run(tmp_path, capsys):
    n2, n4, chunk = 200, 300, 500  # 120 chunks
    spec = _spec(tmp_path, n2=n2, n4=n4)
    out = tmp_path / "out.npz"
    ckpt = tmp_path / "out.npz.ckpt"
    cmd = [sys.executable, "-m", "jaxsusp", "sweep", str(spec), "-o", str(out)]
    proc = subprocess.Popen(
        [*cmd, "--chunk-size", str(chunk), "--no-progress"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )
    try:
        deadline = time.monotonic() + 180
        done = 0
        while done < 3:
            assert proc.poll() is None, proc.stderr.read().decode()
            assert time.monotonic() < deadline, "no chunk checkpointed in time"
            time.sleep(0.005)
            done = len(list(ckpt.glob("chunk_*.npy"))) if ckpt.is_dir() else 0
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == -signal.SIGKILL
    assert not out.exists()
    finished = len(list(ckpt.glob("chunk_*.npy")))
    assert 3 <= finished < 120, finished

    # --resume adopts the checkpoint's chunk size and computes only the missing chunks.
    t0 = time.perf_counter()
    assert cli.main([*cmd[3:], "--resume", "--no-progress"]) == 0
    resume_s = time.perf_counter() - t0
    text = capsys.readouterr().out
    assert f"{finished} resumed from checkpoint" in text, text
    print(f"resume of {120 - finished} chunks: {resume_s:.2f} s")
    assert not ckpt.exists()
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".tmp")]
    _assert_same(load_sweep(out), _expected(n2, n4, chunk_size=chunk))


def test_sweep_help_describes_every_spec_key_and_the_shipped_specs(capsys):
    with pytest.raises(SystemExit) as exc:
        cli.main(["sweep", "--help"])
    text = capsys.readouterr().out
    assert exc.value.code == 0
    keys = ["[axes]", "[fixed]", "[options]", "[car]", "geomspace", "linspace", "values"]
    keys += ["model", "r_range", "tol", "max_periods", "eps1", "eps2", "eps3", "eps4"]
    keys += ["C", "b", "V_20", "amplitude", "frequency", "--scheduler", "--workers", ".zarr"]
    keys += ["ride", "dense_4d", "nonlinear_map", "--resume", "--chunk-size"]
    for key in keys:
        assert key in text, key


def test_spec_runs_by_name(tmp_path, monkeypatch, capsys):
    import jaxsusp.sweeps as sweeps

    seen = {}

    def fake_run_spec(spec, out, **kwargs):
        seen["spec"], seen["out"] = spec, out
        raise ValueError("stop here")

    monkeypatch.setattr(sweeps, "run_spec", fake_run_spec)
    assert cli.main(["sweep", "ride", "-o", str(tmp_path / "ride.npz"), "--no-progress"]) == 2
    assert seen["spec"].shape == (256, 256) and seen["spec"].fixed == {"eps1": 0.15, "eps3": 0.2}
    assert cli.main(["sweep", "no_such_spec", "-o", str(tmp_path / "x.npz")]) == 2
    err = capsys.readouterr().err
    assert "not the name of a shipped spec" in err and "ride" in err


def test_subcommands_are_a_table_and_figures_is_registered(capsys, monkeypatch):
    names = [name for name, _ in cli.COMMANDS]
    assert names[:2] == ["sweep", "figures"]
    with pytest.raises(SystemExit) as exc:
        cli.main(["figures", "--help"])
    assert exc.value.code == 0 and "--out" in capsys.readouterr().out
    with pytest.raises(ValueError, match="already registered"):
        cli.register("sweep", lambda sub: None)

    def add_hello(subparsers):
        p = subparsers.add_parser("hello")
        p.set_defaults(func=lambda args: 7)
        return p

    monkeypatch.setattr(cli, "COMMANDS", [*cli.COMMANDS])
    cli.register("hello", add_hello)
    assert cli.main(["hello"]) == 7


def test_workers_need_a_zarr_output(tmp_path, capsys):
    spec = _spec(tmp_path)
    out = str(tmp_path / "out.npz")
    assert cli.main(["sweep", str(spec), "-o", out, "--workers", "2", "--no-progress"]) == 2
    assert ".zarr" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        cli.main(["sweep", str(spec), "-o", out, "--workers", "2", "--scheduler", "tcp://x:1"])
