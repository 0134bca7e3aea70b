"""The public API is a contract: every name importable before the restructure still imports.

The lists are the public names of jaxsusp 0.1.0 (the flat layout). A name may be
added; one that disappears fails here. New names of the subpackages are listed too.
"""

import importlib

import pytest

PUBLIC_0_1_0 = {
    "jaxsusp": [
        "Alternatives",
        "ConventionalDesign",
        "ConventionalOptimum",
        "Design",
        "Hardware",
        "LimitFrequencies",
        "MinimaLine",
        "ParetoFront",
        "QuarterCar",
        "RMS",
        "RideHandlingOptimum",
        "SquaredIntegrals",
        "StepResponse",
        "SweepResult",
        "SweepSpec",
        "Transmissibility",
        "alternatives",
        "conductance",
        "conventional_optimum",
        "enable_compilation_cache",
        "hardware",
        "integrals",
        "limit_frequencies",
        "linear",
        "load_spec",
        "load_sweep",
        "minima_line",
        "natural_frequencies",
        "nonlinear",
        "optimise",
        "optimum_locus",
        "orifice_resistance",
        "params",
        "pareto_front",
        "parse_spec",
        "plots",
        "ride_handling_optimum",
        "rms",
        "road",
        "run_spec",
        "squared_integrals",
        "step_response",
        "sweep",
        "sweeping",
        "transmissibility",
    ],
    "jaxsusp.nonlinear": [
        "B_STAR",
        "FrequencyResponse",
        "Harmonic",
        "LinearFrequencyResponse",
        "Orifice",
        "RoadFunction",
        "Simulation",
        "Step",
        "StepResponse",
        "describing_resistance",
        "frequency_response",
        "harmonic",
        "iso6358_flow",
        "linear_frequency_response",
        "secant_resistance",
        "simulate",
        "step",
        "step_response",
        "tangent_resistance",
    ],
    "jaxsusp.road": [
        "CRITERIA",
        "ComfortOptimum",
        "N0",
        "ROAD_CLASSES",
        "RoadResponse",
        "WK_PARAMETERS",
        "comfort_optimum",
        "lyapunov_block",
        "random_road_response",
        "road_criterion",
        "road_psd",
        "road_response",
        "road_velocity_psd",
        "wk_weighting",
    ],
    "jaxsusp.optimise": [
        "Alternatives",
        "CON_TOL",
        "CRITERIA",
        "ConventionalOptimum",
        "GRAD_TOL",
        "MinimaLine",
        "ParetoFront",
        "RideHandlingOptimum",
        "alternatives",
        "conventional_optimum",
        "minima_line",
        "optimum_locus",
        "pareto_front",
        "ride_handling_optimum",
    ],
    "jaxsusp.plots": [
        "CRITERION_FIELD",
        "CRITERION_LABEL",
        "PHI_LABEL",
        "QUANTITY_LABEL",
        "STEP_LABEL",
        "criterion_vs_phi",
        "eps2_eps4_line",
        "frequency_responses",
        "linear_vs_nonlinear",
        "optimum_locus",
        "parameter_effect",
        "ride_handling_crossing",
        "step_panels",
        "three_point_comparison",
        "time_responses",
        "transmissibility_panels",
    ],
    "jaxsusp.sweeping": [
        "DEFAULT_CHUNK_SIZE",
        "EPS",
        "SweepResult",
        "SweepRun",
        "SweepSpec",
        "load_spec",
        "load_sweep",
        "parse_spec",
        "run_spec",
        "sweep",
    ],
    "jaxsusp.figures": [
        "Claim",
        "FigureSpec",
        "HANDLING",
        "HANDLING_POINT1",
        "R",
        "RIDE",
        "RIDE_POINT1",
        "T",
        "claims_table",
        "figure_names",
        "make_figures",
        "paper_claims",
    ],
    "jaxsusp.params": [
        "B_STAR",
        "ConventionalDesign",
        "Design",
        "Hardware",
        "QuarterCar",
        "conductance",
        "hardware",
        "orifice_resistance",
    ],
    "jaxsusp.linear": [
        "CRITERIA_NUMERATORS",
        "LimitFrequencies",
        "StepResponse",
        "Transmissibility",
        "check_design",
        "fields",
        "is_valid",
        "limit_frequencies",
        "natural_frequencies",
        "poly_roots",
        "polyder",
        "polynomials",
        "polyval",
        "sanitise",
        "step_response",
        "transmissibility",
    ],
    "jaxsusp.integrals": [
        "RMS",
        "SquaredIntegrals",
        "rms",
        "squared_integrals",
    ],
}

SUBPACKAGES = {
    "jaxsusp.model": [
        "QuarterCar",
        "Design",
        "ConventionalDesign",
        "hardware",
        "transmissibility",
        "natural_frequencies",
        "limit_frequencies",
        "step_response",
    ],
    "jaxsusp.criteria": [
        "rms",
        "squared_integrals",
        "road_psd",
        "road_response",
        "wk_weighting",
        "lyapunov_block",
    ],
    "jaxsusp.studies": [
        "comfort_optimum",
        "minima_line",
        "pareto_front",
        "alternatives",
        "sweep",
        "run_spec",
    ],
    "jaxsusp.views.figures": ["make_figures", "figure_names", "claims_table"],
    # Added in 0.2.0 (contracts from now on).
    "jaxsusp": [
        "AirSpring",
        "physical_designs",
        "ImplausibleHardwareWarning",
        "ImplausibleSpringWarning",
        "design_hardware",
        "HardwareDesign",
        "PhysicalSweepResult",
    ],
    "jaxsusp.nonlinear": [
        "Contacts",
        "OrificeOptimum",
        "optimum_orifice",
        "RandomRoadResponse",
        "random_road_response",
    ],
}


@pytest.mark.parametrize("module", sorted(PUBLIC_0_1_0))
def test_every_0_1_0_name_still_imports(module):
    mod = importlib.import_module(module)
    missing = [n for n in PUBLIC_0_1_0[module] if not hasattr(mod, n)]
    assert not missing, f"{module} lost public names: {missing}"


@pytest.mark.parametrize("module", sorted(SUBPACKAGES))
def test_subpackages_re_export_their_names(module):
    mod = importlib.import_module(module)
    missing = [n for n in SUBPACKAGES[module] if not hasattr(mod, n)]
    assert not missing, f"{module} does not export {missing}"


def test_top_level_names_are_the_subpackage_objects():
    import jaxsusp
    from jaxsusp import criteria, model, studies

    assert jaxsusp.rms is criteria.rms
    assert jaxsusp.QuarterCar is model.QuarterCar
    assert jaxsusp.road.comfort_optimum is studies.comfort_optimum
    assert jaxsusp.minima_line is studies.minima_line
    assert jaxsusp.optimise.pareto_front is studies.pareto_front
    assert jaxsusp.sweeping.run_spec is studies.run_spec


def test_import_loads_neither_matplotlib_nor_panel():
    # `import jaxsusp` stays light: the plotting and app modules load on first use.
    import subprocess
    import sys

    code = (
        "import sys, jaxsusp\n"
        "assert 'matplotlib' not in sys.modules and 'panel' not in sys.modules\n"
        "assert jaxsusp.plots.criterion_vs_phi and 'matplotlib' in sys.modules\n"
        "from jaxsusp import figures\n"
        "assert figures.make_figures"
    )
    subprocess.run([sys.executable, "-c", code], check=True)
