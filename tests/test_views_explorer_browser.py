"""The explorer, served and driven in a real Chromium through Playwright.

Needs the system Chromium (``apt-get install -y chromium``); the tests skip, saying
so, only when no Chromium exists. The server and the browser are tests/browser.py's.
"""

import math
import os
import re
import statistics
import time
from urllib.parse import parse_qs, urlparse

from browser import (
    VIEWPORT,
    WAIT_MS,
    browser,
    import_playwright,
    needs_chromium,
    open_page,
    page,
    server,
    text,
)

import jaxsusp

pytestmark = needs_chromium
sync_api = import_playwright()
__all__ = ["browser", "page", "server"]  # the fixtures these tests use


def _numbers(page):
    return {q: float(text(page, q)) for q in ("U", "Phi", "gamma")}


def _assert_matches_rms(numbers, design):
    exact = jaxsusp.rms(design)
    for q in ("U", "Phi", "gamma"):
        want = float(getattr(exact, q))
        # The page shows 7 significant digits: equal to 5 digits with margin.
        assert math.isclose(numbers[q], want, rel_tol=1e-6), (q, numbers[q], want)
        assert f"{numbers[q]:.5g}" == f"{want:.5g}" or math.isclose(numbers[q], want, rel_tol=5e-7)


def _design_in_url(page):
    q = parse_qs(urlparse(page.url).query)
    return jaxsusp.Design(*(float(q[f"eps{i}"][0]) for i in range(1, 5)))


def test_design_from_the_url_shows_exact_criteria(server, page):
    url, startup = server.url, server.startup_s
    load = open_page(page, url + "?eps1=0.2&eps2=3.7&eps3=0.15&eps4=0.9")
    print(
        f"\nexplorer: server up {startup:.1f} s after start; first page with numbers in {load:.1f} s"
    )
    assert text(page, "eps2") == "3.7"
    _assert_matches_rms(_numbers(page), jaxsusp.Design(0.2, 3.7, 0.15, 0.9))


def _wait_for_change(page, server, q, before, timeout_s=WAIT_MS / 1e3):
    # Python-side polling: the page's elements live in shadow roots, which Playwright
    # locators pierce and document.querySelector does not.
    t0 = time.perf_counter()
    while text(page, q) == before:
        assert time.perf_counter() - t0 < timeout_s, (
            f"{q} stayed {before} for {timeout_s:.0f} s at {page.url}; sliders "
            f"{[_handle(page, i) for i in range(4)]}; server log:\n{server.log_tail()}"
        )
        time.sleep(0.005)


def _handle(page, index):
    """The index-th slider's value as the browser holds it (before the server hears of it)."""
    return page.locator(".noUi-handle").nth(index).get_attribute("aria-valuenow")


def _move_slider(page, server, index, fraction):
    """Click the track of the index-th slider at ``fraction`` of its width; the redraw time (s).

    The click is the test's own input, not the app's behaviour: if the browser's slider
    did not move (the click landed while the page was laying out), click again, up to
    three times. The numbers must then follow the slider, with no second chance.
    """
    before, where = text(page, "U"), _handle(page, index)
    track = page.locator(".noUi-base").nth(index)
    for _ in range(3):
        box = track.bounding_box()
        t0 = time.perf_counter()
        track.click(position={"x": box["width"] * fraction, "y": box["height"] / 2})
        while _handle(page, index) == where and time.perf_counter() - t0 < 10:
            time.sleep(0.005)
        if _handle(page, index) != where:
            break
    else:
        raise AssertionError(f"slider {index} stayed at {where} after 3 clicks at {fraction}")
    _wait_for_change(page, server, "U", before)
    return time.perf_counter() - t0


PROBE = """(el) => {
    // In-page latency: from the pointer press on a slider to the new numbers in the DOM.
    window.__latency = [];
    window.__pressed = null;
    document.addEventListener("pointerdown", () => { window.__pressed = performance.now(); }, true);
    new MutationObserver(() => {
        if (window.__pressed !== null) {
            window.__latency.push(performance.now() - window.__pressed);
            window.__pressed = null;
        }
    }).observe(el.getRootNode(), { childList: true, subtree: true, characterData: true });
}"""


def _wait_for_url(page, name, value):
    t0 = time.perf_counter()
    while parse_qs(urlparse(page.url).query).get(name, [None])[0] != value:
        assert time.perf_counter() - t0 < 30, (page.url, name, value)
        time.sleep(0.01)


def test_slider_moves_the_numbers_and_the_url(server, page, tmp_path):
    url = server.url
    open_page(page, url)
    shown = _numbers(page)
    _move_slider(page, server, 2, 0.35)  # log10(eps2 - 1)
    _wait_for_url(page, "eps2", text(page, "eps2"))
    design = _design_in_url(page)
    assert float(design.eps2) != 5.18
    now = _numbers(page)
    assert now != shown
    _assert_matches_rms(now, design)
    page.evaluate(PROBE, page.locator("[data-q=U]").first.element_handle())
    moves = ((2, 0.6), (3, 0.4), (2, 0.45), (3, 0.6), (2, 0.5), (3, 0.45), (2, 0.55))
    outside = [_move_slider(page, server, i, f) for i, f in moves]
    inside = page.evaluate("window.__latency")
    print(
        f"\nexplorer: slider press to new numbers (warm, {len(inside)} moves): in the page median "
        f"{statistics.median(inside):.0f} ms (min {min(inside):.0f}); seen from Playwright "
        f"median {1e3 * statistics.median(outside):.0f} ms; last server-side redraw "
        f"{text(page, 'redraw_ms')} ms; load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs"
    )
    _wait_for_url(page, "eps2", text(page, "eps2"))
    _wait_for_url(page, "eps4", text(page, "eps4"))
    _assert_matches_rms(_numbers(page), _design_in_url(page))
    sync_api.expect(page.get_by_text("computing the line")).to_have_count(0, timeout=2 * WAIT_MS)
    # The page after the moves renders whole: a PNG of the viewport. Into the test's own
    # folder: the docs' screenshots come from tools/explorer_screenshots.py, never a test.
    shot = tmp_path / "explorer.png"
    page.screenshot(path=str(shot))
    png = shot.read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    width, height = int.from_bytes(png[16:20], "big"), int.from_bytes(png[20:24], "big")
    assert (width, height) == (VIEWPORT["width"], VIEWPORT["height"])


def test_bad_url_shows_the_error_and_keeps_the_last_valid_design(server, page):
    url = server.url
    open_page(page, url + "?eps1=0.15&eps2=0.5&eps3=0.2&eps4=1.8")
    error = page.get_by_text("not a valid design").first
    error.wait_for(timeout=WAIT_MS)
    assert re.search(r"eps2 = 0.5 .*eps2 must be .*> 1", error.inner_text()), error.inner_text()
    _assert_matches_rms(_numbers(page), jaxsusp.Design(0.15, 5.18, 0.2, 1.8))


def test_line_of_minima_button(server, page):
    url = server.url
    open_page(page, url + "?eps1=0.15&eps2=3.0&eps3=0.2&eps4=0.3")
    page.get_by_role("button", name="to the line of minima").click()
    _wait_for_change(page, server, "eps4", "0.3")
    t0 = time.perf_counter()
    while float(_design_in_url(page).eps4) == 0.3:
        assert time.perf_counter() - t0 < 30, page.url
        time.sleep(0.01)
    line = jaxsusp.minima_line(0.15, 0.2, [3.0], "ride")
    assert math.isclose(float(_design_in_url(page).eps4), float(line.eps4[0]), rel_tol=1e-9)
