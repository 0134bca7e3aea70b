"""Odd output paths (issue 27, no overwrite): a symbolic link to nothing is refused, a link
to a file is replaced only with --overwrite and its target keeps its bytes, and a result
saved into a folder that does not exist is refused with a ValueError naming it."""

import numpy as np
import pytest

from jaxsusp import cli
from jaxsusp.sweeps import load_sweep, run_spec, sweep

SPEC = {"axes": {"eps4": [0.5, 1.0, 2.0]}, "fixed": {"eps1": 0.15, "eps2": 3.0, "eps3": 0.2}}
TOML = "[axes]\neps4 = [0.5, 1.0, 2.0]\n[fixed]\neps1 = 0.15\neps2 = 3.0\neps3 = 0.2\n"


@pytest.mark.parametrize("suffix", [".npz", ".zarr"])
def test_a_link_to_nothing_is_refused_and_kept(tmp_path, suffix, capsys):
    out = tmp_path / f"out{suffix}"
    out.symlink_to(tmp_path / f"elsewhere{suffix}")
    spec = tmp_path / "s.toml"
    spec.write_text(TOML)
    for extra in ([], ["--overwrite"]):
        assert cli.main(["sweep", str(spec), "-o", str(out), "--no-progress", *extra]) == 2
        err = capsys.readouterr().err
        assert str(out) in err and "symbolic link" in err and "elsewhere" in err, err
        assert out.is_symlink() and not out.exists()
    with pytest.raises(ValueError, match="symbolic link"):
        run_spec(SPEC, out, progress=False)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([out.name, "s.toml"])


def test_save_refuses_a_link_to_nothing_and_a_missing_folder(tmp_path):
    r = sweep(SPEC["axes"], SPEC["fixed"], progress=False)
    link = tmp_path / "r.npz"
    link.symlink_to(tmp_path / "gone.npz")
    with pytest.raises(ValueError, match="symbolic link"):
        r.save(link, overwrite=True)
    assert link.is_symlink() and not link.exists()
    with pytest.raises(ValueError, match="does not exist") as err:
        r.save(tmp_path / "no" / "such" / "r.npz")
    assert str(tmp_path / "no" / "such") in str(err.value)


def test_a_link_to_a_file_is_refused_then_replaced_and_its_target_kept(tmp_path, capsys):
    target = tmp_path / "notmine.npz"
    target.write_bytes(b"hello")
    link = tmp_path / "link.npz"
    link.symlink_to(target)
    with pytest.raises(ValueError, match="--overwrite"):
        run_spec(SPEC, link, progress=False)
    assert target.read_bytes() == b"hello" and link.is_symlink()
    run_spec(SPEC, link, progress=False, overwrite=True)
    # The link is replaced by the result; the file it pointed to is not written through.
    assert target.read_bytes() == b"hello" and not link.is_symlink()
    ref = sweep(SPEC["axes"], SPEC["fixed"], progress=False)
    assert np.array_equal(load_sweep(link).U, ref.U)
