"""The ``jaxsusp`` command line: one argparse subcommand per task.

Subcommands are the table `COMMANDS` of (name, add_parser) pairs. To add one,
write ``_add_NAME_parser(subparsers)``, which creates its parser and sets
``func`` (a function of the parsed args returning an exit status) with
``set_defaults``, and append ``("NAME", _add_NAME_parser)`` to `COMMANDS`
(or call `register`).

Examples
--------
    $ jaxsusp sweep ride -o ride.npz
    $ jaxsusp sweep dense_4d -o dense_4d.zarr --workers 2
    $ jaxsusp sweep si_reservoir -o si_reservoir.zarr
    $ jaxsusp figures --out figures/
    $ jaxsusp explore --port 5006
"""

from __future__ import annotations

import argparse
import contextlib
import logging
import signal
import sys
import threading
import warnings
from collections.abc import Callable


def _sweep_epilog() -> str:
    from .sweeps import SPEC_FORMAT, spec_names

    return (
        f"SPEC is a TOML file or the name of a shipped spec: {', '.join(spec_names())}.\n\n"
        f"{SPEC_FORMAT}\n"
        "Output: OUT.npz is written whole at the end (checkpoints in OUT.npz.ckpt/);\n"
        "OUT.zarr is written chunk by chunk, in-process or by Dask workers (--workers N\n"
        "starts a local cluster, --scheduler tcp://HOST:PORT uses a running one), and\n"
        "opens with xarray.open_zarr. After an interruption rerun with --resume: only\n"
        "the missing chunks are computed, and the result is bit for bit the same.\n"
        "An existing OUT is never replaced unless --overwrite is given; then the new\n"
        "result is built beside it (OUT.npz.ckpt/, OUT.zarr.partial/) and replaces it\n"
        "only once complete."
    )


def _add_sweep_parser(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "sweep",
        help=(
            "evaluate a sweep spec (U, Phi, gamma over eps1-eps4 or over hardware in SI "
            "units, or nonlinear responses) into .npz or .zarr"
        ),
        description=(
            "Evaluate the outputs on the outer product of the axes of SPEC and write "
            "OUT.npz atomically or OUT.zarr chunk by chunk."
        ),
        epilog=_sweep_epilog(),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("spec", metavar="SPEC", help="a TOML spec file, or a shipped spec's name")
    p.add_argument(
        "-o", "--output", required=True, metavar="OUT", help="output: OUT.npz or OUT.zarr"
    )
    p.add_argument(
        "--resume",
        action="store_true",
        help="continue the checkpoint or store of an interrupted run",
    )
    p.add_argument(
        "--overwrite",
        action="store_true",
        help="replace an existing OUT, once the new result is complete (never before)",
    )
    p.add_argument(
        "--chunk-size",
        type=int,
        default=None,
        metavar="N",
        help="designs per chunk (default 32768 linear, 256 nonlinear; on --resume, the saved one)",
    )
    where = p.add_mutually_exclusive_group()
    where.add_argument(
        "--scheduler", metavar="ADDRESS", help="Dask scheduler address, e.g. tcp://host:8786"
    )
    where.add_argument(
        "--workers", type=int, metavar="N", help="start a local Dask cluster of N workers"
    )
    p.add_argument("--no-progress", action="store_true", help="do not show a progress bar")
    p.set_defaults(func=_cmd_sweep)
    return p


def _summary(run) -> None:
    r = run.result
    shape = " x ".join(f"{r.coords[a].size} {a}" for a in r.axes) or "a single design"
    n = 1
    for a in r.axes:
        n *= r.coords[a].size
    rate = run.computed_designs / run.seconds if run.seconds > 0 else float("inf")
    print(f"designs     {n:,} ({shape})")
    print(
        f"chunks      {run.n_chunks} of {run.chunk_size:,} designs"
        + (f", {run.resumed_chunks} resumed from checkpoint" if run.resumed_chunks else "")
    )
    print(f"time        {run.seconds:.2f} s ({rate:,.0f} designs/s computed)")
    if run.nonfinite >= 0:
        print(f"non-finite  {run.nonfinite:,}")
    print(f"output      {run.path}")


@contextlib.contextmanager
def _signals_interrupt():
    """SIGINT and SIGTERM raise KeyboardInterrupt (named by the signal) in the main thread;
    once one has, both are ignored while the run stops and says what it saved."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def stop(signum, frame):
        for s in (signal.SIGINT, signal.SIGTERM):
            signal.signal(s, signal.SIG_IGN)
        raise KeyboardInterrupt(signal.Signals(signum).name)

    old = {s: signal.signal(s, stop) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for s, handler in old.items():
            signal.signal(s, handler)


def _quiet_dropped_io() -> None:
    """Silence what an interrupt inside Zarr's asyncio I/O leaves behind.

    The coroutines and tasks Zarr had started but not finished are dropped with the
    traceback, and Python would report each on stderr when it is collected ("coroutine
    ... was never awaited", asyncio's "Task was destroyed but it is pending!"). The store
    is already consistent (only whole chunks are marked saved), so those lines are noise
    beside the one line that says what was saved.
    """
    warnings.filterwarnings(
        "ignore", message="coroutine .* was never awaited", category=RuntimeWarning
    )
    logging.getLogger("asyncio").setLevel(logging.CRITICAL)


def _cmd_sweep(args) -> int:
    from .sweeps import SweepInterrupted, load_spec, run_spec

    try:
        with _signals_interrupt():
            spec = load_spec(args.spec)
            run = run_spec(
                spec,
                args.output,
                resume=args.resume,
                chunk_size=args.chunk_size,
                progress=not args.no_progress,
                scheduler=args.scheduler,
                workers=args.workers,
                overwrite=args.overwrite,
            )
    except (ValueError, OSError) as err:
        print(f"jaxsusp sweep: error: {err}", file=sys.stderr)
        return 2
    except SweepInterrupted as err:
        _quiet_dropped_io()
        print(
            f"jaxsusp sweep: interrupted ({err.signal}): {err.saved} of {err.n_chunks} chunks "
            f"are saved in {err.where}; resume with: {_resume_command(args)}",
            file=sys.stderr,
        )
        return 130
    except KeyboardInterrupt as err:
        _quiet_dropped_io()
        print(
            f"jaxsusp sweep: interrupted ({err or 'SIGINT'}) before any chunk was computed",
            file=sys.stderr,
        )
        return 130
    _summary(run)
    return 0


def _resume_command(args) -> str:
    """The command line that continues the interrupted sweep of ``args``."""
    import shlex

    words = ["jaxsusp", "sweep", args.spec, "-o", args.output, "--resume"]
    if args.overwrite:
        words.append("--overwrite")
    if args.scheduler is not None:
        words += ["--scheduler", args.scheduler]
    if args.workers is not None:
        words += ["--workers", str(args.workers)]
    return shlex.join(words)


def _add_figures_parser(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "figures",
        help="regenerate the paper's figures (Figs. 1-14) from computed data",
        description=(
            "Compute and draw every figure of the paper that the model can make, as "
            "DIR/figNN_<what>.png, and list them in DIR/index.md."
        ),
    )
    p.add_argument("--out", required=True, metavar="DIR", help="output directory")
    p.add_argument("--quick", action="store_true", help="coarser grids (for a fast look)")
    p.add_argument(
        "--only", nargs="*", metavar="PREFIX", help="only the figures whose names start so"
    )
    p.add_argument("--no-progress", action="store_true", help="do not show a progress bar")
    p.add_argument(
        "--dpi", type=float, default=300, metavar="N", help="resolution, dots per inch (300)"
    )
    p.add_argument(
        "--format", choices=("png", "svg", "pdf"), default="png", help="file format (png)"
    )
    p.add_argument(
        "--overwrite",
        action="store_true",
        help="replace figures that exist in DIR (each once the whole set is drawn)",
    )
    p.add_argument(
        "--claims",
        action="store_true",
        help="also print the paper's numeric claims beside what jaxsusp computes (Markdown)",
    )
    p.set_defaults(func=_cmd_figures)
    return p


def _cmd_figures(args) -> int:
    import time

    from .views.figures import make_figures

    t0 = time.perf_counter()
    try:
        with _signals_interrupt():
            paths = make_figures(
                args.out,
                quick=args.quick,
                only=args.only,
                progress=not args.no_progress,
                dpi=args.dpi,
                format=args.format,
                overwrite=args.overwrite,
            )
    except (ValueError, OSError) as err:
        print(f"jaxsusp figures: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as err:
        print(
            f"jaxsusp figures: interrupted ({err or 'SIGINT'}): no file in {args.out} was "
            f"changed (the figures are moved into place only once all are drawn); rerun with: "
            f"{_rerun_command(args)}",
            file=sys.stderr,
        )
        return 130
    print(f"wrote {len(paths) - 1} figures and {paths[-1]} in {time.perf_counter() - t0:.1f} s")
    if args.claims:
        from .views.figures import claims_table

        print(claims_table())
    return 0


def _rerun_command(args) -> str:
    """The command line that runs ``args`` again (as the user typed it)."""
    import shlex

    return shlex.join(["jaxsusp", *getattr(args, "argv", [])])


def _one_line_warnings(stream=None):
    """A `warnings.showwarning` that prints each distinct warning once, as one line
    ``jaxsusp: warning: MESSAGE``: a user of the command line sees what is wrong and how
    to fix it, not the package's source line (nor the same warning again when a car is
    rebuilt from its description)."""
    seen = set()

    def show(message, category, filename, lineno, file=None, line=None):
        text = f"jaxsusp: warning: {message}"
        if text not in seen:
            seen.add(text)
            print(text, file=stream or sys.stderr)

    return show


def _add_explore_parser(subparsers) -> argparse.ArgumentParser:
    from .views.explorer import add_parser

    return add_parser(subparsers)


COMMANDS: list[tuple[str, Callable]] = [
    ("sweep", _add_sweep_parser),
    ("figures", _add_figures_parser),
    ("explore", _add_explore_parser),
]
"""The subcommands, in ``--help`` order: (name, function adding its parser to the subparsers)."""


def register(name: str, add_parser: Callable) -> None:
    """Add a subcommand: ``add_parser(subparsers)`` creates its parser and sets ``func``.

    Parameters
    ----------
    name : str
        The subcommand's name (unique).
    add_parser : callable
        Called with the argparse subparsers object; returns the new parser.

    Raises
    ------
    ValueError
        If a subcommand of that name exists.
    """
    if any(n == name for n, _ in COMMANDS):
        raise ValueError(f"subcommand {name!r} is already registered")
    COMMANDS.append((name, add_parser))


def build_parser() -> argparse.ArgumentParser:
    """The top-level parser, with every subcommand of `COMMANDS` registered.

    Returns
    -------
    argparse.ArgumentParser

    Examples
    --------
    >>> from jaxsusp.cli import build_parser
    >>> build_parser().parse_args(["sweep", "ride", "-o", "ride.npz"]).output
    'ride.npz'
    """
    parser = argparse.ArgumentParser(
        prog="jaxsusp", description="Design-space explorer for passive air suspensions."
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {_version()}")
    subparsers = parser.add_subparsers(title="commands", metavar="COMMAND", required=True)
    for _, add_parser in COMMANDS:
        add_parser(subparsers)
    return parser


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("jaxsusp")
    except PackageNotFoundError:
        return "unknown"


def main(argv=None) -> int:
    """Entry point of the ``jaxsusp`` console script; returns the exit status.

    Parameters
    ----------
    argv : list of str, optional
        The arguments (default ``sys.argv[1:]``).

    Returns
    -------
    int
        0 on success, 2 for a usage or input error, 130 when interrupted.
    """
    argv = sys.argv[1:] if argv is None else list(argv)
    args = build_parser().parse_args(argv)
    args.argv = argv
    from ._cache import enable_compilation_cache

    enable_compilation_cache()
    with warnings.catch_warnings():
        warnings.showwarning = _one_line_warnings()
        return args.func(args)


if __name__ == "__main__":
    sys.exit(main())
