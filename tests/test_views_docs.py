"""The docs site: built offline with ``mkdocs build --strict``, maths rendered by a local KaTeX.

The build runs in a subprocess into a temporary folder. The rendered pages are then
opened from disk in the system Chromium with every non-file request refused, so the
maths must render without the network.
"""

import html
import importlib.util
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CHROMIUM = "/usr/bin/chromium"
pytest.importorskip("mkdocs", reason="needs the docs extra")
pytest.importorskip("mkdocstrings", reason="needs the docs extra")


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    out = tmp_path_factory.mktemp("site")
    env = {**os.environ, "NO_MKDOCS_2_WARNING": "1"}
    # No network: a proxy that does not exist makes any download fail loudly.
    env.update(http_proxy="http://127.0.0.1:9", https_proxy="http://127.0.0.1:9")
    env.update(HTTP_PROXY="http://127.0.0.1:9", HTTPS_PROXY="http://127.0.0.1:9")
    cmd = [sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(out)]
    res = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]
    return out


def _text(fragment):
    return re.sub(r"\s+", " ", html.unescape(re.sub(r"<[^>]+>", " ", fragment))).strip()


def test_model_page_carries_maths_markup_and_a_local_katex(site):
    page = (site / "model" / "index.html").read_text()
    blocks = re.findall(r'<div class="arithmatex">', page)
    inline = re.findall(r'<span class="arithmatex">', page)
    assert len(blocks) >= 25 and len(inline) >= 50, (len(blocks), len(inline))
    # The scripts and stylesheet are local files of the site, not a CDN.
    for asset in ("assets/katex/katex.min.js", "assets/katex/katex.min.css"):
        assert asset in page
        assert (site / asset).is_file()
    assert not re.search(r'(src|href)="https?://[^"]*(katex|mathjax)', page, re.I)
    # The fonts travel with the script, where the installed Panel ships them (>= 1.11).
    spec = importlib.util.spec_from_file_location(
        "katex_assets", ROOT / "docs/hooks/katex_assets.py"
    )
    hook = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(hook)
    bundled = sorted(p.name for p in (hook.katex_dist() / "fonts").glob("*.woff2"))
    copied = sorted(p.name for p in (site / "assets" / "katex" / "fonts").glob("*.woff2"))
    assert copied == bundled
    import panel

    if tuple(int(x) for x in panel.__version__.split(".")[:2]) >= (1, 11):
        assert len(copied) >= 10


def test_quartercar_api_table_has_types_and_the_right_T_ANR_default(site):
    page = (site / "api-model" / "index.html").read_text()
    rows = [_text(r) for r in re.findall(r"<tr.*?</tr>", page, re.S)]
    t_anr = [r for r in rows if r.startswith("T_ANR ")]
    assert t_anr, "no T_ANR row in the API tables"
    row = t_anr[0]
    assert row.split()[1] == "float", row  # the Type column
    assert row.endswith("293.15"), row  # the Default column, from the signature
    assert "1.185" not in row, row
    rho = [r for r in rows if r.startswith("rho_ANR ")][0]
    assert rho.split()[1] == "float" and rho.endswith("1.185"), rho


def test_nonlinear_page_has_a_table_of_contents(site):
    page = (site / "nonlinear" / "index.html").read_text()
    toc = re.search(r'<nav class="md-nav md-nav--secondary".*?</nav>', page, re.S)
    assert toc is not None
    assert len(re.findall(r'class="md-nav__link"', toc.group(0))) >= 5


def test_gallery_images_open_full_size(site):
    page = (site / "figures" / "index.html").read_text()
    links = re.findall(r'<a href="([^"]+\.png)"><img [^>]*src="([^"]+)"', page)
    assert len(links) >= 5, links
    for href, src in links:
        assert href == src
        assert (site / "figures" / href).resolve().is_file(), href


@pytest.mark.skipif(not os.path.exists(CHROMIUM), reason=f"no Chromium at {CHROMIUM}")
def test_model_page_maths_renders_offline_in_chromium(site):
    sync_api = pytest.importorskip("playwright.sync_api")
    refused = []
    with sync_api.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox"])
        try:
            page = browser.new_page(viewport={"width": 1280, "height": 900})

            def route(r):
                if r.request.url.startswith("file://"):
                    r.continue_()
                else:
                    refused.append(r.request.url)
                    r.abort()

            page.route("**/*", route)
            page.goto((site / "model" / "index.html").as_uri())
            page.wait_for_function("document.querySelectorAll('.arithmatex .katex').length > 0")
            n_math = page.eval_on_selector_all(".arithmatex", "els => els.length")
            n_done = page.eval_on_selector_all(".arithmatex .katex", "els => els.length")
            errors = page.eval_on_selector_all(
                ".katex-error", "els => els.map(e => e.getAttribute('title') || e.textContent)"
            )
            # A code block that runs past the right edge of the text would show as clipped.
            overflow = page.evaluate(
                """() => [...document.querySelectorAll('.md-typeset pre > code')]
                .filter(c => c.scrollWidth > c.clientWidth + 1).length"""
            )
        finally:
            browser.close()
    assert not refused, refused
    assert errors == []
    assert n_done == n_math > 0
    assert overflow == 0


def _headings(site):
    """{id: pages} of every object heading of the API pages."""
    found = {}
    for page in sorted(site.glob("api*/index.html")):
        for name in re.findall(
            r'<h\d id="(jaxsusp[\w.]*)" class="doc doc-heading"', page.read_text()
        ):
            found.setdefault(name, []).append(page.parent.name)
    return found


def _resolve(path):
    """(object, parent) of a dotted path, importing the longest module prefix."""
    parts = path.split(".")
    for i in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:i]))
        except ImportError:
            continue
        parent = None
        for p in parts[i:]:
            if not hasattr(obj, p):  # a dataclass field without a default
                return None, None
            parent, obj = obj, getattr(obj, p)
        return obj, parent
    raise ImportError(path)


def test_api_pages_list_each_public_name_once_at_its_canonical_path(site):
    import inspect

    import jaxsusp

    found = _headings(site)
    assert len(found) > 200, len(found)
    # No heading twice, on one page or across pages.
    assert {k: v for k, v in found.items() if len(v) > 1} == {}
    # Every public function and class of a subpackage is rendered at jaxsusp.<sub>.<name>.
    missing, owners = [], {}
    for sub in ("model", "criteria", "nonlinear", "optimise", "sweeps", "views"):
        mod = importlib.import_module(f"jaxsusp.{sub}")
        for name in getattr(mod, "__all__", dir(mod)):
            obj = getattr(mod, name)
            if name.startswith("_") or inspect.ismodule(obj):
                continue
            if inspect.isclass(obj) or inspect.isfunction(obj):
                owners.setdefault(id(obj), f"jaxsusp.{sub}.{name}")
                if f"jaxsusp.{sub}.{name}" not in found:
                    missing.append(f"jaxsusp.{sub}.{name}")
    assert missing == []
    # No object under a second path (its module's, or the top level's).
    seen = {}
    for path in found:
        obj, parent = _resolve(path)
        if not (inspect.ismodule(parent) and (inspect.isclass(obj) or inspect.isfunction(obj))):
            continue  # modules, constants and class members
        seen.setdefault(id(obj), []).append(path)
        if id(obj) in owners:
            assert path == owners[id(obj)], (path, owners[id(obj)])
    assert {k: v for k, v in seen.items() if len(v) > 1} == {}
    assert jaxsusp.rms is _resolve("jaxsusp.criteria.rms")[0]
