"""The package's layers: core -> world -> task -> app, each module importing
only its own layer and those before it (lazy imports inside functions
included), and core importing no simulator at all."""

import ast
import json
import os
import pathlib
import subprocess
import sys

import pytest

PACKAGE = pathlib.Path(__file__).resolve().parents[1] / "cgda_gym"
LAYERS = ["core", "world", "task", "app"]
SIMULATORS = {"mujoco", "gymnasium"}


def imports(path: pathlib.Path):
    """(module imported, line) for every import in the file, absolute names."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    package = ["cgda_gym", *path.relative_to(PACKAGE).parent.parts]
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield alias.name, node.lineno
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[:len(package) - node.level + 1]
                name = ".".join(base + ([node.module] if node.module else []))
            else:
                name = node.module
            if node.module is None:  # from . import x
                for alias in node.names:
                    yield f"{name}.{alias.name}", node.lineno
            else:
                yield name, node.lineno


def layer_of(module: str):
    parts = module.split(".")
    if parts[0] != "cgda_gym" or len(parts) < 2:
        return None
    return parts[1] if parts[1] in LAYERS else None


@pytest.mark.parametrize("layer", LAYERS)
def test_each_layer_imports_only_the_layers_before_it(layer):
    allowed = set(LAYERS[:LAYERS.index(layer) + 1])
    wrong = []
    for path in sorted((PACKAGE / layer).rglob("*.py")):     # subpackages too (app/bench, ...)
        for module, line in imports(path):
            target = layer_of(module)
            if target is not None and target not in allowed:
                wrong.append(f"{path.relative_to(PACKAGE)}:{line} imports {module}")
            if layer == "core" and module.split(".")[0] in SIMULATORS:
                wrong.append(f"{path.relative_to(PACKAGE)}:{line} imports {module}")
    assert wrong == []


#: the most lines a module of cgda_gym or agents may have: past it, a module holds two jobs
MAX_MODULE_LINES = 450


def test_no_module_is_over_450_lines():
    modules = [*PACKAGE.rglob("*.py"), *(PACKAGE.parent / "agents").rglob("*.py")]
    long = {str(p.relative_to(PACKAGE.parent)): n for p in modules
            if (n := len(p.read_text(encoding="utf-8").splitlines())) > MAX_MODULE_LINES}
    assert long == {}


#: what the agents may import of cgda_gym: the shared checks, errors, limits and SB3 threads, nothing of a layer
AGENTS_MAY_IMPORT = {"cgda_gym", "cgda_gym.errors", "cgda_gym.limits", "cgda_gym.validation",
                     "cgda_gym.writes", "cgda_gym.sb3_threads"}


def test_the_agents_see_only_their_problem():
    """agents/ (lazy imports included) imports no layer of cgda_gym: an agent
    is told everything through its Problem (replay's demonstration, the RL
    agents' make_env), so no agent reads the task layer."""
    wrong = []
    for path in sorted((PACKAGE.parent / "agents").rglob("*.py")):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            names = [a.name for a in node.names] if isinstance(node, ast.Import) else \
                [node.module] if isinstance(node, ast.ImportFrom) and not node.level else []
            for name in names:
                if name and name.split(".")[0] == "cgda_gym" and name not in AGENTS_MAY_IMPORT:
                    wrong.append(f"agents/{path.relative_to(PACKAGE.parent / 'agents')}:{node.lineno} "
                                 f"imports {name}")
    assert wrong == []


def _python(code: str, folder) -> str:
    """What ``code`` prints in a fresh process of this checkout."""
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                          cwd=folder, env={**os.environ, "PYTHONPATH": str(PACKAGE.parent)}).stdout


def test_import_agents_loads_no_layer_and_no_simulator(tmp_path):
    """``import agents`` (and the agents' modules) is their protocol and the
    optimizers: of cgda_gym only its package (which registers CGDA-v0 with
    gymnasium) and the shared checks and errors, no layer, no simulator and
    no learning library."""
    code = ("import sys, json, agents, agents.ga, agents.cmaes, agents.random_search, agents.replay; "
            "agents.make('ga', agents.Problem(dimension=6)).ask(); "
            "print(json.dumps(sorted(m for m in sys.modules if m.split('.')[0] in "
            "('mujoco', 'torch', 'stable_baselines3') or m.split('.')[:2] in "
            "[['cgda_gym', layer] for layer in ('core', 'world', 'task', 'app')])))")
    out = _python(code, tmp_path)
    assert json.loads(out) == []


def test_import_cgda_gym_registers_the_builtin_ids_without_their_layer(tmp_path):
    """``import cgda_gym`` registers CGDA-v0 and CGDA-<Name>-v0 of the built-in
    four (named in the package, each the spec's own gym_id) and imports no
    layer; a public name loads its module on first use."""
    code = ("import sys, json, gymnasium, cgda_gym; "
            "ids = sorted(i for i in gymnasium.registry if i.startswith('CGDA-')); "
            "layers = sorted({m.split('.')[1] for m in sys.modules if m.startswith('cgda_gym.') "
            "and m.split('.')[1] in ('core', 'world', 'task', 'app')}); "
            "cgda_gym.FeatureTrajectory; from cgda_gym import get_action; "
            "print(json.dumps([ids, layers, 'cgda_gym.task.registry' in sys.modules]))")
    out = _python(code, tmp_path)
    from cgda_gym import BUILTIN_ACTIONS
    from cgda_gym.task.actions import BUILTIN

    assert BUILTIN_ACTIONS == tuple(spec.name for spec in BUILTIN)
    assert json.loads(out) == [sorted(["CGDA-v0", *(spec.gym_id for spec in BUILTIN)]), [], True]


def _graph(lazy: bool) -> dict:
    """module -> the cgda_gym modules it imports (at module level, or anywhere with ``lazy``)."""
    modules = {".".join(p.relative_to(PACKAGE.parent).with_suffix("").parts).removesuffix(".__init__"): p
               for p in PACKAGE.rglob("*.py")}
    graph = {}
    for name, path in modules.items():
        tree = ast.parse(path.read_text(encoding="utf-8"))
        top = {node.lineno for node in tree.body if isinstance(node, (ast.Import, ast.ImportFrom))}
        targets = set()
        for module, line in imports(path):
            if not lazy and line not in top:
                continue
            parts = module.split(".")
            for k in range(len(parts), 1, -1):   # the longest known module it names
                if ".".join(parts[:k]) in modules:
                    targets.add(".".join(parts[:k]))
                    break
        graph[name] = targets - {name}
    return graph


def _cycles(graph: dict) -> list:
    """The strongly connected components of more than one module (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = set()
            while True:
                w = stack.pop()
                on.discard(w)
                component.add(w)
                if w == v:
                    break
            if len(component) > 1:
                out.append(sorted(component))
    for v in sorted(graph):
        if v not in index:
            visit(v)
    return sorted(out)


def test_no_import_circle():
    """No two modules import each other, at import time or in the lazy
    imports inside functions (core's files: the classes build themselves from
    core.formats, which imports neither, and core.io is the public face)."""
    assert _cycles(_graph(lazy=False)) == []
    assert _cycles(_graph(lazy=True)) == []


def test_no_module_imports_another_modules_private_name():
    """A name with a leading underscore is its module's own: another module
    that needs it is a sign that it belongs elsewhere, or is public. Private
    modules (``_dtw_kernels``) are imported whole or by their public names."""
    found = []
    for path in [*PACKAGE.rglob("*.py"), *(PACKAGE.parent / "agents").rglob("*.py")]:
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ImportFrom) and node.module is not None:
                for alias in node.names:
                    if alias.name.startswith("_") and not alias.name.startswith("__"):
                        found.append(f"{path.relative_to(PACKAGE.parent)}:{node.lineno} {alias.name}")
    assert found == []
