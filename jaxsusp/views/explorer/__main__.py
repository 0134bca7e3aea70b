"""``python -m jaxsusp.views.explorer [--port N] [--no-browser]``."""

import sys

from ._cli import main

if __name__ == "__main__":
    sys.exit(main())
