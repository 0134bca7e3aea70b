"""Each plot function draws from small computed inputs; `jaxsusp figures` writes every file it lists."""

import re

import jax.numpy as jnp
import numpy as np
import pytest
from matplotlib.figure import Figure

import jaxsusp
from jaxsusp.views import plots
from jaxsusp.views.figures import figure_names


@pytest.fixture(scope="module")
def small():
    grid = jaxsusp.sweep(
        {"eps2": np.geomspace(1.05, 20.0, 3), "eps4": np.geomspace(0.02, 20.0, 7)},
        {"eps1": 0.15, "eps3": 0.2},
        progress=False,
    )
    line = jaxsusp.minima_line(0.15, 0.2, np.geomspace(1.05, 20.0, 32), "ride")
    return grid, line


def _labelled(fig):
    assert isinstance(fig, Figure)
    for ax in fig.axes:
        if ax.get_label() == "<colorbar>":
            assert ax.get_ylabel(), "every colourbar is labelled"
            continue
        assert ax.get_xlabel() and ax.get_ylabel(), "every axis is labelled"


def test_frequency_and_time_plots():
    r = np.linspace(0, 10, 50)
    d = {"a": jaxsusp.Design(0.15, 3.0, 0.2, 1.0), "b": jaxsusp.Design(0.15, 5.0, 0.2, 2.0)}
    tr = {k: jaxsusp.transmissibility(v, r) for k, v in d.items()}
    _labelled(plots.magnitude_curves(r, {k: t.mu for k, t in tr.items()}, title="t"))
    _labelled(plots.transmissibility_panels(r, tr, ("u", "eta", "tau")))
    t = np.linspace(0, 10, 30)
    _labelled(plots.time_responses(t, {k: jaxsusp.step_response(v, t).z_s for k, v in d.items()}))
    steps = {k: jaxsusp.step_response(v, t) for k, v in d.items()}
    _labelled(plots.step_panels(t, steps, ("z_s", "acceleration", "holding_force")))
    _labelled(plots.three_point_comparison(r, tr, "mu", t, steps, "travel"))
    f = np.linspace(0.5, 5, 20)
    car = jaxsusp.QuarterCar.paper_table1()
    lin = {"x": jaxsusp.nonlinear.linear_frequency_response(car, 8e6, f).z_s}
    _labelled(plots.linear_vs_nonlinear(f, lin, f[::4], {"y": np.asarray(lin["x"])[::4]}))


def test_optimisation_plots(small, tmp_path):
    grid, line = small
    _labelled(plots.criterion_vs_phi(grid, line=line, points={"1": (3.0, 2.0)}))
    grid.save(tmp_path / "g.npz")
    _labelled(plots.criterion_vs_phi(str(tmp_path / "g.npz"), criterion="handling", line=line))
    _labelled(plots.eps2_eps4_line({"ride": line}, points={"p": (2.0, 1.0)}))
    _labelled(plots.parameter_effect({"0.2": line}))

    class Opt:
        eps2, eps4, found = jnp.array(3.0), jnp.array(1.0), jnp.array(True)

    _labelled(plots.ride_handling_crossing(line, line, Opt()))

    class Locus:
        eps2, eps4 = jnp.array([2.0, 3.0]), jnp.array([1.0, 1.5])

    _labelled(plots.optimum_locus_panels([0.1, 0.2], Locus()))


def test_criterion_vs_phi_needs_eps2_eps4_axes(tmp_path):
    grid = jaxsusp.sweep(
        {"eps4": np.geomspace(0.1, 1, 3)}, {"eps1": 0.15, "eps2": 3.0, "eps3": 0.2}, progress=False
    )
    with pytest.raises(ValueError, match="axes"):
        plots.criterion_vs_phi(grid)


def test_figure_names_cover_the_paper():
    names = figure_names()
    numbers = {int(re.match(r"fig(\d\d)", n).group(1)) for n in names}
    assert numbers == set(range(1, 15))
    assert all(re.fullmatch(r"fig\d\d[a-z0-9]*_[a-zA-Z0-9_]+\.png", n) for n in names)


@pytest.mark.slow
def test_figures_command_writes_every_listed_file(tmp_path):
    from jaxsusp.cli import main

    out = tmp_path / "figs"
    assert main(["figures", "--out", str(out), "--quick", "--no-progress"]) == 0
    index = (out / "index.md").read_text()
    listed = re.findall(r"\]\((fig[^)]+\.png)\)", index)
    assert listed == figure_names()
    for name in listed:
        data = (out / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000, name
    assert not list(out.glob("*.tmp.png"))


def test_plots_display_themselves_in_a_notebook():
    # IPython calls _repr_png_ on the last expression of a cell, whatever the backend.
    from IPython.core.formatters import PNGFormatter

    fig = plots.magnitude_curves(np.linspace(0, 1, 5), {"a": np.ones(5)})
    png = PNGFormatter()(fig)
    assert png is not None and png[:8] == b"\x89PNG\r\n\x1a\n"
