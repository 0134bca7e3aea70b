"""The ``jaxsusp explore [--port N] [--no-browser]`` subcommand.

Its parser is free of Panel and Bokeh, so that building the ``jaxsusp`` command
line stays fast; the app is imported when the command runs.
"""

from __future__ import annotations

import argparse
import sys


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Register ``explore [--port N] [--no-browser]`` on an argparse ``subparsers`` object.

    Examples
    --------
    >>> import argparse
    >>> parser = argparse.ArgumentParser(prog="jaxsusp")
    >>> _ = add_parser(parser.add_subparsers())
    >>> args = parser.parse_args(["explore", "--port", "5007", "--no-browser"])
    >>> args.port, args.no_browser
    (5007, True)
    """
    p = subparsers.add_parser(
        "explore",
        help="serve the design explorer in the browser (sliders, live plots, shareable URLs)",
        description=(
            "Serve the interactive explorer: eps1-eps4 (or a car, reservoir and orifice) on "
            "sliders, live transmissibilities, step response and the (Phi, U) plane. The URL "
            "carries the page's state and follows it: ?eps1=..&eps2=..&eps3=..&eps4=.. in the "
            "dimensionless mode; ?mode=physical&V_20=..&C=.. and any QuarterCar field that "
            "differs from the paper's car (m_s=.., A_0=..), road=B&speed=20 in the physical one."
        ),
    )
    p.add_argument("--port", type=int, default=5006, metavar="N", help="TCP port (default 5006)")
    p.add_argument("--no-browser", action="store_true", help="do not open a browser")
    p.set_defaults(func=_cmd_explore)
    return p


def _cmd_explore(args) -> int:
    from ... import enable_compilation_cache
    from . import _program

    enable_compilation_cache()  # before the program starts: it loads from the cache
    # Load or lower the program before Panel loads: a first start, with nothing on disk,
    # compiles while Panel loads and the server starts.
    _program.start()
    from ._serve import serve

    try:
        serve(args.port, open_browser=not args.no_browser)
    except OSError as err:  # the port is taken, or not ours to bind
        print(
            f"jaxsusp explore: error: cannot listen on port {args.port} "
            f"({err.strerror or err}); pass --port N to use another",
            file=sys.stderr,
        )
        return 2
    return 0


def main(argv=None) -> int:
    """``python -m jaxsusp.views.explorer [--port N] [--no-browser]``."""
    parser = argparse.ArgumentParser(prog="jaxsusp")
    add_parser(parser.add_subparsers(required=True))
    args = parser.parse_args(["explore", *(sys.argv[1:] if argv is None else argv)])
    return args.func(args)
