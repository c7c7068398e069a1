"""The package's layers, enforced on its import graph (read from the source, not by
importing it):

    cli + commands  >  batch, reproduce, benchmarks  >  experiments  >  diagrams
    >  controllers, optimization, verification  >  models  >  errors, validation, io
    (figures, scoring and simulation rank with diagrams)

* nothing imports upward (any import, also one inside a function);
* nothing imports ``armlab.commands`` or ``armlab.cli`` but the command layer itself
  and ``armlab.__main__``;
* the module-level imports have no cycle.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "armlab"
RANKS = {
    "armlab": 0, "armlab.errors": 0, "armlab.validation": 0, "armlab.io": 0,
    "armlab.models": 1,
    "armlab.controllers": 2, "armlab.optimization": 2, "armlab.verification": 2,
    "armlab.paths": 2,
    "armlab.diagrams": 3, "armlab.figures": 3, "armlab.scoring": 3, "armlab.simulation": 3,
    "armlab.experiments": 4,
    "armlab.batch": 5, "armlab.reproduce": 5, "armlab.benchmarks": 5,
    "armlab.commands": 6, "armlab.cli": 6,
    "armlab.__main__": 7,
}


def _module_name(path: Path) -> str:
    rel = path.relative_to(PACKAGE.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _rank(module: str) -> int:
    parts = module.split(".")
    for k in range(len(parts), 0, -1):
        key = ".".join(parts[:k])
        if key in RANKS and (k > 1 or len(parts) == 1):
            return RANKS[key]
    return RANKS["armlab"]


def _imports(path: Path, source: str | None = None, name: str | None = None):
    """(module-level imports, all imports) of armlab modules in ``path`` (or in
    ``source``, as module ``name``)."""
    tree = ast.parse(path.read_text() if source is None else source)
    name = name or _module_name(path)
    package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    top, every = set(), set()

    def targets(node):
        if isinstance(node, ast.Import):
            return [a.name for a in node.names]
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[:len(base) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            # "from armlab.x import y" may import the submodule armlab.x.y
            out = [mod]
            out += [f"{mod}.{a.name}" for a in node.names if _exists(f"{mod}.{a.name}")]
            return out
        return []

    def visit(nodes, at_top):
        for node in nodes:
            for t in targets(node):
                if t == "armlab" or t.startswith("armlab."):
                    every.add(t)
                    if at_top:
                        top.add(t)
            # module level: plain statements and if/try blocks, not function bodies
            if isinstance(node, (ast.If, ast.Try)):
                visit(ast.iter_child_nodes(node), at_top)
            elif not isinstance(node, (ast.Import, ast.ImportFrom)):
                visit(ast.iter_child_nodes(node), False)

    visit(tree.body, True)
    return top, every


def _exists(module: str) -> bool:
    rel = Path(*module.split("."))
    root = PACKAGE.parent
    return (root / rel).with_suffix(".py").exists() or (root / rel / "__init__.py").exists()


MODULES = sorted(PACKAGE.rglob("*.py"))
GRAPH = {_module_name(p): _imports(p) for p in MODULES}


def test_the_graph_was_read():
    assert len(GRAPH) > 60
    assert "armlab.experiments.delay_run" in GRAPH


@pytest.mark.parametrize("module", sorted(GRAPH))
def test_nothing_imports_upward(module):
    _, every = GRAPH[module]
    up = upward(module, every)
    assert not up, f"{module} (layer {_rank(module)}) imports {up}"


@pytest.mark.parametrize("module", sorted(GRAPH))
def test_only_the_command_layer_imports_the_cli(module):
    _, every = GRAPH[module]
    if _rank(module) >= RANKS["armlab.cli"]:
        return
    bad = sorted(t for t in every if t == "armlab.cli" or t.startswith("armlab.commands"))
    assert not bad, f"{module} imports {bad}"


@pytest.mark.parametrize("module", sorted(m for m in GRAPH if m.startswith("armlab.commands")))
def test_commands_never_import_the_cli_module(module):
    """``armlab.cli`` imports the commands; they take its shared pieces from
    ``armlab.commands.options``, so the arrow between the two points one way."""
    _, every = GRAPH[module]
    assert "armlab.cli" not in every, f"{module} imports armlab.cli"


def test_module_level_imports_have_no_cycle():
    edges = {m: {t for t in top if t in GRAPH and t != m} for m, (top, _) in GRAPH.items()}
    # a package's __init__ is imported with each of its submodules: count that edge too
    for m in list(edges):
        if "." in m and m.rsplit(".", 1)[0] in edges:
            edges[m].add(m.rsplit(".", 1)[0])
    state: dict[str, int] = {}
    stack: list[str] = []

    def dfs(m):
        state[m] = 1
        stack.append(m)
        for t in sorted(edges[m]):
            if state.get(t) == 1:
                cycle = stack[stack.index(t):] + [t]
                pytest.fail("import cycle: " + " -> ".join(cycle))
            if t not in state:
                dfs(t)
        stack.pop()
        state[m] = 2

    for m in sorted(edges):
        if m not in state:
            dfs(m)


def upward(module: str, every) -> list[str]:
    return sorted(t for t in every if _rank(t) > _rank(module))


@pytest.mark.parametrize("source,caught", [
    ("from armlab.experiments.delay_run import run_delay\n", True),
    ("def f():\n    from armlab.cli import emit\n", True),
    ("from ..experiments import delay_run\n", True),
    ("from armlab.models.arm import load_arm\n", False),
])
def test_an_upward_import_is_caught(source, caught):
    """The check itself can fail: a diagram importing an experiment or the CLI, also
    from inside a function or by a relative import."""
    path = PACKAGE / "diagrams" / "delay.py"
    _, every = _imports(path, source, "armlab.diagrams.delay")
    assert bool(upward("armlab.diagrams.delay", every)) == caught


def _has_main_block(path: Path) -> bool:
    for node in ast.parse(path.read_text()).body:
        if isinstance(node, ast.If) and "__main__" in ast.unparse(node.test):
            return True
    return False


@pytest.mark.parametrize("module", sorted(GRAPH))
def test_the_library_has_no_main_blocks(module):
    """Only the command's own entry points run as scripts; a library module is
    imported, its helpers called (e.g. ``solve_waypoints``)."""
    if module in ("armlab.cli", "armlab.__main__"):
        return
    path = PACKAGE.parent / Path(*module.split("."))
    path = path / "__init__.py" if path.is_dir() else path.with_suffix(".py")
    assert not _has_main_block(path), f"{module} has an if __name__ == '__main__' block"
