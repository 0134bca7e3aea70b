"""How the explorer's page reads, and that it keeps its state (issues 27 and 28).

Served in a subprocess and driven in the system Chromium through Playwright (the
fixtures of tests/browser.py, shared with tests/test_views_explorer_browser.py): a
loading indicator from the first paint, slider values in their own units, the numbers
as a table with units, a layout that fits 1024 × 768, a physical-mode URL that
round-trips, and a mode switch that keeps the design.
"""

import math
import time
from urllib.parse import parse_qs

from browser import VIEWPORT, WAIT_MS, browser, needs_chromium, open_page, page, server, text

import jaxsusp

pytestmark = needs_chromium
__all__ = ["browser", "page", "server"]  # the fixtures these tests use


def _query(page):
    # Ask the page: Playwright's page.url is refreshed only while it handles events,
    # which a time.sleep loop does not let it do.
    search = page.evaluate("window.location.search")
    return {k: v[0] for k, v in parse_qs(search.lstrip("?")).items()}


def _slider_values(page):
    """Slider title -> the value it displays (the text after the last ': ')."""
    out = {}
    for t in page.locator(".bk-slider-title").all_inner_texts():
        name, _, value = t.rpartition(": ")
        out[name] = value
    return out


def _shown(values, prefix):
    (key,) = [k for k in values if k.startswith(prefix)]
    return values[key]


def test_loading_indicator_shows_before_the_numbers(server, browser):
    page = browser.new_page(viewport=VIEWPORT)
    try:
        page.add_init_script(
            """document.addEventListener('DOMContentLoaded', () => {
                window.__first = {cls: document.body.className, t: performance.now()};
            });"""
        )
        page.goto(server.url + "?eps2=4.2", wait_until="domcontentloaded", timeout=WAIT_MS)
        first = page.evaluate("window.__first")
        # From the first paint: Panel's spinner on the body (the HTML the server sends).
        assert "pn-loading" in first["cls"], first
        page.wait_for_selector("[data-q=U]", timeout=WAIT_MS)
        # The spinner is gone once the numbers show.
        t0 = time.perf_counter()
        while "pn-loading" in page.evaluate("document.body.className"):
            assert time.perf_counter() - t0 < 30
            time.sleep(0.05)
    finally:
        page.close()


def test_each_slider_shows_the_url_design_in_its_own_unit(server, page):
    design = dict(eps1=0.183, eps2=3.71234, eps3=0.1567, eps4=0.912345)
    open_page(page, server.url + "?" + "&".join(f"{k}={v}" for k, v in design.items()))
    values = _slider_values(page)
    for k, prefix in (("eps1", "ε₁"), ("eps2", "ε₂"), ("eps3", "ε₃"), ("eps4", "ε₄")):
        shown = _shown(values, prefix)
        assert f"{float(shown):.6g}" == f"{design[k]:.6g}", (k, shown)
        assert "log" not in shown
    for k, v in design.items():
        assert float(_query(page)[k]) == v


def test_the_numbers_are_a_table_with_units(server, page):
    open_page(page, server.url + "?mode=physical&m_s=350&V_20=0.009&C=2e-8")
    rows = page.locator("table.numbers tr").all_inner_texts()
    cells = [[c.strip() for c in r.split("\t")] for r in rows]
    by_name = {c[0]: c[1:] for c in cells if len(c) == 3}

    def one(prefix):
        (hit,) = [v for k, v in by_name.items() if k.startswith(prefix)]
        return float(
            hit[0].replace("×10", "e").translate(str.maketrans("⁻⁰¹²³⁴⁵⁶⁷⁸⁹", "-0123456789"))
        ), hit[1]

    car = jaxsusp.QuarterCar(m_s=350.0, V_20=0.009)
    design = car.design(float(jaxsusp.orifice_resistance(2e-8)))
    exact = jaxsusp.rms(design)
    for name, q in (("U,", "U"), ("Φ,", "Phi"), ("γ,", "gamma")):
        value, unit = one(name)
        assert math.isclose(value, float(getattr(exact, q)), rel_tol=1e-6) and unit == "–"
    # Natural frequencies: as r (–) and in Hz, independently from the eigenvalues of the
    # linear car's state matrix (masses, Zener spring and tyre in SI units).
    k_s, k_sv, m_s, m_u = float(car.k_s), float(car.k_sv), 350.0, 50.0
    T = float(design.eps4) / (float(car.omega_s) * float(design.eps2))
    k_t = float(car.k_t)
    # states e (extension), d (damper of the Zener branch), z_u, v_s, v_u; z_s = e + z_u
    c_d = (k_s - k_sv) * T
    import numpy as np

    A = np.zeros((5, 5))
    A[0, 3], A[0, 4] = 1, -1  # e' = v_s - v_u
    A[1, 0], A[1, 1] = (k_s - k_sv) / c_d, -(k_s - k_sv) / c_d  # d' = (k_s-k_sv)(e-d)/c
    A[2, 4] = 1
    force = np.array([-k_sv - (k_s - k_sv), k_s - k_sv, 0, 0, 0])  # spring force on m_s
    A[3] = force / m_s
    A[4] = -force / m_u
    A[4, 2] -= k_t / m_u
    lam = np.linalg.eigvals(A)
    hz = sorted(abs(x) / (2 * np.pi) for x in lam if x.imag > 1e-9)
    body, unit = one("body, f")
    wheel, unit2 = one("wheel hop, f")
    assert unit == unit2 == "Hz"
    assert math.isclose(body, hz[0], rel_tol=2e-4) and math.isclose(wheel, hz[1], rel_tol=2e-4)
    assert one("body, r")[1] == "–"
    for prefix, unit in (
        ("a_w", "m/s²"),
        ("RMS suspension travel", "mm"),
        ("RMS dynamic tyre", "N"),
    ):
        assert one(prefix)[1] == unit


def _visible_boxes(page, selector):
    out = []
    for loc in page.locator(selector).all():
        if loc.is_visible():
            out.append(loc.bounding_box())
    return out


def test_everything_fits_1024_by_768(server, browser):
    page = browser.new_page(viewport={"width": 1024, "height": 768})
    try:
        open_page(page, server.url + "?mode=physical")
        page.wait_for_timeout(1500)
        sizes = page.evaluate(
            "[document.documentElement.scrollWidth, document.documentElement.clientWidth]"
        )
        assert sizes[0] <= sizes[1], sizes
        controls = ".noUi-target, input, select, button, .bk-btn"
        plots = ".bk-Canvas, canvas"
        boxes = _visible_boxes(page, controls)
        assert len(boxes) >= 20
        for sel in (controls, plots):
            for b in _visible_boxes(page, sel):
                assert b["x"] >= -1 and b["x"] + b["width"] <= 1024 + 1, (sel, b)
        # every plot can be reached: four figures drawn (the dB one hidden), each at
        # least 300 px wide
        widths = [b["width"] for b in _visible_boxes(page, ".bk-Canvas")]
        assert len([w for w in widths if w >= 300]) >= 3, widths
    finally:
        page.close()


def test_a_physical_url_round_trips(server, page):
    q = "mode=physical&m_s=400.0&k_t=150000.0&V_20=0.0105&C=1.5e-08&road=C&speed=25.0"
    open_page(page, server.url + "?" + q)
    page.wait_for_timeout(1000)
    got = _query(page)
    want = dict(p.split("=") for p in q.split("&"))
    assert got == want, (got, want)
    car = jaxsusp.QuarterCar(m_s=400.0, k_t=150000.0, V_20=0.0105)
    design = car.design(float(jaxsusp.orifice_resistance(1.5e-8)))
    assert math.isclose(float(text(page, "U")), float(jaxsusp.rms(design).U), rel_tol=1e-6)
    values = _slider_values(page)
    assert _shown(values, "V₂₀").startswith("10.50 L")
    assert "1.50×10⁻⁸ m³/(s·Pa)" in _shown(values, "C")
    # disabled eps sliders look disabled
    faded = page.locator(".noUi-target").first.evaluate(
        "el => getComputedStyle(el.getRootNode().host || el).opacity"
    )
    assert float(faded) < 0.6 or page.locator(".noUi-target[disabled]").count() >= 4


def test_mode_switch_keeps_the_design(server, page):
    start = dict(eps1=0.16, eps2=2.5, eps3=0.25, eps4=0.7)
    open_page(page, server.url + "?" + "&".join(f"{k}={v}" for k, v in start.items()))
    before = {q: text(page, q) for q in ("U", "Phi", "gamma")}
    page.get_by_role("button", name="physical").click()
    t0 = time.perf_counter()
    while _query(page).get("mode") != "physical":
        assert time.perf_counter() - t0 < WAIT_MS / 1e3, page.url
        time.sleep(0.05)
    page.wait_for_timeout(500)
    q = _query(page)
    car = jaxsusp.QuarterCar(
        **{k: float(v) for k, v in q.items() if k not in ("mode", "V_20", "C", "road", "speed")},
        V_20=float(q["V_20"]),
    )
    design = car.design(float(jaxsusp.orifice_resistance(float(q["C"]))))
    for k, v in start.items():
        assert math.isclose(float(getattr(design, k)), v, rel_tol=1e-9), (k, design)
    for name, value in before.items():
        assert math.isclose(float(text(page, name)), float(value), rel_tol=1e-6), name
    # and back: the same design on the eps sliders
    page.get_by_role("button", name="dimensionless").click()
    t0 = time.perf_counter()
    while "eps1" not in _query(page):
        assert time.perf_counter() - t0 < WAIT_MS / 1e3, page.url
        time.sleep(0.05)
    back = {k: float(v) for k, v in _query(page).items() if k.startswith("eps")}
    for k, v in start.items():
        assert math.isclose(back[k], v, rel_tol=1e-9), (k, back)


def test_an_uploaded_spring_table_is_used_and_named(server, page, tmp_path):
    # About 40 CPU s with an empty compilation cache (server, Chromium and this process).
    import numpy as np

    h = np.linspace(0.12, 0.21, 8)
    rows = [f"{x:.4f},{0.02 - 0.08 * (x - 0.165):.6f},{0.0035 + 0.02 * (x - 0.165):.6f}" for x in h]
    csv = tmp_path / "my_spring.csv"
    csv.write_text("height [m],area [m^2],volume [m^3]\n" + "\n".join(rows) + "\n")
    open_page(page, server.url + "?mode=physical")
    before = text(page, "U")
    page.locator("input[type=file]").first.set_input_files(str(csv))
    t0 = time.perf_counter()
    refused = page.get_by_text("not a usable spring")
    while _query(page).get("spring") != "custom":
        assert not refused.count(), refused.first.inner_text()  # fail at once, not at WAIT_MS
        assert time.perf_counter() - t0 < WAIT_MS / 1e3, page.url
        time.sleep(0.05)
    assert _query(page)["spring_name"] == "my_spring.csv"
    page.get_by_text("uploaded, my_spring.csv").first.wait_for(timeout=10_000)
    assert text(page, "U") != before
    from jaxsusp.model import AirSpring

    table = np.loadtxt(csv, delimiter=",", skiprows=1)
    spring = AirSpring.from_table(table[:, 0], table[:, 1], table[:, 2])
    car = jaxsusp.QuarterCar(spring=spring, V_20=0.012)
    want = jaxsusp.rms(car.design(float(jaxsusp.orifice_resistance(5e-9)))).U
    assert math.isclose(float(text(page, "U")), float(want), rel_tol=1e-6)
    # a link with spring=custom names the missing upload
    open_page(page, server.url + "?mode=physical&spring=custom&spring_name=my_spring.csv")
    page.get_by_text("uploaded spring (my_spring.csv)").first.wait_for(timeout=10_000)
