"""The public API is a contract: each public name imports from its one canonical home.

`PUBLIC` lists the names of 0.2.0 at their canonical paths (a name may be added; one
that disappears fails here). The alias modules of 0.1.0 are gone (CHANGELOG,
"Migration"); renamed names warn for one release (tests/test_package_deprecations.py).
"""

import importlib
import pathlib
import pkgutil
import subprocess
import sys

import pytest

PUBLIC = {
    "jaxsusp": [
        "AirSpring",
        "Alternatives",
        "ConventionalDesign",
        "ConventionalOptimum",
        "Design",
        "HardwareDesign",
        "HardwareSizing",
        "ImplausibleHardwareWarning",
        "ImplausibleSpringWarning",
        "LimitFrequencies",
        "MinimaLine",
        "ParetoFront",
        "PhysicalSweepResult",
        "QuarterCar",
        "RMS",
        "RideHandlingOptimum",
        "SquaredIntegrals",
        "Status",
        "StepResponse",
        "SweepResult",
        "SweepSpec",
        "Transmissibility",
        "alternatives",
        "conductance",
        "conventional_optimum",
        "criteria",
        "design_hardware",
        "enable_compilation_cache",
        "limit_frequencies",
        "load_spec",
        "load_sweep",
        "minima_line",
        "model",
        "natural_frequencies",
        "nonlinear",
        "optimise",
        "optimum_locus",
        "orifice_resistance",
        "pareto_front",
        "parse_spec",
        "physical_designs",
        "ride_handling_optimum",
        "rms",
        "run_spec",
        "size_hardware",
        "squared_integrals",
        "step_response",
        "sweep",
        "transmissibility",
        "views",
    ],
    "jaxsusp.model": [
        "AirSpring",
        "B_STAR",
        "CRITERIA_NUMERATORS",
        "CarDescription",
        "ConventionalDesign",
        "DatasheetFit",
        "Design",
        "HardwareSizing",
        "ImplausibleHardwareWarning",
        "ImplausibleSpringWarning",
        "LimitFrequencies",
        "LinearAirSpring",
        "MAX_VOLUME_RATIO",
        "QuarterCar",
        "StepResponse",
        "TabulatedAirSpring",
        "Transmissibility",
        "VOLUME_SLOPE_RANGE",
        "car_from_mapping",
        "conductance",
        "limit_frequencies",
        "natural_frequencies",
        "orifice_resistance",
        "parse_car",
        "physical_designs",
        "poly_roots",
        "reachable_loads",
        "size_hardware",
        "spring_force",
        "static_height",
        "step_response",
        "transmissibility",
        "volume_check",
    ],
    "jaxsusp.criteria": [
        "N0",
        "RMS",
        "ROAD_CLASSES",
        "ROAD_CRITERIA",
        "RoadResponse",
        "SquaredIntegrals",
        "WK_PARAMETERS",
        "lyapunov_block",
        "rms",
        "road_criterion",
        "road_psd",
        "road_response",
        "road_velocity_psd",
        "squared_integrals",
        "wk_weighting",
    ],
    "jaxsusp.nonlinear": [
        "B_STAR",
        "BandCriterion",
        "Contacts",
        "FrequencyResponse",
        "Harmonic",
        "LinearFrequencyResponse",
        "Orifice",
        "ROAD_SDE_STATE",
        "ROAD_SDE_SUMS",
        "RandomRoadResponse",
        "RoadFunction",
        "RoadSDE",
        "SimulatedStep",
        "Simulation",
        "Step",
        "band_criterion",
        "brownian_increments",
        "describing_resistance",
        "frequency_response",
        "harmonic",
        "integrate_sde",
        "iso6358_flow",
        "linear_frequency_response",
        "road_sde",
        "secant_resistance",
        "simulate",
        "simulate_step",
        "step",
        "tangent_resistance",
    ],
    "jaxsusp.optimise": [
        "Alternatives",
        "CON_TOL",
        "CRITERIA",
        "ComfortOptimum",
        "ConventionalOptimum",
        "GRAD_TOL",
        "HardwareDesign",
        "MinimaLine",
        "Minimum1D",
        "OrificeOptimum",
        "ParetoFront",
        "RideHandlingOptimum",
        "alternatives",
        "comfort_optimum",
        "conventional_optimum",
        "design_hardware",
        "minima_line",
        "minimise_1d",
        "optimum_locus",
        "optimum_orifice",
        "pareto_front",
        "ride_eps4_limit",
        "ride_handling_optimum",
    ],
    "jaxsusp.optimise.newton_kkt": ["KKTSolution", "kkt_residual", "qp_step", "solve"],
    "jaxsusp.sweeps": [
        "AXIS_KINDS",
        "DEFAULT_CHUNK_SIZE",
        "EPS",
        "MODELS",
        "NONLINEAR_CHUNK_SIZE",
        "PhysicalSweepResult",
        "ResponseSweepResult",
        "SPEC_FORMAT",
        "SweepResult",
        "SweepRun",
        "SweepSpec",
        "load_spec",
        "load_sweep",
        "parse_spec",
        "run_spec",
        "spec_names",
        "spec_path",
        "sweep",
    ],
    "jaxsusp.views.plots": [
        "CRITERION_FIELD",
        "CRITERION_LABEL",
        "DisplayFigure",
        "PHI_LABEL",
        "QUANTITY_LABEL",
        "STEP_LABEL",
        "criterion_vs_phi",
        "eps2_eps4_line",
        "magnitude_curves",
        "linear_vs_nonlinear",
        "optimum_locus_panels",
        "parameter_effect",
        "ride_handling_crossing",
        "step_panels",
        "three_point_comparison",
        "time_responses",
        "transmissibility_panels",
    ],
    "jaxsusp.views.figures": [
        "Claim",
        "FIGURES",
        "FigureSpec",
        "HANDLING",
        "HANDLING_POINT1",
        "RIDE",
        "RIDE_POINT1",
        "Studies",
        "claims_table",
        "figure_names",
        "make_figures",
        "paper_claims",
    ],
    "jaxsusp.views.explorer": [
        "Explorer",
        "PhysicalMode",
        "Snapshot",
        "add_parser",
        "app",
        "main",
        "physical_mode",
        "serve",
        "snapshot",
    ],
}

REMOVED_ALIASES = [
    "jaxsusp.explorer",
    "jaxsusp.figures",
    "jaxsusp.integrals",
    "jaxsusp.linear",
    "jaxsusp.params",
    "jaxsusp.plots",
    "jaxsusp.road",
    "jaxsusp.studies",
    "jaxsusp.sweeping",
]


@pytest.mark.parametrize("module", sorted(PUBLIC))
def test_every_public_name_imports_from_its_home(module):
    mod = importlib.import_module(module)
    missing = [n for n in PUBLIC[module] if not hasattr(mod, n)]
    assert not missing, f"{module} lost public names: {missing}"


def test_the_alias_modules_of_0_1_0_are_gone():
    import jaxsusp

    present = {m.name for m in pkgutil.iter_modules(jaxsusp.__path__, "jaxsusp.")}
    assert not present & set(REMOVED_ALIASES)
    assert {"jaxsusp.criteria", "jaxsusp.model", "jaxsusp.optimise"} <= present


def test_top_level_names_are_the_subpackage_objects():
    import jaxsusp
    from jaxsusp import criteria, model, optimise

    assert jaxsusp.rms is criteria.rms
    assert jaxsusp.QuarterCar is model.QuarterCar
    assert jaxsusp.size_hardware is model.size_hardware
    assert jaxsusp.minima_line is optimise.minima_line
    assert jaxsusp.design_hardware is optimise.design_hardware


def test_import_loads_neither_matplotlib_nor_panel_nor_diffrax():
    # `import jaxsusp` stays light: the views and the nonlinear model load on first use.
    code = (
        "import sys, jaxsusp\n"
        "heavy = ('matplotlib', 'panel', 'diffrax')\n"
        "assert not [m for m in heavy if m in sys.modules], [m for m in heavy if m in sys.modules]\n"
        "assert jaxsusp.views.plots.criterion_vs_phi and 'matplotlib' in sys.modules\n"
        "assert 'panel' not in sys.modules\n"
        "assert jaxsusp.nonlinear.simulate and 'diffrax' in sys.modules\n"
        "from jaxsusp.views import figures\n"
        "assert figures.make_figures"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_the_version_has_one_source():
    import tomllib
    from importlib import metadata

    import jaxsusp

    pyproject = pathlib.Path(__file__).resolve().parents[1] / "pyproject.toml"
    declared = tomllib.loads(pyproject.read_text())["project"]["version"]
    assert jaxsusp.__version__ == metadata.version("jaxsusp") == declared


def test_distinct_things_have_distinct_names_across_subpackages():
    # One name, one thing, even without its module; a deprecated old name may stay a release.
    seen = {}
    for module in sorted(PUBLIC):
        mod = importlib.import_module(module)
        for name in PUBLIC[module]:
            obj = getattr(mod, name)
            seen.setdefault(name, {})[id(obj)] = (module, obj)
    clashes = {
        name: sorted(m for m, _ in objs.values())
        for name, objs in seen.items()
        if len(objs) > 1
        and sum(
            not (getattr(o, "__doc__", "") or "").startswith("Deprecated") for _, o in objs.values()
        )
        > 1
    }
    assert not clashes, f"one name for different things: {clashes}"
    # nor one name and its plural (a plot named like the function that computes it)
    live = {
        n
        for n, objs in seen.items()
        if any(
            not (getattr(o, "__doc__", "") or "").startswith("Deprecated") for _, o in objs.values()
        )
    }
    plurals = sorted(n for n in live if n + "s" in live)
    assert not plurals, f"a name and its plural for different things: {plurals}"
