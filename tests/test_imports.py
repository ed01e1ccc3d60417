"""The package's imports go one way: no circle among formation_mj's modules, counting imports
inside functions (``if TYPE_CHECKING:`` blocks excepted), and no generic module names a paper.

Read from the source (``ast``), not by importing: an import inside a function counts although it
runs late, because the two modules still depend on each other.
"""

import ast
from pathlib import Path

import pytest

import formation_mj

PACKAGE = Path(formation_mj.__file__).parent
# The one generic module that lists the papers (each under formation_mj/papers/ names itself).
REGISTRY = "formation_mj.registry"


def _modules() -> dict[str, Path]:
    """Every module of the package by dotted name; the scaffold's templates are not modules."""
    out = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
        if "templates" in parts:
            continue
        out[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    return out


MODULES = _modules()


def _type_checking(node: ast.If) -> bool:
    t = node.test
    return (isinstance(t, ast.Name) and t.id == "TYPE_CHECKING") or (
        isinstance(t, ast.Attribute) and t.attr == "TYPE_CHECKING"
    )


def imported(name: str) -> set[str]:
    """The package's modules that module ``name`` imports, anywhere in its body (an import of a
    name from a package counts as the package's module of that name where there is one)."""
    path = MODULES[name]
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found: set[str] = set()

    def visit(node: ast.AST) -> None:
        if isinstance(node, ast.If) and _type_checking(node):
            for child in node.orelse:
                visit(child)
            return
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                up = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*up, *([node.module] if node.module else [])])
            found.add(base)
            found.update(f"{base}.{a.name}" for a in node.names)
        for child in ast.iter_child_nodes(node):
            visit(child)

    visit(ast.parse(path.read_text(), str(path)))
    out = set()
    for target in found:
        while target and target not in MODULES:
            target = target.rpartition(".")[0]
        if target and target != name:
            out.add(target)
    return out


GRAPH = {name: imported(name) for name in MODULES}


def circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan), each as a cycle's
    modules in order of discovery."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []

    def connect(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                connect(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                out.append(component[::-1])

    for v in sorted(graph):
        if v not in index:
            connect(v)
    return out


def test_the_walker_finds_a_planted_circle_and_its_imports():
    assert circles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert circles({"a": {"b"}, "b": set()}) == []
    # what it reads: imports inside functions count, TYPE_CHECKING blocks do not
    assert "formation_mj.kinds" in GRAPH["formation_mj.runner"]
    assert "formation_mj.schema" not in GRAPH["formation_mj.registry"]  # TYPE_CHECKING only
    assert "formation_mj.runner" in GRAPH["formation_mj.cli"]  # imported inside a function


def test_formation_mj_has_no_import_circle():
    found = circles(GRAPH)
    assert not found, "import circles: " + "; ".join(" -> ".join([*c, c[0]]) for c in found)


@pytest.mark.parametrize(
    "name", [n for n in MODULES if not n.startswith("formation_mj.papers") and n != REGISTRY]
)
def test_no_generic_module_names_a_paper(name):
    """Outside ``papers/`` and the registry, no module imports a paper or names a built-in
    scenario or paper folder in its code (its docstrings and comments may cite them)."""
    papers = {p.name for p in (PACKAGE / "papers").iterdir() if (p / "kind.py").exists()}
    scenarios = {p.stem for p in (PACKAGE.parent / "scenarios").glob("*.toml")} if (
        PACKAGE.parent / "scenarios"
    ).is_dir() else set()  # fmt: skip
    assert not {m for m in GRAPH[name] if m.startswith("formation_mj.papers")}, name
    tree = ast.parse(MODULES[name].read_text())
    docstrings = {
        id(n.body[0].value)
        for n in ast.walk(tree)
        if isinstance(n, ast.Module | ast.FunctionDef | ast.ClassDef | ast.AsyncFunctionDef)
        and n.body
        and isinstance(n.body[0], ast.Expr)
        and isinstance(n.body[0].value, ast.Constant)
    }
    named = set()
    for node in ast.walk(tree):
        if (
            isinstance(node, ast.Constant)
            and isinstance(node.value, str)
            and id(node) not in docstrings
        ):
            text = node.value
            named |= {s for s in scenarios if s in text} | {p for p in papers if text == p}
            named |= {p for p in papers if text.startswith(p) and len(text) < 2 * len(p)}
    assert not named, f"{name} names {sorted(named)}"
