"""The rooms of the package import only downwards, and the public API is what ``__all__`` says."""

import ast
from pathlib import Path

import pytest

import redbench

ROOT = Path(__file__).resolve().parent.parent
FOLDERS = {"bench": "redbench", "methods": "redbench.methods", "robots": "redbench.robots"}

# room -> rank; a module may import its own room or a room of lower rank
RANK = {"errors": 0, "arithmetic": 0, "file_digests": 0, "outputs": 0.5, "robots": 1, "problem": 2, "method": 3,
        "methods": 4, "running": 4, "analysis": 4.5, "reporting": 5, "perf": 5, "cli": 6}
# what reporting may use of the running room: the store and what is computed from it (the probe's thresholds
# read its stored record)
REPORTING_READS = {"redbench.running.store", "redbench.running.metrics", "redbench.running.export",
                   "redbench.running.robustness"}


def module_names(root: Path) -> dict[str, Path]:
    """Dotted module name -> file, for every ``*.py`` under the three folders of ``root``."""
    found = {}
    for folder, package in FOLDERS.items():
        for path in sorted((root / folder).rglob("*.py")):
            parts = path.relative_to(root / folder).with_suffix("").parts
            found[".".join((package, *parts)).removesuffix(".__init__")] = path
    return found


def room(module: str) -> str | None:
    """``redbench.running.cell`` -> ``running``; the facade ``redbench`` -> None."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else None


def imported(path: Path) -> list[tuple[int, str]]:
    """(line, module) of every ``redbench`` import in a file, at any depth (lazy imports too)."""
    out = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names = [node.module]
        elif isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        else:
            continue
        out += [(node.lineno, n) for n in names if n == "redbench" or n.startswith("redbench.")]
    return out


def import_violations(root: Path) -> list[str]:
    """Every import that goes up, sideways between rooms of one rank, or past the facade."""
    bad = []
    for module, path in module_names(root).items():
        here = room(module)
        if here is None:  # the facade re-exports from every room
            continue
        for line, target in imported(path):
            there = room(target)
            where = f"{path.relative_to(root)}:{line}: {module} imports {target}"
            if here == "methods":  # built-in methods use the public API, like any plugin
                if there not in (None, "methods"):
                    bad.append(f"{where} (a method imports only `redbench` and its own room)")
            elif there is None:
                bad.append(f"{where} (only methods and plugins import the facade)")
            elif there != here and RANK[there] >= RANK[here]:
                bad.append(f"{where} ({there} is not below {here})")
            elif here == "reporting" and there == "running" and target not in REPORTING_READS:
                bad.append(f"{where} (a report reads the store, never the runner)")
    return bad


def test_rooms_import_only_downwards():
    assert import_violations(ROOT) == []


def test_every_module_is_in_a_known_room():
    rooms = {room(m) for m in module_names(ROOT)} - {None}
    assert rooms <= set(RANK), rooms - set(RANK)


def test_every_room_says_what_it_holds_and_may_import():
    for name in ("problem", "method", "running", "reporting", "perf"):
        doc = ast.get_docstring(ast.parse((ROOT / "bench" / name / "__init__.py").read_text()))
        assert doc and "May import" in doc, name


@pytest.mark.parametrize("planted, rule", [
    ("problem/scene.py", "from redbench.running.store import Store"),
    ("running/cell.py", "import redbench.methods.gpm"),
    ("reporting/report.py", "from redbench.running.runner import run_matrix"),
    ("running/runner.py", "from redbench import Method"),
])
def test_the_direction_check_catches_a_planted_import(tmp_path, planted, rule):
    for folder in FOLDERS:
        (tmp_path / folder).mkdir()
    target = tmp_path / "bench" / planted
    target.parent.mkdir(parents=True)
    target.write_text(f"def f():\n    {rule}\n")
    (tmp_path / "methods" / "mine.py").write_text("from redbench import Method\n")  # allowed
    assert len(import_violations(tmp_path)) == 1


def test_a_method_that_reaches_into_the_harness_is_caught(tmp_path):
    for folder in FOLDERS:
        (tmp_path / folder).mkdir()
    (tmp_path / "methods" / "sneaky.py").write_text("from redbench.running.cell import harness_series\n")
    assert "sneaky" in import_violations(tmp_path)[0]


def test_public_names_resolve_and_are_documented():
    assert "Method" in redbench.__all__ and "check_method" in redbench.__all__
    for name in redbench.__all__:
        value = getattr(redbench, name)
        if name not in ("__version__", "PERIOD_PARAM"):
            assert (value.__doc__ or "").strip(), f"redbench.{name} has no docstring"
    assert set(redbench.__all__) <= set(dir(redbench))
    with pytest.raises(AttributeError, match="no attribute 'Nope'"):
        redbench.Nope  # noqa: B018


def import_cycles(root: Path) -> list[list[str]]:
    """The import cycles among the package's modules (lazy imports too), as strongly connected components of the
    import graph with more than one module (Tarjan's algorithm); an import resolves to the longest known module
    (``from redbench.robots.panda import build`` → ``redbench.robots.panda``)."""
    modules = module_names(root)
    graph = {}
    for module, path in modules.items():
        targets = set()
        for _, target in imported(path):
            while target and target not in modules:
                target = target.rpartition(".")[0]
            if target and target not in (module, "redbench"):
                targets.add(target)
        graph[module] = sorted(targets)
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    cycles: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                cycles.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return cycles


def test_no_module_imports_itself_through_others():
    """No import cycle anywhere in the package (once: scene ↔ families through problem and obstacles, and the
    robots package ↔ its registry)."""
    assert import_cycles(ROOT) == []


def test_the_cycle_check_catches_a_planted_cycle(tmp_path):
    for folder in FOLDERS:
        (tmp_path / folder).mkdir()
    (tmp_path / "bench" / "a.py").write_text("from redbench.b import x\n")
    (tmp_path / "bench" / "b.py").write_text("def f():\n    from redbench.a import y\n")
    assert import_cycles(tmp_path) == [["redbench.a", "redbench.b"]]
