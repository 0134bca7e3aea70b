"""What `jaxsusp figures` writes, and how the figures read.

File kinds and sizes for --format and --dpi; Fig. 2's nonlinear samples at the
linear models' resonances, found independently by a dense NumPy evaluation of
the quarter car's transfer function (docs/model.md §2, §4 written out here, with
the orifice resistances of eq. 21 and of the laminar tangent of ISO 6358); labels
that do not overprint; plain log-axis labels; colourbars for parameter families.
"""

import re
import struct

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.text import Text

import jaxsusp
from jaxsusp.cli import main
from jaxsusp.views import plots
from jaxsusp.views.figures import make_figures
from jaxsusp.views.figures.linear import FIG02_CONDUCTANCES, fig02_frequencies


def _png_size(data):
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    return struct.unpack(">II", data[16:24])


@pytest.mark.parametrize("dpi", [100, 300])
def test_png_has_the_pixels_of_its_dpi(tmp_path, dpi):
    out = tmp_path / "f"
    assert (
        main(["figures", "--out", str(out), "--only", "fig01", "--no-progress", "--dpi", str(dpi)])
        == 0
    )
    (png,) = out.glob("fig01_*.png")
    w, h = _png_size(png.read_bytes())
    assert (w, h) == (round(6.0 * dpi), round(4.2 * dpi))


def test_default_png_is_300_dpi(tmp_path):
    (png, _) = make_figures(tmp_path, only=["fig01"], progress=False)
    assert _png_size(png.read_bytes()) == (1800, 1260)


def test_svg_and_pdf_are_what_they_say(tmp_path):
    out = tmp_path / "svg"
    assert (
        main(["figures", "--out", str(out), "--only", "fig01", "--no-progress", "--format", "svg"])
        == 0
    )
    (svg,) = out.glob("fig01_*")
    assert svg.suffix == ".svg"
    text = svg.read_text()
    assert text.lstrip().startswith("<?xml") and "<svg" in text and len(text) > 20_000
    assert re.search(r'width="432pt" height="302.4pt"', text)  # 6 x 4.2 in
    assert "fig01_linear_frequency_response.svg" in (out / "index.md").read_text()
    (pdf, _) = make_figures(tmp_path / "pdf", only=["fig01"], progress=False, format="pdf")
    data = pdf.read_bytes()
    assert pdf.suffix == ".pdf" and data[:5] == b"%PDF-" and len(data) > 5_000
    assert not list(tmp_path.rglob("*.tmp.*"))


@pytest.mark.parametrize(
    "kw, match",
    [({"format": "jpg"}, "format must be one of png, svg, pdf"), ({"dpi": 0}, "dpi must be")],
)
def test_bad_format_or_dpi_is_refused(tmp_path, kw, match):
    with pytest.raises(ValueError, match=match):
        make_figures(tmp_path, only=["fig01"], progress=False, **kw)
    assert not list(tmp_path.iterdir())


def _numpy_resonances(car, R_F, f):
    """Local maxima of |Z_s/Z|(f) of the linear car, from the raw Table 1 fields, in NumPy."""
    P0 = car.P_A + car.m_s * car.g / 0.01667
    A0, alpha, v, V10, V20 = 0.01667, -0.1138, 0.01686, 0.00292, car.V_20
    k_v1 = car.n * P0 * v * A0 / V10
    k_v12 = car.n * P0 * v * A0 / (V10 + V20)
    k_a = -alpha * (P0 - car.P_A)
    k_s, k_sv = k_v1 + k_a, k_v12 + k_a
    C2 = V20 / (car.n * car.R * car.T_0)
    T = R_F * C2 * k_v12 / k_v1
    s = 2j * np.pi * f
    K = k_sv * (1 + s * T * k_s / k_sv) / (1 + s * T)
    # m_s s² Zs = -K (Zs - Zu);  m_u s² Zu = K (Zs - Zu) + k_t (Z - Zu), solved for Z = 1.
    a11, a12 = car.m_s * s**2 + K, -K
    a21, a22 = -K, car.m_u * s**2 + K + car.k_t
    zs = np.abs((-a12 * car.k_t) / (a11 * a22 - a12 * a21))
    k = np.flatnonzero((zs[1:-1] > zs[:-2]) & (zs[1:-1] >= zs[2:])) + 1
    return f[k]


def test_fig02_samples_every_linear_resonance():
    car = jaxsusp.QuarterCar.paper_table1()
    f_nl, _ = fig02_frequencies(car)
    f = np.linspace(0.3, 8.0, 200_001)
    b_star, a, b = 0.9526, 0.999, 0.3
    phi_a = np.sqrt(1 - ((a - b) / (1 - b)) ** 2)
    found = []
    for C in FIG02_CONDUCTANCES:
        secant = (1 - b_star) / (car.rho_ANR * C)
        tangent = (1 - a) / (C * car.rho_ANR * np.sqrt(car.T_ANR / car.T_0) * phi_a)
        for R_F in (secant, tangent):
            for f_res in _numpy_resonances(car, R_F, f):
                if 0.5 <= f_res <= 8.0:
                    found.append(f_res)
                    near = np.abs(f_nl - f_res).min() / f_res
                    assert near < 0.05, (C, R_F, f_res, f_nl)
    # both body modes the issue names (about 1.3 and 1.6 Hz) are among them
    assert any(1.2 < x < 1.4 for x in found) and any(1.5 < x < 1.75 for x in found), found
    assert len(f_nl) <= 40


@pytest.fixture(scope="module")
def grid():
    return jaxsusp.sweep(
        {"eps2": np.geomspace(1.05, 20.0, 4), "eps4": np.geomspace(0.02, 20.0, 9)},
        {"eps1": 0.15, "eps3": 0.2},
        progress=False,
    )


def _overlaps(a, b):
    return a.x0 < b.x1 and b.x0 < a.x1 and a.y0 < b.y1 and b.y0 < a.y1


def test_close_points_get_labels_that_do_not_overprint(grid):
    # Fig. 6: points 1 and 2 are Δ Φ = 0.066 apart at equal U; 3 lies below.
    pts = {"1": (2.70, 2.39), "2": (2.634, 2.39), "3": (2.66, 1.0)}
    fig = plots.criterion_vs_phi(grid, points=pts)
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    renderer = canvas.get_renderer()
    ax = fig.axes[0]
    texts = [t for t in ax.texts if t.get_text() in pts]
    assert len(texts) == 3
    boxes = [Text.get_window_extent(t, renderer) for t in texts]  # the text, not its leader
    markers = [ln.get_window_extent(renderer) for ln in ax.lines if ln.get_label() in pts]
    assert len(markers) == 3
    for i in range(3):
        for j in range(3):
            if i != j:
                assert not _overlaps(boxes[i], boxes[j]), (i, j)
            assert not _overlaps(boxes[i], markers[j]), (i, j)
    # every point is inside the axes, and so are the line of minima and front
    x0, x1 = ax.get_xlim()
    y0, y1 = ax.get_ylim()
    assert all(x0 < p < x1 and y0 < u < y1 for p, u in pts.values())


def test_family_has_a_colourbar_and_legends_are_readable(grid):
    line = jaxsusp.minima_line(0.15, 0.2, np.geomspace(1.05, 20.0, 16), "ride")
    fig = plots.criterion_vs_phi(grid, line=line, points={"1": (3.0, 2.0)})
    bars = [a for a in fig.axes if a.get_label() == "<colorbar>"]
    assert len(bars) == 1 and "varepsilon_2" in bars[0].get_ylabel()
    leg = fig.axes[0].get_legend()
    labels = [t.get_text() for t in leg.get_texts()]
    assert labels == ["line of minima", "1"]  # no 14 ε2 entries
    assert min(t.get_fontsize() for t in leg.get_texts()) >= 9
    # the whole line of minima is inside the axes: no clipped curve
    x0, x1 = fig.axes[0].get_xlim()
    y0, y1 = fig.axes[0].get_ylim()
    assert x0 < np.nanmin(line.Phi) and np.nanmax(line.Phi) < x1
    assert y0 < np.nanmin(line.U) and np.nanmax(line.U) < y1


def test_log_axes_read_as_plain_numbers_and_points_sit_inside():
    e2 = np.geomspace(1.05, 20.0, 12)
    ride = jaxsusp.minima_line(0.15, 0.2, e2, "ride")
    fig = plots.eps2_eps4_line({"ride": ride}, points={"optimum": (1.08, 0.17)})
    FigureCanvasAgg(fig).draw()
    ax = fig.axes[0]
    labels = [t.get_text() for t in ax.get_xticklabels(minor=True) + ax.get_yticklabels(minor=True)]
    labels += [t.get_text() for t in ax.get_xticklabels() + ax.get_yticklabels()]
    assert not [s for s in labels if "10^" in s or "times" in s or "×" in s], labels
    assert {"2", "5", "10"} <= set(labels)
    x0, x1 = ax.get_xlim()
    assert np.log10(1.08 / x0) > 0.02 * np.log10(x1 / x0)  # not on the left edge


def test_numbers_are_written_with_powers_of_ten():
    from jaxsusp.views.figures import Studies
    from jaxsusp.views.figures.linear import fig01

    labels = [t.get_text() for t in fig01(Studies(quick=True)).axes[0].get_legend().get_texts()]
    assert r"$R_F$ = $8\times10^{6}$" in labels and r"$R_F$ = $2.5\times10^{5}$" in labels
    assert not [s for s in labels if re.search(r"\de[+-]?\d", s)], labels
