"""The package's imports flow one way: no cycles, no task importing another task, and importing torchrl_nav
(or one task) loads nothing it does not need.

Every ``import``/``from`` statement counts, wherever it is: at module level, inside functions (late imports)
and under ``if TYPE_CHECKING``, so a cycle cannot hide behind a function-level import."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "torchrl_nav"


def module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imported_modules(path: Path, modules: set[str]) -> set[str]:
    """The torchrl_nav modules ``path`` imports (``from a.b import c`` counts a.b.c when it is a module)."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names = [f"{node.module}.{alias.name}" for alias in node.names] + [node.module]
        else:
            continue
        for name in names:
            if name.startswith("torchrl_nav"):
                while name not in modules and "." in name:
                    name = name.rsplit(".", 1)[0]
                if name in modules:
                    found.add(name)
    return found


def import_graph() -> dict[str, set[str]]:
    files = {module_name(p): p for p in PACKAGE.rglob("*.py")}
    modules = set(files)
    graph = {name: imported_modules(path, modules) - {name} for name, path in files.items()}
    # importing a.b.c runs a/__init__ and a/b/__init__ first: that is part of the import, not a cycle
    for name, deps in graph.items():
        graph[name] = {d for d in deps if not name.startswith(d + ".")}
    return graph


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    state: dict[str, int] = {}  # 1: on the current path, 2: done
    stack: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        stack.append(node)
        for dep in sorted(graph.get(node, ())):
            if state.get(dep) == 1:
                return stack[stack.index(dep) :] + [dep]
            if dep not in state and (cycle := visit(dep)):
                return cycle
        stack.pop()
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state and (cycle := visit(node)):
            return cycle
    return None


def task_of(module: str) -> str | None:
    parts = module.split(".")
    return parts[2] if len(parts) > 2 and parts[1] == "tasks" else None


def test_the_package_has_no_import_cycle():
    assert find_cycle(import_graph()) is None, " -> ".join(find_cycle(import_graph()) or [])


def test_the_cycle_finder_finds_a_planted_cycle():
    graph = import_graph()
    graph["torchrl_nav.envs.task"].add("torchrl_nav.train")  # train -> ... -> envs.task -> train
    assert find_cycle(graph) is not None


def test_no_task_imports_another_task():
    crossing = [
        f"{module} imports {dep}"
        for module, deps in import_graph().items()
        for dep in deps
        if task_of(module) and task_of(dep) and task_of(dep) != task_of(module)
    ]
    assert not crossing


# a layer imports only itself and the layers listed; the core reaches "up" only for the registry (tasks/__init__.py,
# which imports no task) and the curriculum transform its builder wraps an env in
LAYERS = {
    "torchrl_nav.envs": {"torchrl_nav.envs", "torchrl_nav.tasks", "torchrl_nav.curriculum"},
    "torchrl_nav.sim": {"torchrl_nav.sim", "torchrl_nav.envs"},
    "torchrl_nav.models": {"torchrl_nav.models"},
    "torchrl_nav.algos": {"torchrl_nav.algos", "torchrl_nav.models"},
}
SHARED = ("torchrl_nav.errors", "torchrl_nav.schema", "torchrl_nav.numerics", "torchrl_nav.paths")
SHARED += ("torchrl_nav.kernels", "torchrl_nav.user_files")


@pytest.mark.parametrize("layer", sorted(LAYERS))
def test_layers_import_downwards_only(layer):
    allowed = LAYERS[layer]
    upward = [
        f"{module} imports {dep}"
        for module, deps in import_graph().items()
        if module == layer or module.startswith(layer + ".")
        for dep in deps
        if not dep.startswith(SHARED) and not any(dep == a or dep.startswith(a + ".") for a in allowed)
    ]
    assert not upward


def test_tasks_never_import_algorithms_or_the_training_loop():
    for module, deps in import_graph().items():
        if task_of(module) or module.startswith("torchrl_nav.sim"):
            assert not {d for d in deps if d.startswith(("torchrl_nav.algos", "torchrl_nav.train"))}, module


def loaded_after(statement: str) -> set[str]:
    code = f"import sys; {statement}; print('\\n'.join(sorted(sys.modules)))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    return set(out.split())


def test_importing_torchrl_nav_loads_no_task_and_no_heavy_library():
    loaded = loaded_after("import torchrl_nav")
    assert not {m for m in loaded if m.startswith("torchrl_nav.tasks.")}
    assert not {"numba", "torch", "mujoco", "torchrl"} & loaded


def test_building_one_task_imports_only_that_task():
    loaded = loaded_after("from torchrl_nav.envs.builder import make_task; make_task({'name': 'drone2d'}, 1)")
    tasks = {task_of(m) for m in loaded if task_of(m)}
    assert tasks == {"drone2d"}
