"""The house has no import circle: no module of simplecar_env or agents imports, at any depth,
one that imports it back. Imports inside functions count: a circle held by them still ties
the files together (the 10-file circle of 0.3.0 ran through agents/ppo, specs, plotting and
compare's config that way)."""

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def import_graph() -> dict[str, set[str]]:
    """Module -> the project modules it imports (top level or inside functions)."""
    files = {}
    for package in ("simplecar_env", "agents"):
        for path in (ROOT / package).rglob("*.py"):
            name = ".".join(path.relative_to(ROOT).with_suffix("").parts)
            files[name.removesuffix(".__init__")] = path
    graph: dict[str, set[str]] = {name: set() for name in files}
    for name, path in files.items():
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                for alias in node.names:
                    target = f"{node.module}.{alias.name}"  # a submodule, or a name in one
                    graph[name].add(target if target in files else node.module)
            elif isinstance(node, ast.Import):
                graph[name].update(alias.name for alias in node.names)
        graph[name] = {m for m in graph[name] if m in files and m != name}
    return graph


def circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in sorted(graph[v]):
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
                found.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def test_the_finder_sees_a_circle_through_a_function_local_import():
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert circles(graph) == [["a", "b", "c"]]
    assert circles({"a": {"b"}, "b": set()}) == []


def test_no_module_imports_one_that_imports_it_back():
    graph = import_graph()
    assert "agents.sb3.train" in graph and "agents.sb3.algorithms" in graph["agents.sb3.train"]
    assert circles(graph) == []


# The floors of the house, lowest first: a module imports only from its own floor or below.
# `python -m MODULE` hands its arguments to agents.cli.main inside `if __name__ == "__main__"`:
# that hand-off is the entry point, not a dependency, and is not counted.
FLOORS = [
    ("simplecar_env",),
    ("agents.compat",),  # the 0.3 paths: a finder that imports the new modules by name only
    ("agents.evaluate", "agents.bounds", "agents.options", "agents.atomic", "agents.archives",
     "agents.provenance", "agents.extras", "agents.layouts", "agents.cli", "agents.configs",
     "agents.outputs"),
    ("agents.policies",),
    ("agents.plotting", "agents.suite"),
    ("agents.sb3",),
    ("agents.rl_zoo",),
    ("agents.evaluation", "agents.play"),  # play: a policy's ghost beside the player
    ("agents.experiments",),
    ("agents",),  # the package: it installs the finder
]  # fmt: skip


def floor_of(module: str) -> int:
    best, floor = -1, -1
    for k, names in enumerate(FLOORS):
        for name in names:
            if (module == name or module.startswith(name + ".")) and len(name) > best:
                best, floor = len(name), k
    assert floor >= 0, f"{module} stands on no floor of FLOORS"
    return floor


def _is_main_guard(node: ast.AST) -> bool:
    test = getattr(node, "test", None)
    return isinstance(node, ast.If) and "__main__" in ast.unparse(test) if test else False


def layered_graph() -> dict[str, set[str]]:
    """import_graph() without the imports inside ``if __name__ == "__main__"``."""
    graph = import_graph()
    for name in graph:
        path = ROOT / (name.replace(".", "/") + ".py")
        if not path.exists():
            path = ROOT / name.replace(".", "/") / "__init__.py"
        guarded = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if _is_main_guard(node):
                for sub in ast.walk(node):
                    if isinstance(sub, ast.ImportFrom) and sub.module:
                        guarded.add(sub.module)
        graph[name] -= guarded
    return graph


def test_no_module_imports_from_a_floor_above_its_own():
    up = [
        f"{a} -> {b}"
        for a, targets in layered_graph().items()
        for b in sorted(targets)
        if floor_of(b) > floor_of(a)
    ]
    assert up == []


def test_the_env_never_imports_the_agents():
    graph = import_graph()
    assert not [(a, b) for a in graph if a.startswith("simplecar_env") for b in graph[a]
                if b.startswith("agents")]  # fmt: skip
