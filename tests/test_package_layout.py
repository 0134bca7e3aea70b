"""The house as STYLE.md asks for it, read from the source (an AST walk, nothing imported):

- no import cycle between modules of jaxsusp, counting imports inside functions;
- no underscore name or private module imported across subpackages (the top-level
  ``jaxsusp/_*.py`` are shared infrastructure, usable anywhere);
- no top-level module that only re-exports (an alias module).

The rules are those of the project's before-stop check, word for word in effect: a
module's subpackage is its second dotted part (``jaxsusp.criteria.integrals`` -> criteria);
top-level modules (``jaxsusp.cli``) belong to none, so they too import public names only.
"""

from __future__ import annotations

import ast
import pathlib

ROOT = pathlib.Path(__file__).resolve().parents[1] / "jaxsusp"


def _modules(root: pathlib.Path) -> dict[str, pathlib.Path]:
    mods = {}
    for p in root.rglob("*.py"):
        parts = ["jaxsusp", *p.relative_to(root).with_suffix("").parts]
        if parts[-1] == "__init__":
            parts = parts[:-1]
        mods[".".join(parts)] = p
    return mods


def _walk(MODS):
    """(edges: module -> modules it imports, private crossings, alias modules)."""

    def _is_pkg(m: str) -> bool:
        return m in MODS and MODS[m].name == "__init__.py"

    def _resolve(m: str, level: int, name: str | None) -> str:
        base = m.split(".") if _is_pkg(m) else m.split(".")[:-1]
        if level:
            base = base[: len(base) - (level - 1)]
        return ".".join(base + ([name] if name else []))

    def _sub(m: str) -> str:
        p = m.split(".")
        return p[1] if len(p) > 2 or (len(p) == 2 and _is_pkg(m)) else ""

    edges, private, aliases = {}, [], []
    for m, p in MODS.items():
        tree = ast.parse(p.read_text())
        targets = set()
        for n in ast.walk(tree):
            if isinstance(n, ast.ImportFrom):
                base = _resolve(m, n.level, n.module) if n.level else (n.module or "")
                if not base.startswith("jaxsusp"):
                    continue
                for a in n.names:
                    t = base + "." + a.name if base + "." + a.name in MODS else base
                    if t in MODS:
                        targets.add(t)
                    name_private = a.name.startswith("_") and t == base
                    parts = t.split(".")[1:]
                    module_private = any(
                        x.startswith("_") and not x.startswith("__") for x in parts
                    )
                    top_private = t.count(".") == 1 and t.split(".")[1].startswith("_")
                    if (name_private or (module_private and not top_private)) and _sub(m) != _sub(
                        t
                    ):
                        private.append(f"{m} -> {t}:{a.name}")
            elif isinstance(n, ast.Import):
                targets |= {
                    a.name for a in n.names if a.name.startswith("jaxsusp") and a.name in MODS
                }
        targets.discard(m)
        edges[m] = targets
        body = [
            s
            for s in tree.body
            if not (isinstance(s, ast.Expr) and isinstance(getattr(s, "value", None), ast.Constant))
        ]
        only_imports = all(
            isinstance(s, (ast.Import, ast.ImportFrom))
            or (
                isinstance(s, ast.Assign)
                and all(getattr(t, "id", "") == "__all__" for t in s.targets)
            )
            for s in body
        )
        if p.name not in ("__init__.py", "__main__.py") and body and only_imports:
            aliases.append(m)
    return edges, private, aliases


def _cycles(edges) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan, iterative)."""
    index, low, stack, on, comps, counter = {}, {}, [], set(), [], [0]
    for root in edges:
        if root in index:
            continue
        work = [(root, iter(sorted(edges.get(root, ()))))]
        index[root] = low[root] = counter[0]
        counter[0] += 1
        stack.append(root)
        on.add(root)
        while work:
            v, it = work[-1]
            for w in it:
                if w not in index:
                    index[w] = low[w] = counter[0]
                    counter[0] += 1
                    stack.append(w)
                    on.add(w)
                    work.append((w, iter(sorted(edges.get(w, ())))))
                    break
                if w in on:
                    low[v] = min(low[v], index[w])
            else:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[v])
                if low[v] == index[v]:
                    comp = []
                    while True:
                        w = stack.pop()
                        on.discard(w)
                        comp.append(w)
                        if w == v:
                            break
                    if len(comp) > 1:
                        comps.append(sorted(comp))
    return comps


MODS = _modules(ROOT)
EDGES, PRIVATE, ALIASES = _walk(MODS)


def test_the_walk_sees_the_package():
    assert {"jaxsusp", "jaxsusp.criteria.integrals", "jaxsusp.optimise"} <= set(MODS)
    assert "jaxsusp.criteria.integrals" in EDGES["jaxsusp.criteria"]  # `from .integrals import ...`


def test_no_import_cycle_counting_function_local_imports():
    assert not _cycles(EDGES), "import cycles:\n" + "\n".join(map(" ".join, _cycles(EDGES)))


def test_no_private_name_or_module_imported_across_subpackages():
    assert not PRIVATE, "private across subpackages:\n" + "\n".join(PRIVATE)


def test_no_top_level_module_only_re_exports():
    assert not ALIASES, f"alias modules: {ALIASES}"


def _toy(tmp_path, files):
    for name, text in files.items():
        path = tmp_path / "jaxsusp" / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    return _walk(_modules(tmp_path / "jaxsusp"))


def test_the_rules_find_a_hidden_cycle_a_private_crossing_and_an_alias(tmp_path):
    edges, private, aliases = _toy(
        tmp_path,
        {
            "__init__.py": "",
            "_infra.py": "def helper(): pass\n",
            "alias.py": '"""An alias."""\n\nfrom .a.x import f as f\n',
            "cli.py": "from ._infra import helper\nfrom .a.x import f\n\ndef main():\n    return f, helper\n",
            "a/__init__.py": "",
            "a/x.py": "from .._infra import helper\n\ndef f():\n    from ..b._y import _g\n",
            "b/__init__.py": "",
            "b/_y.py": "def _g():\n    from ..a import x\n",
        },
    )
    assert aliases == ["jaxsusp.alias"]
    assert private == ["jaxsusp.a.x -> jaxsusp.b._y:_g"]  # _infra is shared infrastructure
    assert _cycles(edges) == [["jaxsusp.a.x", "jaxsusp.b._y"]]  # through two local imports


def test_the_rules_pass_a_clean_toy(tmp_path):
    edges, private, aliases = _toy(
        tmp_path,
        {
            "__init__.py": "from .a import f as f\n",
            "a/__init__.py": "from .x import f as f\n",
            "a/x.py": "from ..b import g\n\ndef f():\n    from ._z import _h\n    return g, _h\n",
            "a/_z.py": "def _h(): pass\n",
            "b/__init__.py": "def g(): pass\n",
        },
    )
    assert (private, aliases, _cycles(edges)) == ([], [], [])
