"""The design explorer in the browser (Panel on Bokeh): ``app()``, `serve`, and the CLI parser."""

from . import _cli as _explore
from ._cli import add_parser as add_parser
from . import _program

if _explore.START_EARLY:  # `jaxsusp explore`: load or lower the program before Panel loads
    _program.start()

from ._app import Explorer as Explorer  # noqa: E402
from ._app import app as app  # noqa: E402
from ._serve import serve as serve  # noqa: E402
