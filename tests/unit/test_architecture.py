"""The layers of docs/architecture.md, read from the source: which way imports point.

Every `import` of an intrudem module is collected, those inside functions too (only
`if TYPE_CHECKING:` blocks, which never run, are left out), and the rules are checked
on that graph, so that a new import against the layering, or a circle, fails here.
"""
import ast
from pathlib import Path

import pytest

SRC = Path(__file__).parents[2] / "src" / "intrudem"
# the layers, bottom up, and the layers each may import besides its own
# (docs/architecture.md draws them)
BASE = ("errors", "units", "version", "progress", "_compat", "kernels")
ALLOWED = {
    "base": set(),
    "engine": {"base"},
    "config": {"base", "engine"},
    "io": {"base", "engine", "config"},
    "fields": {"base", "engine"},
    "scenarios": {"base", "engine", "config", "io", "fields"},
    "plots": {"base", "engine"},
    "analysis": {"base", "engine", "fields", "plots"},
    "piv": {"base", "engine", "io", "fields", "plots", "analysis"},
    "experiment": {"base", "engine", "config", "io", "fields", "plots", "analysis", "piv"},
    "report": {"base", "engine", "config", "io", "fields", "plots", "analysis", "piv",
               "experiment"},
    "workflow": {"base", "engine", "config", "io", "fields", "scenarios", "plots", "analysis"},
    "sweep": {"base", "engine", "config", "io", "report", "workflow"},
    "study": {"base", "engine", "config", "io", "fields", "plots", "analysis", "report",
              "sweep"},
    "cli": {"base", "engine", "config", "io", "fields", "scenarios", "plots", "analysis",
            "piv", "experiment", "report", "workflow", "sweep", "study"},
    "api": {"base", "engine", "io", "experiment"},  # the package's own __init__: intrudem.Simulation ...
}
# the old paths of intrudem 0.2, forwarding to the new ones (a DeprecationWarning each)
DEPRECATED = ("state", "bodies", "trajectories", "geometry", "cg", "surface",
              "intruder_report", "numbers", "html", "ensemble", "convergence",
              "sweep.archive")
# modules that read results and never drive a simulation: they must not reach the
# drivers (scenarios) nor the workflow
READERS = ("io.runfile", "io.netcdf", "io.vtk", "fields", "piv", "analysis", "plots",
           "experiment", "report", "study")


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
        typing_only = {id(n) for block in ast.walk(tree) if isinstance(block, ast.If)
                       and getattr(block.test, "id", "") == "TYPE_CHECKING"
                       for n in ast.walk(block)}
        for node in ast.walk(tree):
            if id(node) in typing_only:
                continue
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


def layer(module: str) -> str:
    first = module.split(".")[0]
    if module == "":
        return "api"
    return "base" if first in BASE else first


def test_the_graph_is_read():
    assert "engine.simulation" in GRAPH and "kernels.step" in GRAPH["engine.simulation"]
    assert GRAPH["engine.simulation"]["kernels.step"]  # at module level
    # imports inside functions are read too
    assert not GRAPH["cli"]["fields.cg"]


def test_every_module_has_a_layer():
    assert sorted(m for m in GRAPH if m not in DEPRECATED and layer(m) not in ALLOWED) == []


@pytest.mark.parametrize("module", sorted(m for m in GRAPH if m not in DEPRECATED))
def test_imports_point_down_the_layers(module):
    """Every import, at module level or inside a function, goes to the module's own
    layer or to one its layer may import; nothing imports a deprecated path."""
    own = layer(module)
    bad = [t for t in GRAPH[module]
           if t in DEPRECATED or (layer(t) != own and layer(t) not in ALLOWED[own])]
    assert bad == [], f"{module} ({own}) imports {bad}"


@pytest.mark.parametrize("module", sorted(m for m in GRAPH if _is(m, "kernels")))
def test_kernels_import_nothing_of_intrudem(module):
    assert all(_is(t, "kernels") for t in GRAPH[module]), GRAPH[module]


@pytest.mark.parametrize("module", sorted(m for m in GRAPH if m in DEPRECATED))
def test_deprecated_paths_forward_without_importing(module):
    assert set(GRAPH[module]) <= {"_compat"}, GRAPH[module]


def test_nothing_imports_the_cli():
    assert [m for m, targets in GRAPH.items() if "cli" in targets] == []


@pytest.mark.parametrize("module", sorted(m for m in GRAPH
                                          if any(_is(m, r) for r in READERS)))
def test_readers_never_reach_the_drivers(module):
    bad = [t for t in GRAPH[module] if _is(t, "scenarios") or _is(t, "workflow")
           or _is(t, "engine.simulation") or _is(t, "sweep")]
    assert bad == [], f"{module} imports {bad}"


def _cycle(edges: dict[str, list[str]]) -> list[str]:
    """One circle of the directed graph `edges`, or []."""
    state: dict[str, int] = {}
    found: list[str] = []

    def visit(m, path):
        state[m] = 1
        for t in edges.get(m, ()):
            if found:
                return
            if state.get(t) == 1:
                found.extend(path[path.index(t):] + [t])
            elif t not in state:
                visit(t, path + [t])
        state[m] = 2

    for m in edges:
        if m not in state and not found:
            visit(m, [m])
    return found


def _edges(graph, module_level_only: bool) -> dict[str, list[str]]:
    # a package's __init__ re-exporting its own modules is how a package shows its
    # names, not a circle: the edge from a package to its own modules is left out
    return {m: [t for t, top in targets.items() if t in graph and (top or not module_level_only)
                and not (m and _is(t, m))]
            for m, targets in graph.items()}


def test_no_import_circles():
    """No circle among modules, counting every import, those inside functions too."""
    assert _cycle(_edges(GRAPH, module_level_only=False)) == []


def test_no_circles_between_layers():
    edges: dict[str, set[str]] = {}
    for m, targets in GRAPH.items():
        if m in DEPRECATED:
            continue
        for t in targets:
            if t in GRAPH and layer(t) != layer(m):
                edges.setdefault(layer(m), set()).add(layer(t))
    assert _cycle({k: sorted(v) for k, v in edges.items()}) == []


def test_the_cycle_finder_finds_one():
    assert _cycle({"a": ["b"], "b": ["c"], "c": ["a"]}) == ["a", "b", "c", "a"]
    assert _cycle({"a": ["b"], "b": ["c"], "c": []}) == []
