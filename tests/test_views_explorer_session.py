"""The explorer's session object without a browser: callbacks that fail say so on the page."""

import pytest

pytest.importorskip("panel", reason="needs the app extra")

import jaxsusp  # noqa: E402
from jaxsusp.views.explorer import Explorer, snapshot  # noqa: E402


def test_a_failing_callback_shows_the_error_and_keeps_the_design(monkeypatch):
    from jaxsusp.views.explorer import _model  # fault injection: the page's snapshot fails

    ex = Explorer()
    before = ex.design

    def boom(design):
        raise FloatingPointError("overflow in the snapshot")

    monkeypatch.setattr(_model, "snapshot", boom)
    ex.controls.eps3.value = 0.3  # a user move: the callback must not raise into Bokeh
    assert ex.error.visible
    assert "FloatingPointError" in ex.error.object and "stale" in ex.error.object
    assert ex.design == before


def test_a_valid_move_after_an_error_clears_it():
    ex = Explorer({"eps2": "0.5"})
    assert ex.error.visible
    ex.controls.eps3.value = 0.3
    assert not ex.error.visible
    assert abs(float(ex.design.eps3) - 0.3) < 1e-12


def test_the_program_gives_the_numbers_of_the_public_functions():
    import numpy as np

    eps = (0.2, 3.7, 0.15, 0.9)
    got = snapshot(jaxsusp.Design(*eps))  # the explorer's one compiled program
    exact = jaxsusp.rms(jaxsusp.Design(*eps))
    for q in ("U", "Phi", "gamma"):
        assert float(getattr(got, q)) == pytest.approx(float(getattr(exact, q)), rel=1e-12)
    mu = jaxsusp.transmissibility(jaxsusp.Design(*eps), got.r).mu
    np.testing.assert_allclose(np.asarray(got.curves["mu"]), np.asarray(mu), rtol=1e-12)


def test_the_program_key_follows_the_source(tmp_path, monkeypatch):
    from jaxsusp.views.explorer import _program

    (tmp_path / "a.py").write_text("x = 1\n")
    monkeypatch.setattr(_program, "_PACKAGE", tmp_path)
    digest = _program.digest.__wrapped__  # uncached: once per process otherwise
    before = digest()
    assert digest() == before
    (tmp_path / "a.py").write_text("x = 2\n")
    assert digest() != before


def test_references_are_kept_on_disk_and_read_back(tmp_path):
    import numpy as np

    from jaxsusp.views.explorer import _model

    refs = _model.References(store=tmp_path)
    assert refs.stored(0.15, 0.2) is None
    line, front = refs.get(0.15, 0.2)
    want = jaxsusp.minima_line(0.15, 0.2, np.geomspace(1.05, 20.0, _model.N_LINE), "ride")
    ok = np.asarray(want.converged)
    np.testing.assert_array_equal(line["U"], np.asarray(want.U)[ok])
    np.testing.assert_array_equal(line["Phi"], np.asarray(want.Phi)[ok])
    again = _model.References(store=tmp_path).stored(0.15, 0.2)  # a later run
    for a, b in zip((line, front), again, strict=True):
        for q in ("Phi", "U"):
            np.testing.assert_array_equal(a[q], b[q])
    (kept,) = tmp_path.glob("refs-*.npz")
    kept.write_bytes(b"damaged")
    assert _model.References(store=tmp_path).stored(0.15, 0.2) is None


def test_an_uploaded_spring_table_is_used():
    # The browser test (test_views_explorer_page.py) drives this through the page; here the
    # upload widget is set in process, and the design must be that of the car on the table.
    import numpy as np

    from jaxsusp.model import AirSpring

    h = np.linspace(0.12, 0.21, 8)
    area, volume = 0.02 - 0.08 * (h - 0.165), 0.0035 + 0.02 * (h - 0.165)
    rows = "\n".join(
        f"{x!r},{a!r},{v!r}"
        for x, a, v in zip(*(map(float, c) for c in (h, area, volume)), strict=True)
    )
    ex = Explorer({"mode": "physical"})
    ex.controls.upload.filename = "my_spring.csv"
    ex.controls.upload.value = ("height [m],area [m^2],volume [m^3]\n" + rows + "\n").encode()
    assert not ex.error.visible, ex.error.object
    assert type(ex.spring).__name__ == "TabulatedAirSpring" and ex.phys.car.spring is ex.spring
    car = jaxsusp.QuarterCar(spring=AirSpring.from_table(h, area, volume), V_20=0.012)
    want = car.design(float(jaxsusp.orifice_resistance(5e-9)))
    for k in ("eps1", "eps2", "eps3", "eps4"):
        assert float(getattr(ex.design, k)) == pytest.approx(float(getattr(want, k)), rel=1e-12)
    assert "uploaded, my_spring.csv" in ex.controls.spring_label.object
