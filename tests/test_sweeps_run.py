"""Sweeps: agreement with direct rms calls and docs/model.md §6 references, files, checkpoints, specs."""

import json
import os
import subprocess
import sys
import textwrap
from datetime import datetime
from pathlib import Path

import numpy as np
import pytest
from checkpoints import interrupted_checkpoint
from tolerance import assert_close

import jaxsusp
from jaxsusp import load_spec, load_sweep, parse_spec, run_spec, sweep, sweeps
from jaxsusp.sweeps import spec_names, spec_path

ROOT = Path(__file__).resolve().parents[1]

# docs/model.md §6: (eps1, eps2, eps3, eps4) -> (U, Phi, gamma).
REFERENCES = [
    ((0.15, 5.18, 0.2, 1.8), (2.38462164, 2.65229249, 2.73774419)),
    ((0.15, 3.0, 0.2, 0.75), (2.27331500, 2.69486554, 2.76382594)),
    ((0.15, 1.05, 0.2, 0.02), (19.94824871, 20.93284725, 18.76966858)),
]

SMALL = {
    "axes": {
        "eps1": {"values": [0.15, 0.2]},
        "eps2": {"geomspace": [1.05, 20.0, 7]},
        "eps4": {"linspace": [0.02, 20.0, 5]},
    },
    "fixed": {"eps3": 0.2},
    "options": {"r_range": [0.0, 20.0]},
}


def _no_temp_files(directory):
    left = [p.name for p in Path(directory).iterdir() if p.name.endswith(".tmp")]
    assert not left, f"temporary files left behind: {left}"


def test_matches_direct_rms_calls():
    e1, e2, e4 = np.array([0.15, 0.2]), np.geomspace(1.05, 20.0, 7), np.linspace(0.02, 20.0, 5)
    r = sweep({"eps1": e1, "eps2": e2, "eps4": e4}, {"eps3": 0.2}, chunk_size=8, progress=False)
    assert r.axes == ("eps1", "eps2", "eps4") and r.shape == (2, 7, 5)
    d = jaxsusp.Design(e1[:, None, None], e2[None, :, None], 0.2, e4[None, None, :])
    ref = jaxsusp.rms(d)
    for name in ("U", "Phi", "gamma"):
        assert_close(getattr(r, name), getattr(ref, name), rtol=1e-14, what=name)
    assert r.coords["eps3"].shape == () and float(r.coords["eps3"]) == 0.2


def test_matches_model_references():
    # The diagonal of an eps2 x eps4 grid holds the docs/model.md §6 designs (eps1 = 0.15, eps3 = 0.2).
    e2 = [ref[0][1] for ref in REFERENCES]
    e4 = [ref[0][3] for ref in REFERENCES]
    r = sweep({"eps2": e2, "eps4": e4}, {"eps1": 0.15, "eps3": 0.2}, progress=False)
    for i, (_, expected) in enumerate(REFERENCES):
        got = (r.U[i, i], r.Phi[i, i], r.gamma[i, i])
        assert_close(got, expected, rtol=5e-9, what=f"reference {i}")


def test_axis_order_sets_dimension_order():
    e2, e4 = [1.5, 3.0, 5.0], [0.5, 2.0]
    a = sweep({"eps2": e2, "eps4": e4}, {"eps1": 0.15, "eps3": 0.2}, progress=False)
    b = sweep({"eps4": e4, "eps2": e2}, {"eps1": 0.15, "eps3": 0.2}, progress=False)
    assert b.axes == ("eps4", "eps2") and b.shape == (2, 3)
    assert np.array_equal(a.U, b.U.T) and np.array_equal(a.gamma, b.gamma.T)


def test_chunking_does_not_change_a_bit():
    axes = {"eps2": np.geomspace(1.05, 20.0, 9), "eps4": np.geomspace(0.02, 20.0, 11)}
    fixed = {"eps1": 0.15, "eps3": 0.2}
    whole = sweep(axes, fixed, progress=False)
    for chunk_size in (1, 7, 98, 1000):
        part = sweep(axes, fixed, chunk_size=chunk_size, progress=False)
        for name in ("U", "Phi", "gamma"):
            assert np.array_equal(getattr(part, name), getattr(whole, name)), (chunk_size, name)


def test_single_design_and_r_range():
    r = sweep(
        {},
        {"eps1": 0.15, "eps2": 3.0, "eps3": 0.2, "eps4": 0.75},
        r_range=(1.0, 5.0),
        progress=False,
    )
    ref = jaxsusp.rms(jaxsusp.Design(0.15, 3.0, 0.2, 0.75), (1.0, 5.0))
    assert r.shape == () and r.metadata["r_range"] == [1.0, 5.0]
    assert_close(r.U, ref.U, rtol=1e-14, what="U")


def test_save_load_round_trip(tmp_path):
    r = sweep(SMALL["axes"], SMALL["fixed"], progress=False)
    path = r.save(tmp_path / "small.npz")
    back = load_sweep(path)
    assert back.axes == r.axes and back.shape == r.shape
    for name in ("U", "Phi", "gamma"):
        assert np.array_equal(getattr(back, name), getattr(r, name))
    for name in sweeps.EPS:
        assert np.array_equal(back.coords[name], r.coords[name])
        assert back.coords[name].ndim == (1 if name in r.axes else 0)
    assert back.metadata == r.metadata
    with np.load(path, allow_pickle=False) as raw:
        assert sorted(raw.files) == sorted([*sweeps.EPS, "U", "Phi", "gamma", "axes", "metadata"])
    _no_temp_files(tmp_path)


def test_metadata_keys():
    r = sweep(SMALL["axes"], SMALL["fixed"], progress=False)
    meta = json.loads(json.dumps(r.metadata))
    for key in ("spec", "r_range", "package", "jax", "numpy", "dtype", "date"):
        assert key in meta, key
    assert meta["dtype"] == "float64" and meta["package"]["name"] == "jaxsusp"
    assert meta["spec"]["axes"]["eps2"] == {"geomspace": [1.05, 20.0, 7]}
    datetime.fromisoformat(meta["date"])
    in_git = (
        subprocess.run(["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True).returncode == 0
    )
    assert ("git_commit" in meta) == in_git
    if in_git:
        assert len(meta["git_commit"]) == 40


def test_spec_files_of_the_studies():
    shapes = {
        "ride": (256, 256),
        "handling": (256, 256),
        "ride_eps1": (4, 256, 256),
        "ride_eps3": (4, 256, 256),
        "handling_eps1": (4, 256, 256),
        "handling_eps3": (4, 256, 256),
        "dense_4d": (16, 128, 16, 128),
        "nonlinear_map": (16, 32, 3),
    }
    assert set(spec_names()) >= set(shapes)
    for name, shape in shapes.items():
        spec = load_spec(name)
        assert spec.shape == shape, name
        assert load_spec(spec_path(name)).digest == spec.digest
    ride, handling = load_spec("ride"), load_spec("handling.toml")
    assert ride.fixed == {"eps1": 0.15, "eps3": 0.2} and handling.fixed == {
        "eps1": 0.2,
        "eps3": 0.15,
    }
    assert ride.axes["eps2"][0] == 1.05 and ride.axes["eps4"][-1] == 20.0


BAD_SPECS = [
    ("unknown axis", {"axes": {"eps5": {"values": [1.0]}}}, "axes.eps5"),
    ("unknown fixed", {"fixed": {"eps0": 1.0}}, "fixed.eps0"),
    ("both", {"fixed": {"eps2": 3.0}}, "eps2 is both"),
    ("missing", {"drop": "eps3"}, "eps3 missing"),
    ("empty values", {"axes": {"eps2": {"values": []}}}, "axes.eps2.values is empty"),
    ("empty linspace", {"axes": {"eps2": {"linspace": [2.0, 3.0, 0]}}}, "axes.eps2.linspace"),
    ("non-numeric values", {"axes": {"eps2": {"values": [2.0, "x"]}}}, "axes.eps2.values"),
    (
        "non-numeric bound",
        {"axes": {"eps4": {"geomspace": ["a", 2.0, 3]}}},
        r"axes.eps4.geomspace\[0\]",
    ),
    ("non-integer n", {"axes": {"eps4": {"geomspace": [1.0, 2.0, 2.5]}}}, "axes.eps4.geomspace"),
    ("short range", {"axes": {"eps4": {"linspace": [1.0, 2.0]}}}, "axes.eps4.linspace"),
    ("unknown kind", {"axes": {"eps4": {"logspace": [1.0, 2.0, 3]}}}, "axes.eps4"),
    ("not a table", {"axes": {"eps4": "1.0"}}, "axes.eps4"),
    ("eps2 = 1 swept", {"axes": {"eps2": {"linspace": [1.0, 3.0, 4]}}}, "axes.eps2.*> 1"),
    ("eps2 < 1 fixed", {"move": ("eps2", 0.9)}, "fixed.eps2.*> 1"),
    ("zero in range", {"axes": {"eps4": {"linspace": [0.0, 2.0, 3]}}}, "axes.eps4.*> 0"),
    ("negative value", {"axes": {"eps1": {"values": [0.1, -0.2]}}}, "axes.eps1.*> 0"),
    ("geomspace to zero", {"axes": {"eps4": {"geomspace": [0.0, 2.0, 3]}}}, "axes.eps4.geomspace"),
    ("non-finite", {"axes": {"eps4": {"values": [1.0, float("inf")]}}}, "axes.eps4"),
    ("fixed non-numeric", {"move": ("eps3", "0.2")}, "fixed.eps3"),
    ("fixed boolean", {"move": ("eps3", True)}, "fixed.eps3"),
    ("bad r_range", {"options": {"r_range": [5.0, 1.0]}}, "options.r_range"),
    ("unknown option", {"options": {"r_rang": [0.0, 1.0]}}, "options.r_rang"),
    ("unknown table", {"extra": {"options2": {}}}, "options2"),
]


def _bad(change):
    spec = json.loads(json.dumps(SMALL))
    for key, value in change.items():
        if key == "drop":
            del spec["fixed"][value]
        elif key == "move":
            name, v = value
            spec["axes"].pop(name, None)
            spec["fixed"][name] = v
        elif key == "extra":
            spec.update(value)
        elif key == "options":
            spec["options"] = value
        else:
            spec[key].update(value)
    return spec


@pytest.mark.parametrize("change, match", [b[1:] for b in BAD_SPECS], ids=[b[0] for b in BAD_SPECS])
def test_bad_spec_is_refused_naming_the_key(change, match):
    with pytest.raises(ValueError, match=match):
        parse_spec(_bad(change))


@pytest.mark.parametrize(
    "change, match",
    [b[1:] for b in BAD_SPECS if "extra" not in b[1] and "options" not in b[1]],
    ids=[b[0] for b in BAD_SPECS if "extra" not in b[1] and "options" not in b[1]],
)
def test_bad_sweep_arguments_are_refused(change, match):
    spec = _bad(change)
    with pytest.raises(ValueError, match=match):
        sweep(spec["axes"], spec["fixed"], progress=False)


def test_bad_sweep_arrays_and_options():
    fixed = {"eps1": 0.15, "eps3": 0.2, "eps4": 1.0}
    with pytest.raises(ValueError, match="axes.eps2 is empty"):
        sweep({"eps2": np.array([])}, fixed, progress=False)
    with pytest.raises(ValueError, match="axes.eps2 must be 1-D"):
        sweep({"eps2": np.ones((2, 2)) * 3}, fixed, progress=False)
    with pytest.raises(ValueError, match="axes.eps2.*> 1"):
        sweep({"eps2": np.array([3.0, 1.0])}, fixed, progress=False)
    with pytest.raises(ValueError, match="r_range"):
        sweep({"eps2": [3.0]}, fixed, r_range=(-1.0, 2.0), progress=False)
    with pytest.raises(ValueError, match="chunk_size"):
        sweep({"eps2": [3.0]}, fixed, chunk_size=0, progress=False)


def test_load_spec_names_the_file(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(
        "[axes]\neps2 = { values = [0.5] }\n[fixed]\neps1 = 0.1\neps3 = 0.2\neps4 = 1.0\n"
    )
    with pytest.raises(ValueError, match=r"bad.toml: axes.eps2"):
        load_spec(path)
    path.write_text("[axes\n")
    with pytest.raises(ValueError, match="invalid TOML"):
        load_spec(path)


def test_run_spec_resume_loads_chunks_and_recomputes_only_the_rest(tmp_path):
    spec = parse_spec(SMALL)  # 70 designs
    ref = run_spec(spec, tmp_path / "ref.npz", chunk_size=9, progress=False)
    assert ref.n_chunks == 8 and ref.resumed_chunks == 0 and ref.computed_designs == 70
    assert not (tmp_path / "ref.npz.ckpt").exists()
    out = tmp_path / "out.npz"
    ckpt = tmp_path / "out.npz.ckpt"
    assert interrupted_checkpoint(spec, out, 9) == ckpt
    flat = np.stack([ref.result.U.ravel(), ref.result.Phi.ravel(), ref.result.gamma.ravel()])
    np.save(ckpt / "chunk_00000000.npy", flat[:, 0:9])
    np.save(ckpt / "chunk_00000005.npy", np.full((3, 9), 42.0))  # a marker: must be loaded
    (ckpt / ".chunk_00000006.npy.abc.tmp").write_bytes(b"partial")  # a write cut by a kill
    with pytest.raises(ValueError, match="--resume"):
        run_spec(spec, out, progress=False)
    run = run_spec(spec, out, resume=True, progress=False)
    assert run.chunk_size == 9 and run.resumed_chunks == 2 and run.computed_designs == 70 - 18
    got = load_sweep(out)
    flat_got = np.stack([got.U.ravel(), got.Phi.ravel(), got.gamma.ravel()])
    assert np.all(flat_got[:, 45:54] == 42.0)
    flat_got[:, 45:54] = flat[:, 45:54]
    assert np.array_equal(flat_got, flat)
    assert not ckpt.exists()
    _no_temp_files(tmp_path)
    again = run_spec(spec, out, resume=True, progress=False)  # already complete: nothing to do
    assert again.computed_designs == 0


def test_checkpoint_of_another_spec_or_chunk_size_is_refused(tmp_path):
    spec = parse_spec(SMALL)
    other = json.loads(json.dumps(SMALL))
    other["fixed"]["eps3"] = 0.25
    ckpt = tmp_path / "out.npz.ckpt"
    assert interrupted_checkpoint(parse_spec(other), tmp_path / "out.npz", 9) == ckpt
    np.save(ckpt / "chunk_00000000.npy", np.zeros((3, 9)))
    with pytest.raises(ValueError, match="different spec"):
        run_spec(spec, tmp_path / "out.npz", resume=True, progress=False)
    with pytest.raises(ValueError, match="chunk_size=5 differs"):
        run_spec(parse_spec(other), tmp_path / "out.npz", resume=True, chunk_size=5, progress=False)
    assert not (tmp_path / "out.npz").exists()
    assert (ckpt / "chunk_00000000.npy").exists()


TWO_DEVICES = textwrap.dedent(
    """
    import sys
    import jax
    import numpy as np
    from jaxsusp import sweep
    assert len(jax.devices()) == 2, jax.devices()
    r = sweep({"eps2": np.geomspace(1.05, 20.0, 13), "eps4": np.geomspace(0.02, 20.0, 11)},
              {"eps1": 0.15, "eps3": 0.2}, chunk_size=37, progress=False)
    r.save(sys.argv[1])
    """
)


def test_two_devices_equal_one_device_bit_for_bit(tmp_path):
    env = dict(
        os.environ,
        XLA_FLAGS="--xla_force_host_platform_device_count=2",
    )
    out = tmp_path / "two.npz"
    subprocess.run([sys.executable, "-c", TWO_DEVICES, str(out)], env=env, check=True, timeout=240)
    two = load_sweep(out)
    one = sweep(
        {"eps2": np.geomspace(1.05, 20.0, 13), "eps4": np.geomspace(0.02, 20.0, 11)},
        {"eps1": 0.15, "eps3": 0.2},
        chunk_size=37,
        progress=False,
    )
    assert len(two.metadata["devices"]) == 2
    for name in ("U", "Phi", "gamma"):
        assert np.array_equal(getattr(two, name), getattr(one, name)), name


NONLINEAR_BAD = [
    ({"axes": {"C": [1e-9]}, "fixed": {"amplitude": 0.01}}, "frequency missing"),
    ({"axes": {"C": [0.0]}, "fixed": {"amplitude": 0.01, "frequency": 2.0}}, r"axes.C.*> 0"),
    ({"axes": {"b": [1.2]}, "fixed": {"C": 1e-9, "amplitude": 0.01, "frequency": 2.0}}, "axes.b"),
    ({"fixed": {"C": 1e-9, "amplitude": 0.01, "frequency": 2.0, "eps1": 0.1}}, "fixed.eps1"),
    ({"car": {"m_q": 1.0}}, "car.m_q"),
    ({"options": {"tol": -1.0}}, "options.tol"),
    ({"options": {"max_periods": 1}}, "options.max_periods"),
    ({"options": {"r_range": [0, 1]}}, "options.r_range: unknown option"),
]


@pytest.mark.parametrize("change, match", NONLINEAR_BAD)
def test_bad_nonlinear_spec_is_refused_naming_the_key(change, match):
    spec = {"axes": {}, "fixed": {"C": 1e-9, "amplitude": 0.01, "frequency": 2.0}}
    spec.update({k: v for k, v in change.items() if k in ("axes", "fixed", "car")})
    spec["options"] = {"model": "nonlinear", **change.get("options", {})}
    with pytest.raises(ValueError, match=match):
        parse_spec(spec)


def test_nonlinear_spec_defaults_and_digest():
    base = {
        "axes": {"frequency": {"geomspace": [1.0, 10.0, 4]}},
        "fixed": {"C": 1e-9, "amplitude": 0.01},
        "options": {"model": "nonlinear"},
    }
    s = parse_spec(base)
    assert s.outputs == ("z_s", "z_u", "travel", "tyre_force", "converged", "status")
    assert s.fixed["b"] == 0.3 and s.fixed["V_20"] == jaxsusp.QuarterCar().V_20
    heavier = parse_spec({**base, "car": {"m_s": 320.0}})
    assert heavier.digest != s.digest and parse_spec(base).digest == s.digest
    with pytest.raises(ValueError, match='car: a .car. table needs options.model = "nonlinear"'):
        parse_spec({**SMALL, "car": {"m_s": 320.0}})
