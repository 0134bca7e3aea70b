"""Mutation testing of the package (model, criteria, sweep store, nonlinear, optimise): a measurement, not a CI step.

Copies the package and the tests to a temporary directory (a snapshot: other people
may be editing the tree meanwhile), then, one mutant at a time, rewrites one file
with one AST mutation and runs a fast test subset against the copy
(``PYTHONPATH`` and the working directory point at it). A mutant is *killed* when
the tests fail (or time out), *survived* when they pass. Prints a table
(file, line, mutation, result) and the score, killed / (killed + survived).

Mutations: comparison flips (< <=, > >=, == !=, is / is not, in / not in),
+/- and * / / swaps, & / | swaps, negations removed, numeric constants tweaked
(0 -> 1, 1 -> 2, c -> 1.5 c), booleans flipped, ``not`` removed, sort / lexsort /
abs / where calls removed (``where(c, a, b) -> a``), and eager ``check_*`` calls
removed.

The nonlinear and optimise subsets are derived from the layout (`derived_subset`): the
doctests of the mutated module and of the modules of its subpackage that import it, then
``tests/test_<sub>_<module>*.py``, then the ``tests/test_<sub>_*.py`` files that use the
public names the module (or a module importing it) exports, at most ``--test-files`` files.

Usage (from the repository root)::

    python tools/mutation.py --max 120 --seed 0          # a sample of 120 mutants
    python tools/mutation.py --list                      # the mutants, no runs
    python tools/mutation.py --files jaxsusp/model/poles.py --max 0   # all of one file
    nice -n 10 python tools/mutation.py --subpackages nonlinear optimise --max 80 --seed 3 \
        --jobs 1 --timeout 300                           # the JAX subpackages, a sample

To re-run the survivors of an earlier run against new tests, keep a copy of its
``jaxsusp/`` and pass ``--package COPY --ids FILE#INDEX ...`` (the indices belong
to that copy). Every mutant runs in a fresh process with ``PYTHONDONTWRITEBYTECODE=1`` (no stale
bytecode), a per-mutant timeout, and a JAX compilation cache shared by all
mutants (``--cache``; unmutated programs compile once).
"""

from __future__ import annotations

import argparse
import ast
import concurrent.futures
import dataclasses
import functools
import os
import queue
import random
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _store(root: Path) -> Path:
    """The sweep store module, wherever the layout puts it (jaxsusp/**/sweeps/store.py)."""
    return next(iter(sorted(root.glob("jaxsusp/**/sweeps/store.py"))))


_STORE = str(_store(ROOT).relative_to(ROOT))

# The fast test subset per source file (first matching prefix wins); -x stops at the
# first failure, so the files that kill most mutants fastest come first. Files that do
# not exist in the snapshot are dropped (so a run on an older snapshot measures the suite
# without them, on the same mutants).
_MM, _MC, _MS = (
    f"tests/test_{n}.py" for n in ("model_polynomials", "criteria_kernels", "sweeps_store")
)
_MODEL_CONTRACTS = [
    "tests/test_package_input_errors.py::" + t
    for t in """test_transmissibility_design test_transmissibility_frequency test_natural_frequencies
    test_natural_frequencies_documented_order test_limit_frequencies test_step_response_design
    test_step_response_time test_conventional_design_fields
    test_closed_orifice_is_a_limit_not_a_design""".split()
]
_RMS = [
    "tests/test_criteria_rms.py::" + t
    for t in """test_reference_triples test_conventional_closed_forms
    test_infinite_range_is_limit_of_finite test_bad_range_raises test_invalid_inside_jit_is_nan""".split()
]
_ROAD = [_MC, "tests/test_package_input_errors.py", "tests/test_criteria_road.py"]
# The spring, loads and car tests (AirSpring tables, levelling, field validation, reprs).
_SPRING = ["tests/test_model_spring.py", "tests/test_model_loads.py"]
_CAR = [
    "tests/test_model_car.py",
    "tests/test_model_spring.py",
    "tests/test_optimise_hardware_design.py",
]
_MODEL = [
    "tests/test_package_properties.py",
    *_MODEL_CONTRACTS,
    "tests/test_model_transfer.py",
    *_RMS[:1],
]
SUBSETS = [
    ("jaxsusp/criteria/road.py", _ROAD),
    ("jaxsusp/criteria/wk.py", _ROAD),
    (
        "jaxsusp/criteria/lyapunov.py",
        [
            _MC,
            "tests/test_package_properties.py::test_lyapunov_block_solves_the_full_equation",
            *_ROAD[2:],
        ],
    ),
    (
        "jaxsusp/criteria/integrals.py",
        [
            _MC,
            "tests/test_package_properties.py::test_log_ratio_integrals_against_numpy",
            "tests/test_package_properties.py::test_rms_positive_finite_and_additive",
            *_RMS,
            "tests/test_package_properties.py",
            "tests/test_package_input_errors.py::test_rms_and_squared_integrals_range",
        ],
    ),
    ("jaxsusp/model/car.py", [_MM, *_CAR, "tests/test_criteria_road.py"]),
    ("jaxsusp/model/spring.py", [_MM, *_SPRING, "tests/test_model_car.py"]),
    ("jaxsusp/model/loads.py", [_MM, *_SPRING[::-1], "tests/test_model_car.py"]),
    ("jaxsusp/model/polynomials.py", [_MM, "tests/test_model_roots.py", *_MODEL]),
    (
        "jaxsusp/model/sizing.py",
        [
            _MM,
            *_CAR,
            "tests/test_package_input_errors.py::test_hardware_arguments",
            "tests/test_package_input_errors.py::test_orifice_resistance_and_conductance_arguments",
        ],
    ),
    # test_chunking_does_not_change_a_bit fails on the unmutated tree (the root finder's
    # fallback batch depends on the chunk): deselected until model/polynomials.py is fixed.
    (
        _STORE,
        [
            _MS,
            "tests/test_sweeps_run.py",
            "tests/test_sweeps_files.py",
            "tests/test_package_cli.py",
            "--deselect=tests/test_sweeps_run.py::test_chunking_does_not_change_a_bit",
        ],
    ),
    (
        "jaxsusp/sweeps/_io.py",
        [_MS, "tests/test_sweeps_no_overwrite.py", "tests/test_sweeps_files.py"],
    ),
    ("jaxsusp/model/", [_MM, *_MODEL]),
]

# nonlinear/ and optimise/: subsets derived from the layout (derived_subset), not listed.
DERIVED = ("jaxsusp/nonlinear/", "jaxsusp/optimise/")
TEST_FILES = 4  # --test-files: at most this many test files per derived subset


def _imports_of(path: Path) -> set[str]:
    """Stems of the sibling modules `path` imports (``from .x import``, ``from . import x``)."""
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.level == 1:
            if node.module:
                out.add(node.module.split(".")[0])
            else:
                out.update(a.name for a in node.names)
    return out


def _exported(pkg: Path, stem: str) -> list[str]:
    """The names the subpackage's ``__init__`` re-exports from module `stem`."""
    init = pkg / "__init__.py"
    names = []
    for node in ast.walk(ast.parse(init.read_text())):
        if isinstance(node, ast.ImportFrom) and node.level == 1 and node.module == stem:
            names += [a.asname or a.name for a in node.names]
    return names


@functools.cache
def derived_subset(rel: str, root: Path) -> list[str]:
    """The fast subset of a nonlinear/ or optimise/ module, from the layout alone.

    1. the doctests of the module and of the sibling modules that import it (nearest first);
    2. ``tests/test_<sub>_<stem>*.py`` (the module's own test files);
    3. the ``tests/test_<sub>_*.py`` files that name a public name exported from the module,
       then from its importers (nearest first), smallest file first (cheapest, roughly).
    Test files that start subprocesses (compile-cache checks) are left out; at most
    `TEST_FILES` test files in all.
    """
    path = root / rel
    pkg, sub = path.parent, path.parent.name
    mods = {p.stem: p for p in pkg.glob("*.py") if p.stem != "__init__"}
    imports = {m: _imports_of(p) for m, p in mods.items()}
    order, frontier = [path.stem], [path.stem]  # breadth-first over importers
    while frontier:
        nxt = [m for m in sorted(mods) if m not in order and set(frontier) & imports[m]]
        order += nxt
        frontier = nxt
    doctests = [str(mods[m].relative_to(root)) for m in order if ">>>" in mods[m].read_text()][:3]
    tests = sorted((root / "tests").glob(f"test_{sub}_*.py"))
    tests = [t for t in tests if "subprocess" not in t.read_text()]
    stem = path.stem.lstrip("_")
    own = [
        t
        for t in tests
        if t.stem == f"test_{sub}_{stem}" or t.stem.startswith(f"test_{sub}_{stem}_")
    ]
    chosen = list(own)
    for m in order:
        names = [n for n in _exported(pkg, m) if len(n) > 3]
        if not names:
            continue
        pattern = re.compile(r"\b(" + "|".join(map(re.escape, names)) + r")\b")
        hits = [(len(pattern.findall(t.read_text())), t) for t in tests if t not in chosen]
        chosen += [t for n, t in sorted(hits, key=lambda h: (h[1].stat().st_size, h[1].name)) if n]
    return doctests + [str(t.relative_to(root)) for t in chosen[:TEST_FILES]]


CALLS_REMOVED = {"sort", "lexsort", "abs", "where", "sort_complex", "argsort"}


def _ids(path, names):
    return [f"{path}::{n}" for n in names.split()]


_P, _C, _I, _R = (
    f"tests/test_{n}.py"
    for n in ("package_properties", "package_input_errors", "criteria_rms", "criteria_road")
)
# --quick: the few most discriminating tests per file, for a loaded machine.
_ROOTS = "tests/test_model_roots.py"
# The model subset: the root finder against numpy, the property tests, and the entry-point
# contracts of tests/test_package_input_errors.py (eager ValueError, NaN under jit), ~15 s in all.
_POLY = (
    [_MM, _ROOTS]
    + _ids(
        _P,
        "test_poles_stable_sorted_and_the_roots_of_q test_transmissibility_against_the_polynomials",
    )
    + _ids(_I, "test_reference_triples")
    + [_C]
    + _ids(_P, "test_step_response_initial_and_final_values")
)
QUICK = [
    (
        "jaxsusp/criteria/integrals.py",
        [_MC]
        + _ids(_P, "test_log_ratio_integrals_against_numpy test_rms_positive_finite_and_additive")
        + _ids(_I, "test_reference_triples test_conventional_closed_forms")
        + _ids(_I, "test_infinite_range_is_limit_of_finite test_invalid_inside_jit_is_nan")
        + [_C],
    ),
    (
        "jaxsusp/criteria/",
        [_MC, _C]
        + _ids(_P, "test_lyapunov_block_solves_the_full_equation")
        + _ids(
            _R, "test_psd_conventions test_wk_matches_iso2631_table3 test_lyapunov_matches_quad"
        ),
    ),
    # The car, spring and loads tests: field validation, reprs, tables, levelling.
    ("jaxsusp/model/car.py", [_MM, *_CAR, _SPRING[1], _C]),
    ("jaxsusp/model/spring.py", [_MM, *_SPRING, "tests/test_model_car.py"]),
    ("jaxsusp/model/loads.py", [_MM, *_SPRING[::-1]]),
    ("jaxsusp/model/sizing.py", [_MM, *_CAR, _C]),
    ("jaxsusp/model/", _POLY),
    (
        _STORE,
        [_MS, "tests/test_sweeps_files.py"]
        + _ids(
            "tests/test_sweeps_run.py",
            "test_save_load_round_trip test_metadata_keys "
            "test_run_spec_resume_loads_chunks_and_recomputes_only_the_rest "
            "test_checkpoint_of_another_spec_or_chunk_size_is_refused",
        ),
    ),
    ("jaxsusp/sweeps/_io.py", [_MS, "tests/test_sweeps_no_overwrite.py"]),
]


_PAIRS = [
    (ast.Lt, ast.LtE, "<", "<="),
    (ast.Gt, ast.GtE, ">", ">="),
    (ast.Eq, ast.NotEq, "==", "!="),
    (ast.Is, ast.IsNot, "is", "is not"),
    (ast.In, ast.NotIn, "in", "not in"),
    (ast.Add, ast.Sub, "+", "-"),
    (ast.Mult, ast.Div, "*", "/"),
    (ast.BitAnd, ast.BitOr, "&", "|"),
    (ast.And, ast.Or, "and", "or"),
]
SWAPS = {**{a: b for a, b, _, _ in _PAIRS}, **{b: a for a, b, _, _ in _PAIRS}}
SYMBOL = {**{a: x for a, _, x, _ in _PAIRS}, **{b: y for _, b, _, y in _PAIRS}}


@dataclasses.dataclass
class Mutant:
    file: str  # relative to the repository root
    index: int  # which candidate site, in ast.walk order of the parsed file
    variant: int  # which mutation of that site
    line: int
    description: str
    result: str = ""
    seconds: float = 0.0
    detail: str = ""


# ------------------------------------------------------------------ finding sites


def _docstring_nodes(tree) -> set[int]:
    """ids of string constants that are docstrings, and of every node inside annotations."""
    skip = set()
    for node in ast.walk(tree):
        body = getattr(node, "body", None)
        if isinstance(body, list) and body and isinstance(body[0], ast.Expr):
            if isinstance(body[0].value, ast.Constant) and isinstance(body[0].value.value, str):
                skip.add(id(body[0].value))
        for ann in (getattr(node, "annotation", None), getattr(node, "returns", None)):
            if ann is not None:
                skip.update(id(n) for n in ast.walk(ann))
        if isinstance(node, ast.JoinedStr):
            skip.update(id(n) for n in ast.walk(node))
    return skip


def _call_name(node) -> str:
    f = node.func
    return f.attr if isinstance(f, ast.Attribute) else getattr(f, "id", "")


def _variants(node) -> list[str]:
    """Descriptions of the mutations of one node (empty: not a site)."""
    if isinstance(node, ast.Compare) and len(node.ops) == 1 and type(node.ops[0]) in SWAPS:
        op = type(node.ops[0])
        return [f"{SYMBOL[op]} -> {SYMBOL[SWAPS[op]]}"]
    if isinstance(node, (ast.BinOp, ast.AugAssign)) and type(node.op) in SWAPS:
        op = type(node.op)
        return [f"{SYMBOL[op]} -> {SYMBOL[SWAPS[op]]}"]
    if isinstance(node, ast.BoolOp) and type(node.op) in SWAPS:
        op = type(node.op)
        return [f"{SYMBOL[op]} -> {SYMBOL[SWAPS[op]]}"]
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
        return ["-x -> x"]
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.Not):
        return ["not x -> x"]
    if isinstance(node, ast.Constant) and isinstance(node.value, bool):
        return [f"{node.value} -> {not node.value}"]
    if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)):
        return [f"{node.value!r} -> {_tweak(node.value)!r}"]
    if isinstance(node, ast.Call) and _call_name(node) in CALLS_REMOVED and node.args:
        name = _call_name(node)
        return [f"{name}(c, a, b) -> a" if name == "where" else f"{name}(x, ...) -> x"]
    if isinstance(node, ast.Subscript) and isinstance(node.slice, ast.Call):
        if _call_name(node.slice) in {"lexsort", "argsort"}:
            return [f"x[{_call_name(node.slice)}(...)] -> x"]
    if isinstance(node, ast.Expr) and isinstance(node.value, ast.Call):
        if _call_name(node.value).lstrip("_").startswith("check"):
            return [f"{_call_name(node.value)}(...) removed"]
    return []


def _tweak(c):
    if isinstance(c, int):
        return c + 1
    if c == 0.0:
        return 1.0
    if c == 1.0:
        return 2.0
    return c * 1.5


def sites(path: Path, rel: str) -> list[Mutant]:
    tree = ast.parse(path.read_text())
    skip = _docstring_nodes(tree)
    out = []
    for i, node in enumerate(ast.walk(tree)):
        if id(node) in skip:
            continue
        for v, desc in enumerate(_variants(node)):
            out.append(Mutant(rel, i, v, getattr(node, "lineno", 0), desc))
    return out


# ------------------------------------------------------------------ applying one


def _mutate(node):
    """The mutated replacement of `node` (a new node, or the node changed in place)."""
    if isinstance(node, ast.Compare):
        node.ops = [SWAPS[type(node.ops[0])]()]
        return node
    if isinstance(node, (ast.BinOp, ast.AugAssign, ast.BoolOp)):
        node.op = SWAPS[type(node.op)]()
        return node
    if isinstance(node, ast.UnaryOp):
        return node.operand
    if isinstance(node, ast.Constant):
        node.value = (not node.value) if isinstance(node.value, bool) else _tweak(node.value)
        return node
    if isinstance(node, ast.Call):
        # where(c, a, b) -> a drops the guard; sort(x) / abs(x) -> x.
        return node.args[1] if _call_name(node) == "where" and len(node.args) > 1 else node.args[0]
    if isinstance(node, ast.Subscript):
        return node.value
    if isinstance(node, ast.Expr):
        return ast.Pass()
    raise AssertionError(type(node))


class _Replace(ast.NodeTransformer):
    def __init__(self, target):
        self.target = target

    def generic_visit(self, node):
        if node is self.target:
            return _mutate(node)
        return super().generic_visit(node)


def mutated_source(source: str, index: int) -> str:
    tree = ast.parse(source)
    target = list(ast.walk(tree))[index]
    tree = _Replace(target).visit(tree)
    return ast.unparse(ast.fix_missing_locations(tree))


# ------------------------------------------------------------------ running


FIRST: list[str] = []  # --tests: run before every subset
MARKER = ""  # --marker: pytest -m expression (default: pyproject's "not slow")
QUICK_MODE = False


def subset_for(rel: str, root: Path) -> list[str]:
    return FIRST + [t for t in _subset(rel, root) if t not in FIRST]


def _subset(rel: str, root: Path) -> list[str]:
    if rel.startswith(DERIVED):
        return list(derived_subset(rel, root))
    for prefix, tests in QUICK if QUICK_MODE else SUBSETS:
        if rel.startswith(prefix):
            return [t for t in tests if t.startswith("-") or (root / t.split("::")[0]).exists()]
    return ["tests/test_package_input_errors.py", "tests/test_package_properties.py"]


def run_tests(
    copy_root: Path,
    tests: list[str],
    timeout: float,
    cache: Path,
    k: str | None,
    first: bool = True,
    extra: tuple = (),
):
    """Run pytest on `tests` in `copy_root`: (result, seconds, the first FAILED/ERROR line),
    or with ``first=False`` (no -x) every FAILED/ERROR line, as a list."""
    env = dict(os.environ)
    env.update(
        PYTHONPATH=str(copy_root),
        PYTHONDONTWRITEBYTECODE="1",
        JAXSUSP_CACHE_DIR=str(cache),
        TF_CPP_MIN_LOG_LEVEL="3",
    )
    cmd = [sys.executable, "-m", "pytest", "-q", "-n", "0", "-p", "no:cacheprovider"]
    cmd += ["-x"] if first else []
    cmd += ["--timeout", str(int(timeout)), *extra, *tests]
    if k:
        cmd += ["-k", k]
    if MARKER:
        cmd += ["-m", MARKER]
    t0 = time.perf_counter()
    try:
        p = subprocess.run(
            cmd, cwd=copy_root, env=env, capture_output=True, text=True, timeout=timeout + 30
        )
    except subprocess.TimeoutExpired:
        return "timeout", time.perf_counter() - t0, ""
    dt = time.perf_counter() - t0
    tail = [ln for ln in p.stdout.splitlines() if ln.startswith(("FAILED", "ERROR"))]
    if not first:
        return ("passed" if p.returncode == 0 else "failed"), time.perf_counter() - t0, tail
    tail = tail[:1]
    if p.returncode == 0:
        return "passed", dt, ""
    if p.returncode == 5:
        return "no tests", dt, ""
    return "failed", dt, tail[0] if tail else p.stdout.strip().splitlines()[-1:]


def snapshot(dest: Path, package: Path | None = None) -> None:
    """Copy the package (from `package` if given), the tests and the pytest configuration."""
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc", ".hypothesis")
    shutil.copytree(package or ROOT / "jaxsusp", dest / "jaxsusp", ignore=ignore)
    shutil.copytree(ROOT / "tests", dest / "tests", ignore=ignore)
    shutil.copy2(ROOT / "pyproject.toml", dest / "pyproject.toml")


SUBPACKAGES = ("model", "criteria", "store", "nonlinear", "optimise")


def target_files(root: Path, only: list[str] | None, subpackages=SUBPACKAGES) -> list[str]:
    """The source files to mutate: `only`, or every module of `subpackages` sorted by path,
    then the sweep store ("store") last (the order the sample of --seed draws from)."""
    if only:
        return only
    files = sorted(
        str(p.relative_to(root))
        for sub in subpackages
        if sub != "store"
        for p in (root / "jaxsusp" / sub).glob("*.py")
        if p.name != "__init__.py"
    )
    if "store" in subpackages:
        files.append(str(_store(root).relative_to(root)))
    return files


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--max", type=int, default=120, help="sample this many mutants (0: all)")
    ap.add_argument("--seed", type=int, default=0, help="seed of the sample")
    ap.add_argument("--files", nargs="*", help="only these source files (repository paths)")
    ap.add_argument(
        "--subpackages",
        nargs="*",
        choices=SUBPACKAGES,
        default=list(SUBPACKAGES),
        help="mutate these (store: the sweep store); the model/criteria/store run of the "
        "README used model criteria store",
    )
    ap.add_argument("--test-files", type=int, default=4, help="test files per derived subset")
    ap.add_argument(
        "--stop-after",
        type=float,
        default=0.0,
        help="start no mutant after this many seconds (0: no limit); the rest is 'not run'",
    )
    ap.add_argument("--timeout", type=float, default=600.0, help="seconds per mutant")
    ap.add_argument(
        "--baseline-timeout", type=float, default=3600.0, help="seconds per baseline run"
    )
    ap.add_argument("--cache", type=Path, default=Path.home() / ".cache/jaxsusp/mutation-xla")
    ap.add_argument("-k", default=None, help="pytest -k expression for every run")
    ap.add_argument("--marker", default="", help='pytest -m expression, e.g. "slow or not slow"')
    ap.add_argument(
        "--ids", nargs="*", help="only these mutants, as printed: FILE#INDEX, run in this order"
    )
    ap.add_argument("--list", action="store_true", help="list the sampled mutants; run nothing")
    ap.add_argument("--jobs", type=int, default=1, help="mutants run at once (copies of the tree)")
    ap.add_argument(
        "--package", type=Path, help="mutate this copy of jaxsusp/ (to re-run the same mutants)"
    )
    ap.add_argument(
        "--skip-baseline",
        nargs="*",
        default=[],
        help="source files whose subset's baseline is not run (it just passed on this --package)",
    )
    ap.add_argument(
        "--baseline",
        choices=("before", "after"),
        default="before",
        help="before: run every subset on the unmutated tree first; after: run only the "
        "tests that killed a mutant, on the unmutated tree, once the mutants are done "
        "(a kill by a test that fails there too is void: not scored)",
    )
    ap.add_argument(
        "--one-baseline",
        action="store_true",
        help="run the baselines of all subsets as one pytest run of their union",
    )
    ap.add_argument("--tests", nargs="*", help="run these tests first, before each file's subset")
    ap.add_argument("--quick", action="store_true", help="the QUICK subsets (a loaded machine)")
    ap.add_argument("--keep", action="store_true", help="keep the temporary copy")
    args = ap.parse_args(argv)
    FIRST[:] = args.tests or []
    global QUICK_MODE, TEST_FILES, MARKER
    MARKER = args.marker
    QUICK_MODE = args.quick
    TEST_FILES = args.test_files

    tmp = Path(tempfile.mkdtemp(prefix="jaxsusp-mutation-"))
    work = tmp / "tree"
    snapshot(work, args.package)
    pristine = {}
    mutants = []
    for rel in target_files(work, args.files, args.subpackages):
        pristine[rel] = (work / rel).read_text()
        mutants += sites(work / rel, rel)
    total = len(mutants)
    if args.ids:
        # In the order given (a resumed sample keeps its drawn order, so a run cut short
        # by --stop-after is still a uniform subsample).
        by_id = {}
        for m in mutants:
            by_id.setdefault(f"{m.file}#{m.index}", []).append(m)
        mutants = [m for i in dict.fromkeys(args.ids) for m in by_id.get(i, [])]
    elif args.max and args.max < total:
        # Run in the sampled (random) order: a run cut short by --stop-after is still a
        # uniform sample of the sites, of the size that ran.
        mutants = random.Random(args.seed).sample(mutants, args.max)
    print(f"snapshot: {work}; {total} mutants in {len(pristine)} files, running {len(mutants)}")
    if args.list:
        for m in mutants:
            print(f"{m.file}#{m.index} line {m.line}: {m.description}")
        for group in sorted({tuple(subset_for(m.file, work)) for m in mutants}):
            print("subset:", " ".join(group))
        shutil.rmtree(tmp, ignore_errors=True)
        return 0

    args.cache.mkdir(parents=True, exist_ok=True)
    code, seconds = run_all(mutants, pristine, work, tmp, args)
    if code == 0:
        report(mutants, seconds)
    if not args.keep:
        shutil.rmtree(tmp, ignore_errors=True)
    return code


def run_all(mutants, pristine, work, tmp, args):
    """Baselines of every test subset used, then every mutant; (exit code, seconds of mutants)."""
    trees = [work] + [tmp / f"tree{j}" for j in range(1, args.jobs)]
    for t in trees[1:]:
        shutil.copytree(work, t)
    free = queue.Queue()
    for t in trees:
        free.put(t)

    def baseline(tests):
        tree = free.get()
        try:
            return run_tests(tree, list(tests), args.baseline_timeout, args.cache, args.k)
        finally:
            free.put(tree)

    def one(m):
        if args.stop_after and time.perf_counter() - t_start > args.stop_after:
            m.result = "not run"
            return m
        tree = free.get()
        try:
            (tree / m.file).write_text(mutated_source(pristine[m.file], m.index))
            try:
                res, m.seconds, m.detail = run_tests(
                    tree, subset_for(m.file, tree), args.timeout, args.cache, args.k
                )
            finally:
                (tree / m.file).write_text(pristine[m.file])
        finally:
            free.put(tree)
        m.result = "survived" if res in ("passed", "no tests") else "killed"
        if res == "timeout":
            m.detail = "timeout"
        return m

    t_start = time.perf_counter()
    skip = {tuple(subset_for(f, work)) for f in args.skip_baseline}
    groups = sorted({tuple(subset_for(m.file, work)) for m in mutants} - skip)
    if args.baseline == "after":
        groups = []
    if args.one_baseline and groups:
        # One process for the union of the subsets (each test once; the subsets' test
        # files overlap a lot): a pass of the union is a pass of every subset.
        union = list(dict.fromkeys(t for g in groups for t in g))
        groups = [tuple(union)]
    with concurrent.futures.ThreadPoolExecutor(args.jobs) as pool:
        for tests, (res, dt, detail) in zip(groups, pool.map(baseline, groups)):
            print(f"baseline {' '.join(tests)}: {res} in {dt:.0f} s {detail}", flush=True)
            if res != "passed":
                print("the unmutated tree fails its tests; no score", file=sys.stderr)
                return 2, 0.0
        t_start = time.perf_counter()  # read by one() for --stop-after
        for n, m in enumerate(pool.map(one, mutants), 1):
            print(
                f"[{n}/{len(mutants)}] {m.file}#{m.index} line {m.line} {m.description}: "
                f"{m.result} ({m.seconds:.0f} s) {m.detail}",
                flush=True,
            )
    seconds = time.perf_counter() - t_start
    if args.baseline == "after":
        void_killers(mutants, work, args)
    return 0, seconds


def _node(line) -> str:
    """The node id of a pytest summary line ``FAILED id - message`` / ``ERROR id``."""
    line = line[0] if isinstance(line, list) and line else line
    if not isinstance(line, str) or not line.startswith(("FAILED ", "ERROR ")):
        return ""
    return line.split(" ", 1)[1].split(" - ", 1)[0].strip()


def void_killers(mutants, work, args) -> None:
    """Run the tests that killed mutants on the unmutated tree (collection errors: collect
    the file); a mutant killed by a test that fails there too is 'void'."""
    killers = sorted({_node(m.detail) for m in mutants if m.result == "killed"} - {""})
    tests = [t for t in killers if "::" in t]
    files = [t for t in killers if "::" not in t]
    bad = set()
    for ids, extra in ((tests, ()), (files, ("--collect-only",))):
        if not ids:
            continue
        res, dt, lines = run_tests(
            work, ids, args.baseline_timeout, args.cache, args.k, first=False, extra=extra
        )
        bad |= {_node(ln) for ln in lines}
        print(
            f"baseline after, {len(ids)} killing tests{' (collect)' * bool(extra)}: "
            f"{res} in {dt:.0f} s; failing unmutated: {sorted(bad) or 'none'}",
            flush=True,
        )
    for m in mutants:
        if m.result == "killed" and _node(m.detail) in bad:
            m.result = "void"


def report(mutants: list[Mutant], seconds: float) -> None:
    print()
    print("| file | line | mutation | result |")
    print("|---|---|---|---|")
    for m in sorted(mutants, key=lambda m: (m.file, m.line, m.index)):
        print(f"| {m.file} | {m.line} | `{m.description}` | {m.result} |")
    not_run = sum(m.result == "not run" for m in mutants)
    void = sum(m.result == "void" for m in mutants)
    timeouts = sum(m.detail == "timeout" for m in mutants)
    mutants = [m for m in mutants if m.result not in ("not run", "void")]
    killed = sum(m.result == "killed" for m in mutants)
    print()
    by_file = {}
    for m in sorted(mutants, key=lambda m: m.file):
        k, t = by_file.get(m.file, (0, 0))
        by_file[m.file] = (k + (m.result == "killed"), t + 1)
    for f, (k, t) in by_file.items():
        print(f"{f}: {k}/{t} killed")
    score = 100.0 * killed / max(len(mutants), 1)
    print(f"score: {killed}/{len(mutants)} killed = {score:.1f} % ({seconds / 60:.1f} min)")
    print(
        f"of the killed, {timeouts} by the timeout; {not_run} not run (--stop-after); "
        f"{void} void (killed by a test failing unmutated too)"
    )


if __name__ == "__main__":
    sys.exit(main())
