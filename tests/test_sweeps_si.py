"""Sweeps in SI units (issue 12): a car, axes over V_20, C or R_F and m_s, mapped to designs.

The reference designs are computed here by hand from docs/model.md §2-§3 and §11
(no jaxsusp code: only the constants of Table 1), and each grid point is checked
against a direct `jaxsusp.rms` of that design. The unlevelled trim height comes
from `scipy.optimize.brentq`. A spring table is sampled from cubic polynomials,
which the package's not-a-knot cubic spline reproduces, so its values and slopes
at the trim height are the polynomials' own.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from checkpoints import interrupted_checkpoint
from scipy.optimize import brentq

import jaxsusp
from jaxsusp import cli
from jaxsusp.sweeps import (
    PhysicalSweepResult,
    load_spec,
    load_sweep,
    parse_spec,
    run_spec,
    sweep,
)

# Table 1 of the paper (docs/model.md §1), written out.
P_A, G, N, R_GAS, T_0, RHO_ANR = 1.0e5, 9.81, 1.4, 287.05, 293.15, 1.185
H_0, A_0, ALPHA, V_10, V_SLOPE = 0.165, 0.01667, -0.1138, 0.00292, 0.01686
M_U, K_T, M_S, V_20_CAR = 50.0, 80000.0, 285.0, 0.012
B_STAR = 0.9526  # docs/model.md §2 (eq. 21)

V_AXIS = [0.004, 0.009, 0.02]
C_AXIS = [2e-9, 6e-9, 1.5e-8]
M_AXIS = [285.0, 400.0]

# A cubic spring (area and volume about h_0), sampled on 12 heights.
AREA_POLY = (0.0175, -0.09, 0.6, -4.0)  # A_e(h) = sum a_k (h - h_0)^k, m²
VOLUME_POLY = (0.0031, 0.0172, 0.02, 0.5)  # V_1(h), m³


def _poly(c, h):
    x = np.asarray(h) - H_0
    return sum(ck * x**k for k, ck in enumerate(c))


def _write_table(path, area_poly=AREA_POLY):
    h = np.linspace(0.10, 0.23, 12)
    rows = np.column_stack([h, _poly(area_poly, h), _poly(VOLUME_POLY, h)])
    np.savetxt(path, rows, delimiter=",", header="height [m],area [m^2],volume [m^3]", comments="")
    return path


def _hand_design(V_20, R_F, m_s, h=H_0, area=A_0, area_slope=ALPHA, vol=V_10, vol_slope=V_SLOPE):
    """eps1..eps4 of docs/model.md §2-§3 at trim height h (P_0 carries m_s there, §11)."""
    P_0 = P_A + m_s * G / area
    k_v1 = N * P_0 * area * vol_slope / vol
    k_v12 = N * P_0 * area * vol_slope / (vol + V_20)
    k_a = -area_slope * (P_0 - P_A)
    k_s, k_sv = k_v1 + k_a, k_v12 + k_a
    C_2 = V_20 / (N * R_GAS * T_0)
    eps2 = k_s / k_sv
    eps4 = math.sqrt(k_s / m_s) * R_F * C_2 * (k_v12 / k_v1) * eps2
    return M_U / m_s, eps2, k_s / K_T, eps4


def _rms_of(design, r_range=(0.0, 20.0)):
    r = jaxsusp.rms(jaxsusp.Design(*(np.float64(x) for x in design)), r_range)
    return np.array([float(r.U), float(r.Phi), float(r.gamma)])


def _check_point(result, idx, design, rtol):
    got_eps = [float(getattr(result, f"eps{k + 1}")[idx]) for k in range(4)]
    np.testing.assert_allclose(got_eps, design, rtol=rtol, atol=0)
    got = np.array([float(result.U[idx]), float(result.Phi[idx]), float(result.gamma[idx])])
    np.testing.assert_allclose(got, _rms_of(design), rtol=rtol, atol=0)


SPEC_C = {"axes": {"V_20": V_AXIS, "C": C_AXIS, "m_s": M_AXIS}}


def test_every_point_is_the_rms_of_the_hand_computed_design():
    r = sweep(SPEC_C["axes"], {}, progress=False)
    assert isinstance(r, PhysicalSweepResult) and r.axes == ("V_20", "C", "m_s")
    assert r.U.shape == (3, 3, 2)
    for i, V in enumerate(V_AXIS):
        for j, C in enumerate(C_AXIS):
            for k, m in enumerate(M_AXIS):
                R_F = (1.0 - B_STAR) / (RHO_ANR * C)
                _check_point(r, (i, j, k), _hand_design(V, R_F, m), 1e-12)
    np.testing.assert_array_equal(r.h_0, H_0)
    np.testing.assert_allclose(r.volume_ratio[:, 0, 0], np.array(V_AXIS) / V_10, rtol=1e-14)


def test_resistance_axis_in_another_order_with_a_fixed_load():
    R_AXIS = [1e6, 8e6]
    r = sweep({"R_F": R_AXIS, "V_20": V_AXIS}, {"m_s": 330.0}, progress=False)
    assert r.axes == ("R_F", "V_20") and r.U.shape == (2, 3)
    for i, R_F in enumerate(R_AXIS):
        for j, V in enumerate(V_AXIS):
            _check_point(r, (i, j), _hand_design(V, R_F, 330.0), 1e-12)
    np.testing.assert_allclose(r.coords["C"], (1 - B_STAR) / (RHO_ANR * np.array(R_AXIS)), 1e-15)
    assert r.coords["m_s"].ndim == 0 and float(r.coords["m_s"]) == 330.0
    # The paper's point: V_20 = 12 L, R_F = 8e6 gives eps4 = 4.68092 (docs/model.md §3).
    r1 = sweep({"V_20": [V_20_CAR]}, {"R_F": 8e6}, progress=False)
    assert abs(float(r1.eps4[0]) - 4.68092) < 1e-5 and abs(float(r1.eps2[0]) - 2.10972) < 1e-5


def test_a_spring_table_file_gives_the_polynomial_spring(tmp_path):
    table = _write_table(tmp_path / "spring.csv")
    spec_file = tmp_path / "si.toml"
    spec_file.write_text(
        "[axes]\nV_20 = [0.004, 0.02]\nm_s = [285.0, 400.0]\n[fixed]\nC = 6e-9\n"
        '[car]\nspring_table = "spring.csv"\nm_u = 50.0\n'
    )
    r = run_spec(spec_file, tmp_path / "out.npz", progress=False).result
    R_F = (1.0 - B_STAR) / (RHO_ANR * 6e-9)
    for i, V in enumerate([0.004, 0.02]):
        for k, m in enumerate([285.0, 400.0]):
            d = _hand_design(V, R_F, m, H_0, *AREA_POLY[:2], *VOLUME_POLY[:2])
            _check_point(r, (i, k), d, 1e-11)
    # The same table as .npz gives the same spec digest and the same bits.
    h, a, v = np.loadtxt(table, delimiter=",", skiprows=1).T
    np.savez(tmp_path / "spring.npz", height=h, area=a, volume=v)
    spec_npz = tmp_path / "si_npz.toml"
    spec_npz.write_text(spec_file.read_text().replace("spring.csv", "spring.npz"))
    run = run_spec(spec_npz, tmp_path / "out2.npz", progress=False)
    assert run.result.metadata["spec_digest"] == r.metadata["spec_digest"]
    np.testing.assert_array_equal(run.result.U, r.U)
    assert r.metadata["spec"]["car"]["spring_table"]["path"] == "spring.csv"


def test_unlevelled_loads_settle_at_the_brentq_height():
    r = sweep(
        {"m_s": [250.0, 400.0], "V_20": [0.006, 0.012]},
        {"R_F": 8e6},
        progress=False,
        options={"levelled": False},
    )
    P_0 = P_A + M_S * G / A_0  # the trimmed car's pressure; its air mass is kept
    for i, m in enumerate([250.0, 400.0]):
        for j, V in enumerate([0.006, 0.012]):

            def force(h, V=V, m=m):
                vol = V_10 + V_SLOPE * (h - H_0)
                P = P_0 * (V_10 + V) / (vol + V)
                return (P - P_A) * (A_0 + ALPHA * (h - H_0)) - m * G

            h = brentq(force, 0.02, 0.30, xtol=1e-15, rtol=1e-15)
            assert abs(float(r.h_0[i, j]) - h) < 1e-12
            area, vol = A_0 + ALPHA * (h - H_0), V_10 + V_SLOPE * (h - H_0)
            _check_point(r, (i, j), _hand_design(V, 8e6, m, h, area, ALPHA, vol, V_SLOPE), 1e-10)


def test_npz_and_zarr_outputs_agree_and_carry_the_physical_coordinates(tmp_path):
    xr = pytest.importorskip("xarray")
    spec = parse_spec(SPEC_C)
    a = run_spec(spec, tmp_path / "s.npz", chunk_size=5, progress=False)
    b = run_spec(spec, tmp_path / "s.zarr", chunk_size=4, progress=False)
    assert a.n_chunks == 4 and b.n_chunks > 1
    ra, rb = load_sweep(tmp_path / "s.npz"), load_sweep(tmp_path / "s.zarr")
    for r in (ra, rb):
        assert isinstance(r, PhysicalSweepResult) and r.axes == ("V_20", "C", "m_s")
    for name in PhysicalSweepResult.OUTPUTS:
        np.testing.assert_array_equal(getattr(ra, name), getattr(rb, name), err_msg=name)
    for name in ("V_20", "C", "R_F", "m_s"):
        np.testing.assert_array_equal(ra.coords[name], rb.coords[name], err_msg=name)
    np.testing.assert_array_equal(ra.coords["V_20"], V_AXIS)
    np.testing.assert_array_equal(ra.coords["C"], C_AXIS)
    np.testing.assert_array_equal(ra.coords["m_s"], M_AXIS)
    np.testing.assert_allclose(ra.coords["R_F"], (1 - B_STAR) / (RHO_ANR * np.array(C_AXIS)), 1e-15)
    units = {"V_20": "m^3", "C": "m^3/(s Pa)", "R_F": "Pa/(kg/s)", "m_s": "kg"}
    for ds in (ra.to_xarray(), xr.open_zarr(tmp_path / "s.zarr")):
        assert ds.U.dims == ("V_20", "C", "m_s") and ds.eps2.dims == ds.U.dims
        assert ds["R_F"].dims == ("C",)
        for name, unit in units.items():
            assert ds[name].attrs["units"] == unit
        np.testing.assert_array_equal(ds["V_20"].values, V_AXIS)
        np.testing.assert_array_equal(ds.U.values, ra.U)
        assert ds.h_0.attrs["units"] == "m"
    assert json.loads(ra.to_xarray().attrs["spec"])["options"]["model"] == "linear_si"


def test_resume_refuses_a_changed_spring_table(tmp_path):
    _write_table(tmp_path / "spring.csv")
    spec_file = tmp_path / "si.toml"
    spec_file.write_text(
        '[axes]\nV_20 = [0.004, 0.02]\n[fixed]\nC = 6e-9\n[car]\nspring_table = "spring.csv"\n'
    )
    first = load_spec(spec_file)
    run_spec(first, tmp_path / "s.zarr", chunk_size=1, progress=False)
    _write_table(tmp_path / "spring.csv", (0.0175, -0.0901, 0.6, -4.0))  # one coefficient moved
    changed = load_spec(spec_file)
    assert changed.digest != first.digest and changed.shape == first.shape
    with pytest.raises(ValueError, match="different spec"):
        run_spec(spec_file, tmp_path / "s.zarr", resume=True, progress=False)
    # An .npz checkpoint of the first table is refused too.
    interrupted_checkpoint(first, tmp_path / "t.npz", 1)
    with pytest.raises(ValueError, match="different spec"):
        run_spec(changed, tmp_path / "t.npz", resume=True, progress=False)


BAD = [
    ({"axes": {"V_20": V_AXIS, "C": C_AXIS}, "fixed": {"R_F": 8e6}}, r"exactly one of C .*R_F"),
    ({"axes": {"V_20": V_AXIS}}, r"exactly one of C .*R_F.*neither"),
    (
        {"axes": {"V_20": V_AXIS, "C": C_AXIS, "k_t": [1.0]}},
        r"axes\.k_t: unknown.*V_20, C, R_F, m_s",
    ),
    ({"axes": {"C": C_AXIS, "m_s": [285.0, -1.0]}}, r"axes\.m_s: m_s must be .*> 0.*kg"),
    ({"axes": {"C": C_AXIS}, "fixed": {"m_s": 0.0}}, r"fixed\.m_s: m_s must be .*> 0.*kg"),
    (
        {"axes": {"C": C_AXIS}, "car": {"spring_table": "nope.csv"}},
        r"car\.spring_table: no such file",
    ),
    ({"axes": {"C": C_AXIS}, "car": {"spring_table": 3}}, r"car\.spring_table must be a file name"),
    ({"axes": {"C": C_AXIS}, "car": {"wheels": 4}}, r"car\.wheels: unknown QuarterCar field"),
    (
        {"axes": {"C": C_AXIS}, "options": {"levelled": 1}},
        r"options\.levelled must be true or false",
    ),
    ({"axes": {"C": C_AXIS}, "options": {"tol": 1e-3}}, r"options\.tol: unknown option.*levelled"),
    (
        {"axes": {"C": C_AXIS, "m_s": [285.0, 2000.0]}, "options": {"levelled": False}},
        r"axes\.m_s .*levelled = false.*m_s = 2000 kg is out of reach",
    ),
]


@pytest.mark.parametrize("data,match", BAD, ids=[b[1][:30] for b in BAD])
def test_bad_specs_name_the_key(data, match, tmp_path):
    with pytest.raises(ValueError, match=match):
        parse_spec(data, base_dir=tmp_path)


def test_bad_spring_tables_name_the_key(tmp_path):
    (tmp_path / "short.csv").write_text("height,area,volume\n0.1,0.01,0.002\n0.2,0.01,0.003\n")
    (tmp_path / "cols.csv").write_text("height,area\n0.1,0.01\n0.2,0.01\n")
    (tmp_path / "t.txt").write_text("height,area,volume\n")
    cases = [
        ("short.csv", r"car\.spring_table \(short\.csv\): .*4"),
        ("cols.csv", r"car\.spring_table: cols\.csv lacks volume"),
        ("t.txt", r"car\.spring_table: t\.txt: a spring table is a \.csv or \.npz"),
    ]
    for name, match in cases:
        with pytest.raises(ValueError, match=match):
            parse_spec({"axes": {"C": C_AXIS}, "car": {"spring_table": name}}, base_dir=tmp_path)


def test_the_shipped_spec_and_the_help_describe_the_keys(capsys):
    s = load_spec("si_reservoir")
    assert s.model == "linear_si" and s.names == ("V_20", "C", "m_s") and s.size <= 1 << 15
    with pytest.raises(SystemExit):
        cli.main(["sweep", "--help"])
    text = capsys.readouterr().out
    for key in ("V_20", "R_F", "m_s", "levelled", "spring_table", "si_reservoir", "m^3/(s Pa)"):
        assert key in text, key
