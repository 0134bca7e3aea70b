"""The sweep store: its file contract and its failure modes.

Atomic writes (mode from the umask,
nothing left behind on failure, the old file kept), output paths checked before any
work, and a round trip read back with numpy alone.
"""

import json
import os
import re
import stat
import subprocess
from pathlib import Path

import numpy as np
import pytest

import jaxsusp
from jaxsusp.sweeps import load_sweep, run_spec, sweep
from jaxsusp.sweeps import store as S

AXES = {"eps2": {"values": [1.5, 3.0, 6.0]}, "eps4": {"values": [0.5, 2.0]}}
FIXED = {"eps1": 0.15, "eps3": 0.2}


@pytest.fixture(scope="module")
def result():
    return sweep(AXES, FIXED, progress=False)


def test_round_trip_read_with_numpy_alone_and_rms(result, tmp_path):
    path = result.save(tmp_path / "r.npz")
    with np.load(path, allow_pickle=False) as raw:
        assert [str(a) for a in raw["axes"]] == ["eps2", "eps4"]
        meta = json.loads(str(raw["metadata"]))
        assert raw["U"].shape == (3, 2) and raw["eps1"].shape == ()
        ref = jaxsusp.rms(jaxsusp.Design(0.15, 6.0, 0.2, 0.5))
        assert raw["U"][2, 0] == pytest.approx(float(ref.U), rel=1e-12)
        assert raw["gamma"][2, 0] == pytest.approx(float(ref.gamma), rel=1e-12)
    assert meta == result.metadata
    back = load_sweep(str(path))  # a str path is accepted too
    assert back.shape == (3, 2) and back.axes == ("eps2", "eps4")
    assert np.array_equal(back.Phi, result.Phi) and back.data.keys() == result.data.keys()


def test_atomic_write_mode_follows_the_umask_and_failure_keeps_the_old_file(
    result, tmp_path, monkeypatch
):
    old = os.umask(0o027)
    try:
        path = result.save(tmp_path / "f.npz")
        assert stat.S_IMODE(path.stat().st_mode) == 0o640
    finally:
        os.umask(old)
    first = path.read_bytes()

    def fail(f, **arrays):
        f.write(b"half")
        raise RuntimeError("disk full")

    monkeypatch.setattr(np, "savez", fail)
    with pytest.raises(RuntimeError, match="disk full"):
        result.save(path, overwrite=True)
    assert path.read_bytes() == first
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f.npz"]


SPEC = {"axes": AXES, "fixed": FIXED}


def test_check_output_accepts_a_new_file_and_leaves_no_probe(tmp_path):
    run_spec(SPEC, tmp_path / "new.npz", progress=False)
    run_spec(SPEC, tmp_path / "new.zarr", progress=False)
    (tmp_path / "old.npz").write_bytes(b"x")
    run_spec(SPEC, tmp_path / "old.npz", progress=False, overwrite=True)  # replaced
    assert sorted(p.name for p in tmp_path.iterdir()) == ["new.npz", "new.zarr", "old.npz"]


def test_check_output_refusals_name_the_path(tmp_path):
    # run_spec checks its output path before any work.
    with pytest.raises(ValueError, match="does not exist"):
        run_spec(SPEC, tmp_path / "missing" / "x.npz", progress=False)
    (tmp_path / "d.npz").mkdir()
    with pytest.raises(ValueError, match=r"d\.npz is an existing directory"):
        run_spec(SPEC, tmp_path / "d.npz", progress=False, overwrite=True)
    (tmp_path / "f.zarr").write_text("x")
    with pytest.raises(ValueError, match=r"f\.zarr is an existing file"):
        run_spec(SPEC, tmp_path / "f.zarr", progress=False, overwrite=True)
    if os.geteuid() != 0:  # root may write anywhere
        ro = tmp_path / "ro.npz"
        ro.write_text("x")
        ro.chmod(0o444)
        with pytest.raises(ValueError, match="not writable"):
            run_spec(SPEC, ro, progress=False, overwrite=True)


def test_refusals_of_foreign_files_say_why(result, tmp_path):
    good = result.save(tmp_path / "good.npz")
    with np.load(good) as data:
        arrays = dict(data)
    cases = {
        "not an .npz": lambda p: p.write_text("PK but not quite"),
        "no 'metadata' and 'axes'": lambda p: np.savez(p, U=arrays["U"]),
        "unknown sweep model": lambda p: np.savez(
            p, **{**arrays, "metadata": np.array(json.dumps({"spec": {"options": {"model": "x"}}}))}
        ),
        "missing gamma": lambda p: np.savez(p, **{k: v for k, v in arrays.items() if k != "gamma"}),
        "do not match its axes": lambda p: np.savez(
            p, **{**arrays, "axes": np.array(["eps4", "eps2"])}
        ),
        # (load_sweep's own "its metadata is not JSON" branch is unreachable: JSONDecodeError
        # is a ValueError, answered inside as "unreadable arrays"; either says what it is not.)
        "is not a jaxsusp sweep file": lambda p: np.savez(
            p, **{**arrays, "metadata": np.array("{x")}
        ),
    }
    for why, make in cases.items():
        path = tmp_path / f"{why[:6].strip()}.npz"
        make(path)
        with pytest.raises(ValueError, match=re.escape(why)):
            load_sweep(path)


def test_provenance_attributes_and_commit(result):
    attrs = S.xarray_attrs(result.metadata)
    assert json.loads(attrs["jaxsusp_metadata"]) == result.metadata
    for key in ("spec_digest", "jax", "numpy", "date"):
        assert attrs[key] == result.metadata[key]
    assert attrs["jaxsusp_version"] == result.metadata["package"]["version"]
    assert json.loads(attrs["spec"]) == result.metadata["spec"]
    head = subprocess.run(
        ["git", "rev-parse", "HEAD"], cwd=Path(S.__file__).parent, capture_output=True, text=True
    )
    assert result.metadata.get("git_commit") == (
        head.stdout.strip() if head.returncode == 0 else None
    )
    assert S.xarray_attrs({})["spec"] == "{}" and "jaxsusp_version" not in S.xarray_attrs({})


@pytest.mark.parametrize(
    "metadata, why",
    [
        ("{not json", "its metadata is not JSON"),
        (json.dumps([1, 2]), "its metadata is not a jaxsusp record"),
        (json.dumps({"spec": 3}), "its metadata is not a jaxsusp record"),
        (json.dumps({"spec": {"options": 3}}), "its metadata is not a jaxsusp record"),
        (json.dumps({"spec": {"options": {"model": ["x"]}}}), "unknown sweep model"),
    ],
)
def test_metadata_that_is_not_a_sweep_record_is_refused_as_such(metadata, why, tmp_path):
    path = tmp_path / "foreign.npz"
    np.savez(path, metadata=np.array(metadata), axes=np.array(["eps1"]))
    with pytest.raises(ValueError, match="is not a jaxsusp sweep file: " + re.escape(why)):
        load_sweep(path)
