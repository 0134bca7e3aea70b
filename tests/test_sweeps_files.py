"""Sweep files and checkpoints: what is refused, and how (issue 11's contracts).

Each refusal happens before any work, says what the file is not, and never
advises unpickling.
"""

import json
import os
import zipfile
from pathlib import Path

import numpy as np
import pytest
from checkpoints import interrupted_checkpoint

from jaxsusp import cli
from jaxsusp.sweeps import load_sweep, parse_spec, run_spec, sweep

SPEC = {
    "axes": {"eps2": {"geomspace": [1.05, 20.0, 7]}, "eps4": {"linspace": [0.02, 20.0, 5]}},
    "fixed": {"eps1": 0.15, "eps3": 0.2},
    "options": {"r_range": [0.0, 20.0]},
}


def _spec(**change):
    data = json.loads(json.dumps(SPEC))
    for key, value in change.items():
        section, name = key.split("__")
        data[section][name] = value
    return parse_spec(data)


def _checkpoint(tmp_path, spec, chunk_size=9):
    ckpt = interrupted_checkpoint(spec, tmp_path / "out.npz", chunk_size)
    np.save(ckpt / "chunk_00000000.npy", np.zeros((3, chunk_size)))
    return ckpt


# --- the digest covers axis values and r_range ---------------------------------------------------

SAME_SHAPE_OTHER_VALUES = [
    ("geomspace start", {"axes__eps2": {"geomspace": [1.1, 20.0, 7]}}),
    ("linspace stop", {"axes__eps4": {"linspace": [0.02, 19.0, 5]}}),
    ("values instead", {"axes__eps4": {"values": [0.02, 1.0, 2.0, 3.0, 20.0]}}),
    ("r_range", {"options__r_range": [0.0, 10.0]}),
    ("r_range start", {"options__r_range": [0.5, 20.0]}),
    ("fixed value", {"fixed__eps1": 0.16}),
]


@pytest.mark.parametrize(
    "change", [c[1] for c in SAME_SHAPE_OTHER_VALUES], ids=[c[0] for c in SAME_SHAPE_OTHER_VALUES]
)
def test_resume_with_same_shape_but_other_values_is_refused(tmp_path, change):
    base, other = _spec(), _spec(**change)
    assert other.shape == base.shape and other.digest != base.digest
    ckpt = _checkpoint(tmp_path, base)
    with pytest.raises(ValueError, match="different spec"):
        run_spec(other, tmp_path / "out.npz", resume=True, progress=False)
    assert (ckpt / "chunk_00000000.npy").exists() and not (tmp_path / "out.npz").exists()


def test_digest_is_of_the_values_not_of_the_text():
    a = _spec()
    b = _spec(axes__eps2={"values": np.geomspace(1.05, 20.0, 7).tolist()})
    assert a.digest == b.digest


# --- output paths are checked before any work ----------------------------------------------------


def _no_work(tmp_path):
    left = sorted(p.name for p in tmp_path.iterdir())
    assert not [n for n in left if n.endswith((".ckpt", ".tmp", ".probe"))], left


def test_output_that_is_a_directory_is_refused_before_any_work(tmp_path, capsys, monkeypatch):
    import jaxsusp.sweeps.runner as runner

    def no_work(*args, **kwargs):
        raise AssertionError("work started")

    monkeypatch.setattr(runner, "evaluate", no_work)
    (tmp_path / "out.npz").mkdir()
    with pytest.raises(ValueError, match="is an existing directory"):
        run_spec(SPEC, tmp_path / "out.npz", progress=False)
    assert cli.main(["sweep", "ride", "-o", str(tmp_path / "out.npz"), "--no-progress"]) == 2
    assert "existing directory" in capsys.readouterr().err
    _no_work(tmp_path)


def test_output_in_a_missing_directory_is_refused(tmp_path, capsys):
    out = tmp_path / "missing" / "out.npz"
    with pytest.raises(ValueError, match="does not exist"):
        run_spec(SPEC, out, progress=False)
    assert cli.main(["sweep", "ride", "-o", str(out), "--no-progress"]) == 2
    assert "output directory" in capsys.readouterr().err and not out.parent.exists()


def test_output_in_a_read_only_directory_is_refused(tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    try:
        probe = ro / "probe"
        try:
            probe.write_bytes(b"")  # root ignores permission bits
            probe.unlink()
            pytest.skip("running as a user that can write into a read-only directory")
        except OSError:
            pass
        with pytest.raises(ValueError, match="not writable"):
            run_spec(SPEC, ro / "out.npz", progress=False)
    finally:
        ro.chmod(0o700)


def test_output_on_a_read_only_file_system_is_refused():
    if not Path("/sys").is_dir() or os.access("/sys", os.W_OK) and os.geteuid() != 0:
        pytest.skip("no read-only /sys here")
    with pytest.raises(ValueError, match="not writable|does not exist"):
        run_spec(SPEC, "/sys/jaxsusp-out.npz", progress=False)


def test_zarr_output_that_is_a_file_is_refused(tmp_path):
    (tmp_path / "out.zarr").write_text("x")
    with pytest.raises(ValueError, match="existing file"):
        run_spec(SPEC, tmp_path / "out.zarr", progress=False)


# --- files that are not jaxsusp sweeps ------------------------------------------------------------


def _foreign_files(tmp_path):
    good = sweep(SPEC["axes"], SPEC["fixed"], progress=False).save(tmp_path / "good.npz")
    text = tmp_path / "text.npz"
    text.write_text("U, Phi, gamma\n1, 2, 3\n")
    truncated = tmp_path / "truncated.npz"
    truncated.write_bytes(good.read_bytes()[: good.stat().st_size // 2])
    foreign = tmp_path / "foreign.npz"
    np.savez(foreign, x=np.arange(3.0))
    pickled = tmp_path / "objects.npz"
    np.savez(pickled, axes=np.array([{"a": 1}], dtype=object), metadata=np.array("{}"))
    bad_json = tmp_path / "bad_json.npz"
    np.savez(bad_json, axes=np.array(["eps2"]), metadata=np.array("{not json"))
    shapes = tmp_path / "shapes.npz"
    with np.load(good) as data:
        arrays = dict(data)
    arrays["U"] = arrays["U"][:2]
    np.savez(shapes, **arrays)
    empty = tmp_path / "empty.npz"
    empty.write_bytes(b"")
    zipped = tmp_path / "zipped.npz"
    with zipfile.ZipFile(zipped, "w") as z:
        z.writestr("U.npy", b"not an array")
        z.writestr("axes.npy", b"garbage")
        z.writestr("metadata.npy", b"garbage")
    return [text, truncated, foreign, pickled, bad_json, shapes, empty, zipped]


def test_files_that_are_not_sweeps_are_refused_as_such(tmp_path, capsys):
    for path in _foreign_files(tmp_path):
        with pytest.raises(ValueError) as exc:
            load_sweep(path)
        message = str(exc.value)
        assert "is not a jaxsusp sweep" in message, (path.name, message)
        assert "pickle" not in message.lower(), (path.name, message)
        assert exc.value.__cause__ is None or "pickle" not in str(exc.value.__cause__)


def test_a_directory_that_is_not_a_store_is_refused(tmp_path):
    (tmp_path / "d.zarr").mkdir()
    with pytest.raises(ValueError, match="not a jaxsusp sweep store"):
        load_sweep(tmp_path / "d.zarr")


# --- run_spec and corrupt or foreign checkpoints -------------------------------------------------


def _corrupt_manifest(ckpt):
    (ckpt / "manifest.json").write_text("{ this is not json")


def _foreign_manifest(ckpt):
    (ckpt / "manifest.json").write_text(json.dumps({"hello": "world"}))


def _binary_manifest(ckpt):
    (ckpt / "manifest.json").write_bytes(b"\xff\xfe\x00garbage")


def _text_chunk(ckpt):
    (ckpt / "chunk_00000000.npy").write_text("not an array")


def _pickled_chunk(ckpt):
    np.save(ckpt / "chunk_00000000.npy", np.array([{"a": 1}], dtype=object), allow_pickle=True)


def _short_chunk(ckpt):
    np.save(ckpt / "chunk_00000000.npy", np.zeros((3, 4)))


def _bad_chunk_size(ckpt):
    m = json.loads((ckpt / "manifest.json").read_text())
    m["chunk_size"] = "nine"
    (ckpt / "manifest.json").write_text(json.dumps(m))


def _not_a_directory(ckpt):
    import shutil

    shutil.rmtree(ckpt)
    ckpt.write_text("x")


CORRUPTIONS = [
    _corrupt_manifest,
    _foreign_manifest,
    _binary_manifest,
    _text_chunk,
    _pickled_chunk,
    _short_chunk,
    _bad_chunk_size,
    _not_a_directory,
]


@pytest.mark.parametrize("corrupt", CORRUPTIONS, ids=[c.__name__[1:] for c in CORRUPTIONS])
def test_corrupt_or_foreign_checkpoint_gets_a_clear_error(tmp_path, corrupt):
    spec = _spec()
    ckpt = _checkpoint(tmp_path, spec)
    corrupt(ckpt)
    with pytest.raises(ValueError, match="corrupt or not a jaxsusp checkpoint") as exc:
        run_spec(spec, tmp_path / "out.npz", resume=True, progress=False)
    assert "pickle" not in str(exc.value).lower() and "delete it" in str(exc.value)
    assert not (tmp_path / "out.npz").exists()
