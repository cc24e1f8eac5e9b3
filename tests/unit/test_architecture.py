"""The layers of docs/architecture.md, read from the source: which way imports point.

Every `import` of an intrudem module is collected (those inside functions too), and the
rules are checked on that graph, so that a new import against the layering fails here.
"""
import ast
from pathlib import Path

import pytest

SRC = Path(__file__).parents[2] / "src" / "intrudem"
# modules that read results and never drive a simulation: they must not reach the
# drivers (scenarios) nor the workflow
READERS = ("io.runfile", "io.netcdf", "io.vtk", "cg", "piv", "analysis", "plots", "report",
           "ensemble", "html",
           "surface")


def _module(path: Path) -> str:
    rel = path.relative_to(SRC).with_suffix("")
    parts = rel.parts[:-1] if rel.name == "__init__" else rel.parts
    return ".".join(parts)


def imports() -> dict[str, dict[str, bool]]:
    """module -> {imported intrudem module: imported at module level?}."""
    graph = {}
    for path in SRC.rglob("*.py"):
        name = _module(path)
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        out: dict[str, bool] = {}
        tree = ast.parse(path.read_text())
        top = {id(n) for n in tree.body}
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and node.level:
                base = package.split(".") if package else []
                base = base[:len(base) - (node.level - 1)] if node.level > 1 else base
                target = ".".join(base + ([node.module] if node.module else []))
                names = [target] if node.module else [".".join(base + [a.name]) for a in node.names]
            elif isinstance(node, ast.ImportFrom) and (node.module or "").startswith("intrudem"):
                names = [node.module[len("intrudem."):] if "." in node.module else ""]
            elif isinstance(node, ast.Import):
                names = [a.name[len("intrudem."):] for a in node.names
                         if a.name.startswith("intrudem.")]
            else:
                continue
            for target in names:
                # "from .x import y" may name a module y of package x
                if (SRC / target.replace(".", "/")).is_dir() and isinstance(node, ast.ImportFrom):
                    for a in node.names:
                        sub = f"{target}.{a.name}" if target else a.name
                        if (SRC / (sub.replace(".", "/") + ".py")).exists():
                            out[sub] = out.get(sub, False) or id(node) in top
                out[target] = out.get(target, False) or id(node) in top
        graph[name] = {k: v for k, v in out.items() if k != name}
    return graph


GRAPH = imports()


def _is(module: str, prefix: str) -> bool:
    return module == prefix or module.startswith(prefix + ".")


def test_the_graph_is_read():
    assert "engine" in GRAPH and "kernels.step" in GRAPH["engine"]
    assert GRAPH["engine"]["kernels.step"]  # at module level


@pytest.mark.parametrize("module", sorted(m for m in GRAPH if _is(m, "kernels")))
def test_kernels_import_nothing_of_intrudem(module):
    assert all(_is(t, "kernels") for t in GRAPH[module]), GRAPH[module]


def test_nothing_imports_the_cli():
    assert [m for m, targets in GRAPH.items() if "cli" in targets] == []


@pytest.mark.parametrize("module", sorted(m for m in GRAPH
                                          if any(_is(m, r) for r in READERS)))
def test_readers_never_reach_the_drivers(module):
    bad = [t for t in GRAPH[module] if _is(t, "scenarios") or t in ("workflow", "engine")]
    assert bad == [], f"{module} imports {bad}"


def test_no_import_cycles_at_module_level():
    """Imports done when a module loads form no cycle (imports inside functions may
    point anywhere below the importing layer, and are checked by the rules above)."""
    edges = {m: [t for t, top in targets.items() if top and t in GRAPH]
             for m, targets in GRAPH.items()}
    state: dict[str, int] = {}
    cycle: list[str] = []

    def visit(m, path):
        state[m] = 1
        for t in edges[m]:
            # a package's __init__ importing its own modules is not a cycle
            if _is(t, m) and m != "":
                continue
            if state.get(t) == 1 and not cycle:
                cycle.extend(path[path.index(t):] + [t])
            elif t not in state:
                visit(t, path + [t])
        state[m] = 2

    for m in edges:
        if m not in state:
            visit(m, [m])
    assert cycle == [], " -> ".join(cycle)
