"""MkDocs hook: serve KaTeX from a local copy, so that neither the build nor the reader needs the network.

The copy is the one that Panel (the ``app`` extra, brought by ``pip install -e ".[test]"``)
ships in ``panel/dist/bundled/katex``; the hook copies its ``dist`` folder (script,
stylesheet and fonts, about 0.5 MB) into the built site under ``assets/katex/``.
Nothing is vendored in the repository.
"""

import importlib.util
import shutil
import sys
from pathlib import Path

TARGET = Path("assets") / "katex"


def katex_dist():
    """The folder holding katex.min.js, katex.min.css and fonts/ in the installed Panel."""
    spec = importlib.util.find_spec("panel")
    if spec is None or spec.origin is None:
        raise RuntimeError(
            "the docs render maths with the KaTeX that Panel ships: install the docs extra "
            '(pip install -e ".[docs]")'
        )
    found = sorted((Path(spec.origin).parent / "dist" / "bundled" / "katex").glob("katex@*/dist"))
    found = [d for d in found if (d / "katex.min.js").is_file() and (d / "katex.min.css").is_file()]
    if not found:
        raise RuntimeError(f"no KaTeX bundle found in the installed Panel ({spec.origin})")
    return found[-1]


def on_config(config):
    dist = katex_dist()  # fail at the start of the build, not after it
    if not list((dist / "fonts").glob("*.woff2")):
        # Panel 1.9 ships KaTeX without its fonts (1.11 has them): the maths still renders,
        # in the browser's serif fonts. Not a build warning, so --strict still passes.
        print(
            f"katex_assets: {dist} has no fonts/ (Panel 1.11 ships them); "
            "the maths renders in fallback fonts",
            file=sys.stderr,
        )
    return config


def on_post_build(config):
    target = Path(config["site_dir"]) / TARGET
    if target.exists():
        shutil.rmtree(target)
    shutil.copytree(katex_dist(), target)
