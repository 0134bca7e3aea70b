"""No file is overwritten unless asked (issue 27).

Every writer refuses an existing target before any work, names it and says how
to proceed; ``--overwrite`` replaces it only once the new result is complete, so
a run that is refused or interrupted leaves the old bytes as they were.
"""

import hashlib
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from jaxsusp import cli
from jaxsusp.sweeps import load_sweep, run_spec, sweep

SPEC = {
    "axes": {"eps2": {"geomspace": [1.05, 20.0, 6]}, "eps4": {"geomspace": [0.02, 20.0, 5]}},
    "fixed": {"eps1": 0.15, "eps3": 0.2},
}
OTHER = {**SPEC, "fixed": {"eps1": 0.15, "eps3": 0.3}}
TOML = """
[axes]
eps2 = {{ geomspace = [1.05, 20.0, {n2}] }}
eps4 = {{ geomspace = [0.02, 20.0, {n4}] }}
[fixed]
eps1 = 0.15
eps3 = 0.2
"""


def _toml(tmp_path, n2=6, n4=5):
    path = tmp_path / f"spec_{n2}x{n4}.toml"
    path.write_text(TOML.format(n2=n2, n4=n4))
    return path


def _tree(path: Path) -> dict[str, str]:
    """Every file under ``path`` (or ``path`` itself) -> SHA-256 of its bytes."""
    files = [path] if path.is_file() else sorted(p for p in path.rglob("*") if p.is_file())
    return {
        str(p.relative_to(path.parent)): hashlib.sha256(p.read_bytes()).hexdigest() for p in files
    }


def _existing(tmp_path, kind: str, name="out.npz") -> Path:
    """A pre-existing file of some content at ``tmp_path / name``."""
    out = tmp_path / name
    if kind == "other spec":
        run_spec(OTHER, out, progress=False)
    elif kind == "same spec":
        run_spec(SPEC, out, progress=False)
    elif kind == "hello":
        out.write_text("hello")
    else:
        out.write_bytes(bytes(range(256)) * 4)
    return out


@pytest.mark.parametrize("kind", ["other spec", "same spec", "hello", "binary"])
def test_an_existing_npz_is_refused_and_kept_byte_for_byte(tmp_path, kind, capsys):
    out = _existing(tmp_path, kind)
    before = _tree(out)
    with pytest.raises(ValueError, match="--overwrite") as err:
        run_spec(SPEC, out, progress=False)
    assert str(out) in str(err.value) and "nothing was written" in str(err.value)
    if kind == "same spec":
        assert "--resume" in str(err.value)
    spec = _toml(tmp_path)
    assert cli.main(["sweep", str(spec), "-o", str(out), "--no-progress"]) == 2
    message = capsys.readouterr().err
    assert str(out) in message and "--overwrite" in message
    if kind != "same spec":  # --resume may keep only this spec's own result
        assert cli.main(["sweep", str(spec), "-o", str(out), "--resume", "--no-progress"]) == 2
    assert _tree(out) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["out.npz", spec.name])
    # Asked, it is replaced by this spec's result.
    assert cli.main(["sweep", str(spec), "-o", str(out), "--overwrite", "--no-progress"]) == 0
    ref = sweep(SPEC["axes"], SPEC["fixed"], progress=False)
    assert np.array_equal(load_sweep(out).U, ref.U)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["out.npz", spec.name])


@pytest.mark.parametrize("kind", ["other spec", "hello"])
def test_an_existing_zarr_store_or_file_is_refused_and_kept(tmp_path, kind, capsys):
    out = tmp_path / "out.zarr"
    if kind == "other spec":
        run_spec(OTHER, out, progress=False)
    else:
        out.write_text("hello")
    before = _tree(out)
    with pytest.raises(ValueError, match=str(out)):
        run_spec(SPEC, out, progress=False)
    assert cli.main(["sweep", str(_toml(tmp_path)), "-o", str(out), "--no-progress"]) == 2
    assert str(out) in capsys.readouterr().err
    assert _tree(out) == before
    if kind == "other spec":
        run = run_spec(SPEC, out, progress=False, overwrite=True)
        ref = sweep(SPEC["axes"], SPEC["fixed"], progress=False)
        assert np.array_equal(load_sweep(out).U, ref.U) and run.path == out
        assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["out.zarr", "spec_6x5.toml"])


def test_a_result_is_saved_only_where_asked(tmp_path):
    r = sweep(SPEC["axes"], SPEC["fixed"], progress=False)
    path = tmp_path / "r.npz"
    path.write_text("hello")
    with pytest.raises(ValueError, match="overwrite=True"):
        r.save(path)
    assert path.read_text() == "hello"
    r.save(path, overwrite=True)
    assert np.array_equal(load_sweep(path).U, r.U)
    with pytest.raises(ValueError, match=r"\.npz"):
        r.save(tmp_path / "r.csv")
    assert not (tmp_path / "r.csv").exists()


@pytest.mark.parametrize("name", ["out.csv", "out", "out.NPZ", "out.zarr.bak"])
def test_an_output_suffix_not_of_a_format_is_refused_with_the_accepted_ones(tmp_path, name, capsys):
    out = tmp_path / name
    with pytest.raises(ValueError, match=r"accepted: \.npz .*\.zarr"):
        run_spec(SPEC, out, progress=False)
    spec = _toml(tmp_path)
    assert cli.main(["sweep", str(spec), "-o", str(out), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert ".npz" in err and ".zarr" in err and name in err
    assert sorted(p.name for p in tmp_path.iterdir()) == [spec.name]


def _interrupt_after(monkeypatch, module, name, calls=1):
    """Make ``module.name`` raise KeyboardInterrupt once it has run ``calls`` times."""
    real = getattr(module, name)
    count = [0]

    def wrapper(*args, **kwargs):
        if count[0] >= calls:
            raise KeyboardInterrupt
        count[0] += 1
        return real(*args, **kwargs)

    monkeypatch.setattr(module, name, wrapper)


@pytest.mark.parametrize("suffix", [".npz", ".zarr"])
@pytest.mark.parametrize("kind", ["other spec", "binary"])
def test_an_interrupted_overwrite_keeps_the_old_bytes_and_resumes(
    tmp_path, monkeypatch, suffix, kind
):
    from jaxsusp.sweeps import _distributed, runner

    if suffix == ".zarr" and kind == "binary":
        out = tmp_path / "out.zarr"
        run_spec(OTHER, out, progress=False, chunk_size=4)
        (out / "notes.bin").write_bytes(bytes(range(256)))  # a file of the user's inside it
    else:
        out = _existing(tmp_path, kind, "out" + suffix)
    before = _tree(out)
    module, name = (runner, "write_chunk") if suffix == ".npz" else (_distributed, "write_block")
    with monkeypatch.context() as m:
        _interrupt_after(m, module, name, calls=2)
        with pytest.raises(KeyboardInterrupt):
            run_spec(SPEC, out, chunk_size=4, progress=False, overwrite=True)
    assert _tree(out) == before
    # Only --overwrite with --resume continues the run beside it; it then replaces out.
    with pytest.raises(ValueError, match="--resume --overwrite"):
        run_spec(SPEC, out, chunk_size=4, progress=False)
    assert _tree(out) == before
    run = run_spec(SPEC, out, chunk_size=4, progress=False, overwrite=True, resume=True)
    assert run.resumed_chunks == 2 and run.path == out
    ref = sweep(SPEC["axes"], SPEC["fixed"], progress=False)
    assert np.array_equal(load_sweep(out).U, ref.U)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out" + suffix]


def test_sigint_during_an_overwrite_leaves_the_old_file_byte_identical(tmp_path):
    out = _existing(tmp_path, "hello")
    before = _tree(out)
    spec = _toml(tmp_path, n2=200, n4=300)
    ckpt = tmp_path / "out.npz.ckpt"
    cmd = [sys.executable, "-m", "jaxsusp", "sweep", str(spec), "-o", str(out), "--overwrite"]
    proc = subprocess.Popen(
        [*cmd, "--chunk-size", "500", "--no-progress"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        env={**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1])},
    )
    try:
        deadline = time.monotonic() + 180
        while not (ckpt.is_dir() and len(list(ckpt.glob("chunk_*.npy"))) >= 2):
            assert proc.poll() is None, proc.stderr.read().decode()
            assert time.monotonic() < deadline, "no chunk checkpointed in time"
            time.sleep(0.005)
        os.kill(proc.pid, signal.SIGINT)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 130, err.decode()
    assert "--resume --overwrite" in err.decode()
    assert _tree(out) == before


def test_figures_refuse_existing_files_and_an_interrupted_overwrite_changes_none(
    tmp_path, monkeypatch, capsys
):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from jaxsusp.views.figures import make as make_mod

    class Fig:
        def __init__(self, name, fail=False):
            self.name, self.what, self.fail = name, "a test figure", fail

        def draw(self, studies):
            if self.fail:
                raise KeyboardInterrupt
            fig, ax = plt.subplots()
            ax.plot([0, 1], [0, 1])
            return fig

    monkeypatch.setattr(make_mod, "FIGURES", [Fig("fig01_a.png"), Fig("fig02_b.png")])
    (tmp_path / "fig02_b.png").write_text("hello")
    (tmp_path / "mine.txt").write_text("not a figure")
    before = _tree(tmp_path)
    with pytest.raises(ValueError, match="fig02_b.png") as err:
        make_mod.make_figures(tmp_path, progress=False)
    assert "--overwrite" in str(err.value)
    assert _tree(tmp_path) == before
    monkeypatch.setattr(make_mod, "FIGURES", [Fig("fig01_a.png"), Fig("fig02_b.png", fail=True)])
    with pytest.raises(KeyboardInterrupt):
        make_mod.make_figures(tmp_path, progress=False, overwrite=True)
    assert _tree(tmp_path) == before and sorted(os.listdir(tmp_path)) == ["fig02_b.png", "mine.txt"]
    monkeypatch.setattr(make_mod, "FIGURES", [Fig("fig01_a.png"), Fig("fig02_b.png")])
    paths = make_mod.make_figures(tmp_path, progress=False, overwrite=True)
    assert [p.name for p in paths] == ["fig01_a.png", "fig02_b.png", "index.md"]
    assert (tmp_path / "fig02_b.png").read_bytes()[:4] == b"\x89PNG"
    assert (tmp_path / "mine.txt").read_text() == "not a figure"
    plt.close("all")
