"""The package's layout: one namespace, one direction of imports, no cycles.

Reads the installed package's modules with ``ast`` (every import, including those inside
functions; ``if TYPE_CHECKING:`` blocks are annotations only and are left out).
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

import mukade

ROOT = Path(mukade.__file__).resolve().parent
#: the package's subpackages, as pyproject.toml lists them, and their folders
PACKAGES = {"mukade": "", "mukade.sim": "sim", "mukade.analysis": "analysis",
            "mukade.scene": "scene", "mukade.render": "render", "mukade.report": "report",
            "mukade.jobs": "jobs", "mukade.jobs.format": "jobs/format",
            "mukade.jobs.engine": "jobs/engine", "mukade.jobs.runner": "jobs/runner"}
#: the layers, lowest first: each imports only those before it
LAYERS = ("mukade.sim", "mukade.analysis", "mukade.scene", "mukade.render", "mukade.report",
          "mukade.jobs")
#: the libraries of drawing and rendering, and the cluster
RENDERERS = ("mitsuba", "drjit", "OpenImageIO", "imageio_ffmpeg")
#: what each layer may not import (prefixes of module names), besides the layers above it
FORBIDDEN = {
    "mukade.errors": ("mukade",),
    "mukade.names": ("mukade",),
    "mukade.files": ("mukade.sim", "mukade.scene", "mukade.render", "mukade.jobs"),
    "mukade.sim": ("trimesh", *RENDERERS, "matplotlib", "ray"),
    "mukade.analysis": ("trimesh", *RENDERERS, "matplotlib", "ray"),
    "mukade.scene": (*RENDERERS, "matplotlib", "ray"),
    # the renderer knows nothing of gaits, metrics or job files
    "mukade.render": ("mukade.sim", "mukade.analysis", "matplotlib", "ray"),
    "mukade.report": ("mitsuba", "drjit", "ray"),
    "mukade.jobs.format": ("mukade.jobs.engine", "mukade.jobs.runner", "mukade.report",
                           "mitsuba", "drjit", "ray"),
    # the engine has nothing centipede-specific: it imports only the package's own helpers
    "mukade.jobs.engine": ("mukade.sim", "mukade.analysis", "mukade.scene", "mukade.render",
                           "mukade.report", "mukade.jobs.format", "mukade.jobs.runner"),
}
for _i, _layer in enumerate(LAYERS):
    FORBIDDEN[_layer] = FORBIDDEN.get(_layer, ()) + LAYERS[_i + 1:]
#: the most lines a module has: one subject a file
FILE_LINES = 600
#: the most lines a function has, outside the numerical kernels below
FUNCTION_LINES = 60
#: the numerical kernels that may be longer, each with why it stays whole: an iteration whose
#: state is a handful of arrays, split only by passing them all back and forth
KERNELS = {
    "mukade.sim.friction.torque_balance": "Newton's method on the body's velocity and yaw "
                                          "rate, with its line search, in one loop",
    "mukade.sim.friction._median_xy": "the dry-friction median: Newton steps with halvings "
                                      "and a Weiszfeld fall-back, vectorised over sets",
    "mukade.sim.ik.ccd_planar": "cyclic coordinate descent of a leg's two pitch joints, "
                                "vectorised over every leg at once",
}


def modules() -> dict[str, Path]:
    out = {}
    for package, folder in PACKAGES.items():
        for path in sorted((ROOT / folder).glob("*.py")):
            name = package if path.stem == "__init__" else f"{package}.{path.stem}"
            out[name] = path
    return out


def _type_checking(node: ast.If) -> bool:
    test = node.test
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def imports_of(name: str, path: Path) -> set[str]:
    """The modules ``name`` imports (absolute names; relative imports resolved)."""
    package = name if path.stem == "__init__" else name.rpartition(".")[0]
    found: set[str] = set()

    def visit(node):
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.If) and _type_checking(child):
                for other in child.orelse:
                    visit(other)
                continue
            if isinstance(child, ast.Import):
                found.update(alias.name for alias in child.names)
            elif isinstance(child, ast.ImportFrom):
                if child.level:
                    base = package.split(".")
                    base = base[:len(base) - child.level + 1]
                    module = ".".join(base + ([child.module] if child.module else []))
                else:
                    module = child.module
                found.add(module)
                # `from . import x` / `from .pkg import mod`: the submodule is imported too
                for alias in child.names:
                    found.add(f"{module}.{alias.name}")
            visit(child)
    visit(ast.parse(path.read_text(), str(path)))
    return found


@pytest.fixture(scope="module")
def graph() -> dict[str, set[str]]:
    mods = modules()
    return {name: {m for m in imports_of(name, path) if m in mods} | {
        m for m in imports_of(name, path) if not m.startswith("mukade")}
        for name, path in mods.items()}


def test_modules_are_short():
    long = [f"{name}: {lines} lines" for name, path in modules().items()
            if (lines := len(path.read_text().splitlines())) > FILE_LINES]
    assert not long, "\n".join(long)


def functions(name: str, path: Path):
    """(qualified name, lines) of every function of a module, methods as Class.method."""
    def visit(node, prefix):
        for child in ast.iter_child_nodes(node):
            if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef)):
                yield f"{prefix}.{child.name}", child.end_lineno - child.lineno + 1
                yield from visit(child, f"{prefix}.{child.name}")
            elif isinstance(child, ast.ClassDef):
                yield from visit(child, f"{prefix}.{child.name}")
    yield from visit(ast.parse(path.read_text()), name)


def test_functions_are_short_but_the_named_kernels():
    found = dict(f for name, path in modules().items() for f in functions(name, path))
    long = [f"{name}: {lines} lines" for name, lines in found.items()
            if lines > FUNCTION_LINES and name not in KERNELS]
    assert not long, "\n".join(long)
    # a kernel that is gone, or has become short, leaves the list
    assert not [k for k in KERNELS if found.get(k, 0) <= FUNCTION_LINES], KERNELS


def test_the_package_has_every_layer():
    names = modules()
    for package in PACKAGES:
        assert package in names, package
    assert {"mukade.errors", "mukade.__main__", "mukade.jobs.format.spec",
            "mukade.jobs.runner.cli", "mukade.scene.frames", "mukade.render.integrator",
            "mukade.analysis.metrics", "mukade.report.tables", "mukade.jobs.engine.ledger",
            "mukade.render.pipeline"} <= set(names)


def within(name: str, prefix: str) -> bool:
    return name == prefix or name.startswith(prefix + ".")


def test_layers_import_only_downwards(graph):
    bad = [f"{name} imports {m}"
           for name, imported in graph.items()
           for layer, banned in FORBIDDEN.items() if within(name, layer)
           for m in imported if any(within(m, b) for b in banned)]
    assert not bad, "\n".join(sorted(bad))


def test_nothing_below_the_runner_imports_it(graph):
    for name, imported in graph.items():
        if not name.startswith("mukade.jobs.runner") and name != "mukade.__main__":
            assert not [m for m in imported if m.startswith("mukade.jobs.runner")], name


def test_no_import_cycles(graph):
    internal = {n: {m for m in deps if m in graph} for n, deps in graph.items()}
    # a package imports its own submodules' names; that is not a cycle of code
    for name, deps in internal.items():
        deps.discard(name)
    state: dict[str, int] = {}
    cycles = []

    def walk(node, stack):
        state[node] = 1
        stack.append(node)
        for nxt in sorted(internal[node]):
            if state.get(nxt) == 1:
                cycles.append(stack[stack.index(nxt):] + [nxt])
            elif nxt not in state:
                walk(nxt, stack)
        stack.pop()
        state[node] = 2
    for node in sorted(internal):
        if node not in state:
            walk(node, [])
    assert not cycles, "\n".join(" -> ".join(c) for c in cycles)


def test_the_old_top_level_names_are_gone(tmp_path):
    """Installed, only `mukade` is importable: `import sim` fails outside the source tree."""
    for name in ("sim", "analysis", "scene", "render", "report", "jobs"):
        res = subprocess.run([sys.executable, "-c", f"import {name}"], cwd=tmp_path,
                             capture_output=True, text=True)
        assert res.returncode != 0 and "No module named" in res.stderr, name
    res = subprocess.run([sys.executable, "-c", "import mukade.sim, mukade.jobs.runner.cli"],
                         cwd=tmp_path, capture_output=True, text=True)
    assert res.returncode == 0, res.stderr


def test_python_dash_m_runs_the_command_line(tmp_path):
    res = subprocess.run([sys.executable, "-m", "mukade", "--version"], cwd=tmp_path,
                         capture_output=True, text=True)
    assert res.returncode == 0 and res.stdout.startswith("mukade ")


#: the leg controllers' names, and the branches on them that stay above sim/, each with why
CONTROLLER_NAMES = {"ik", "fk", "physics"}
NAME_BRANCHES = {
    "mukade.analysis.metrics.controller": "a trajectory of an earlier mukade stored no `legs`; "
                                          "its IK and FK rows are told apart by the residual",
}


def _names_a_controller(node) -> bool:
    if isinstance(node, ast.Constant):
        return node.value in CONTROLLER_NAMES
    if isinstance(node, (ast.Tuple, ast.List, ast.Set)):
        return any(_names_a_controller(e) for e in node.elts)
    return False


def _is_legs(node) -> bool:
    return (isinstance(node, ast.Attribute) and node.attr == "legs") or (
        isinstance(node, ast.Name) and node.id in ("legs", "kind"))


def test_nothing_above_sim_branches_on_a_controller_name():
    """Above sim/, a controller is asked through sim/controllers.py's registry: no comparison
    of a model's legs with a controller's name, and no table of names looked up by legs."""
    found = []
    for name, path in modules().items():
        if within(name, "mukade.sim"):
            continue
        tree = ast.parse(path.read_text())
        for fn in ast.walk(tree):
            if not isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)):
                continue
            for node in ast.walk(fn):
                operands = ([node.left, *node.comparators] if isinstance(node, ast.Compare)
                            else [])
                branch = (any(map(_names_a_controller, operands)) and any(map(_is_legs, operands)))
                lookup = (isinstance(node, ast.Subscript) and isinstance(node.value, ast.Dict)
                          and any(_names_a_controller(k) for k in node.value.keys if k))
                if (branch or lookup) and f"{name}.{fn.name}" not in NAME_BRANCHES:
                    found.append(f"{name}.{fn.name}, line {node.lineno}")
    assert not found, "\n".join(found)


def test_the_tests_mirror_the_package():
    """tests/ is laid out like the package, and a lower layer's tests build their models,
    scenes and pipelines from the lower layers (tests/helpers/build.py): none imports the
    job format, the engine or the commands."""
    tests = Path(__file__).resolve().parents[1]
    if not (tests / "helpers").is_dir():
        pytest.skip("no tests/ source tree")
    for folder in ("sim", "analysis", "scene", "render", "report", "jobs/format",
                   "jobs/engine", "jobs/runner", "system", "project"):
        assert list((tests / folder).glob("test_*.py")), folder
    found = []
    for layer in ("sim", "analysis", "scene", "render", "report"):
        for path in sorted((tests / layer).glob("*.py")):
            found += [f"{path.relative_to(tests)} imports {m}"
                      for m in imports_of(f"tests.{layer}.{path.stem}", path)
                      if within(m, "mukade.jobs")]
    assert not found, "\n".join(found)
