"""The house's layout holds: no import cycle inside ``rotortrim`` (function-local imports
included), no module over 500 lines, no built-in model named outside the registry, the paper
runner and the CLI's examples, and every relative link and ``docs/…`` path that the code, the
tests and the docs name exists."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest
import rotortrim

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "python" / "rotortrim"
MAX_LINES = 500


def _modules() -> dict[str, Path]:
    """Dotted module name → file, for every module of the package."""
    out = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        rel = path.relative_to(PACKAGE.parent).with_suffix("")
        parts = list(rel.parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


def _resolve(module: str, is_package: bool, node: ast.ImportFrom | ast.Import, known) -> set[str]:
    """The modules of ``rotortrim`` that an import statement in ``module`` loads."""
    targets: set[str] = set()
    if isinstance(node, ast.Import):
        for alias in node.names:
            if alias.name.startswith("rotortrim"):
                targets.add(alias.name)
        return {t for t in targets if t in known}
    if node.level:
        base = module.split(".") if is_package else module.split(".")[:-1]
        base = base[: len(base) - (node.level - 1)]
        prefix = ".".join(base + ([node.module] if node.module else []))
    else:
        prefix = node.module or ""
        if not prefix.startswith("rotortrim"):
            return set()
    for alias in node.names:
        sub = f"{prefix}.{alias.name}"
        # `from . import models` loads the submodule; `from .x import f` loads x
        targets.add(sub if sub in known else prefix)
    return {t for t in targets if t in known}


def import_graph() -> dict[str, set[str]]:
    known = _modules()
    graph: dict[str, set[str]] = {}
    for name, path in known.items():
        is_package = path.name == "__init__.py"
        deps: set[str] = set()
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                deps |= _resolve(name, is_package, node, known)
        # importing ``rotortrim.sweep.bands`` runs ``rotortrim/sweep/__init__.py`` first: a
        # subpackage's __init__ is a dependency of each import of one of its modules, unless the
        # importer is inside that subpackage (the top package is already being imported)
        for d in list(deps):
            parts = d.split(".")
            for i in range(2, len(parts)):
                deps.add(".".join(parts[:i]))
        graph[name] = {d for d in deps if d != name and not name.startswith(d + ".")}
    return graph


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []
    counter = [0]

    def visit(v: str) -> None:
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_the_import_graph_sees_function_local_imports():
    """The checker itself: a function-local import counts, and a planted cycle is found."""
    src = "def f():\n    from .b import g\n"
    node = next(n for n in ast.walk(ast.parse(src)) if isinstance(n, ast.ImportFrom))
    assert _resolve("rotortrim.a", False, node, {"rotortrim.a", "rotortrim.b"}) == {"rotortrim.b"}
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert _cycles({"a": {"b"}, "b": set()}) == []


def test_no_import_cycle_inside_rotortrim():
    graph = import_graph()
    assert "rotortrim.autopilot" in graph and graph["rotortrim.autopilot"], "graph not built"
    assert _cycles(graph) == []


def test_no_module_over_500_lines():
    long = {str(p.relative_to(ROOT)): n for p in PACKAGE.rglob("*.py")
            if (n := len(p.read_text().splitlines())) > MAX_LINES}
    assert long == {}


#: Where a built-in model may be named: the registry, the paper runner, the CLI (examples).
MAY_NAME_MODELS = {"models.py", "paper.py", "cli.py"}


def _string_literals(path: Path):
    tree = ast.parse(path.read_text(), str(path))
    docstrings = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            body = getattr(node, "body", [])
            if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
                docstrings.add(id(body[0].value))
    for node in ast.walk(tree):
        if isinstance(node, ast.Constant) and isinstance(node.value, str) and \
                id(node) not in docstrings:
            yield node.lineno, node.value


def test_no_model_name_outside_the_registry():
    names = set(rotortrim.models.names())
    assert {"flap", "flap-lag-torsion", "ground-resonance", "ring"} <= names
    found = []
    for path in sorted(PACKAGE.rglob("*.py")):
        if path.name in MAY_NAME_MODELS and path.parent == PACKAGE:
            continue
        for line, text in _string_literals(path):
            if text in names:
                found.append(f"{path.relative_to(ROOT)}:{line}: {text!r}")
    assert found == []


def _documents():
    for pattern in ("*.md", "docs/*.md", "python/**/*.py", "tests/*.py", "benches/*.py",
                    "tools/*.py", "examples/*.py", "crates/**/*.rs"):
        yield from ROOT.glob(pattern)


LINK = re.compile(r"\]\(([^)#\s]+)(?:#[^)]*)?\)")
DOCS_PATH = re.compile(r"(?<![\w/.-])((?:docs|benches|examples|tools|tests)/[\w./-]+\.(?:md|py|png|json|rs))")


def test_every_relative_link_and_docs_path_exists():
    missing = []
    for path in _documents():
        text = path.read_text(errors="replace")
        if path.suffix == ".md":
            for target in LINK.findall(text):
                if "://" in target or target.startswith("mailto:"):
                    continue
                if not (path.parent / target).exists() and not (ROOT / target).exists():
                    missing.append(f"{path.relative_to(ROOT)}: link {target}")
        for target in DOCS_PATH.findall(text):
            target = target.rstrip(".")
            if not (ROOT / target).exists():
                missing.append(f"{path.relative_to(ROOT)}: path {target}")
    assert missing == []


@pytest.mark.parametrize("doc", ["docs/models.md", "docs/adding_a_model.md"])
def test_the_model_documents_exist(doc):
    text = (ROOT / doc).read_text()
    for name in rotortrim.models.names():
        assert f"`{name}`" in text, f"{doc} does not describe the model {name}"
