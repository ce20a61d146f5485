"""The package's structure: every module imports on its own, no import cycles, and the names
the README's examples use are available from ``import hipocp``."""

from __future__ import annotations

import ast
import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

import hipocp

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "hipocp"
README = ROOT / "README.md"


def module_names() -> list[str]:
    """Every module of the package, by dotted name (packages by their ``__init__``)."""
    names = []
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = list(path.relative_to(ROOT).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        names.append(".".join(parts))
    return names


MODULES = module_names()


def _is_type_checking(node: ast.If) -> bool:
    test = node.test
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def _top_level_imports(tree: ast.Module):
    """Import statements run when the module is imported: the module body, and the bodies of
    ``if``/``try`` blocks at module level (not ``if TYPE_CHECKING:``, which never runs, and
    not imports inside functions or classes, which run when they are called)."""
    stack = list(tree.body)
    while stack:
        node = stack.pop()
        if isinstance(node, ast.Import | ast.ImportFrom):
            yield node
        elif isinstance(node, ast.If) and not _is_type_checking(node):
            stack.extend(node.body + node.orelse)
        elif isinstance(node, ast.Try):
            stack.extend(node.body + node.orelse + node.finalbody)
            for handler in node.handlers:
                stack.extend(handler.body)


def import_graph() -> dict[str, set[str]]:
    """Module -> the package modules it imports at module level.

    ``from hipocp.a import b`` points at ``hipocp.a.b`` when that is a module, else at
    ``hipocp.a``. The implicit import of a parent package's ``__init__`` is left out: it is
    part of importing any submodule and is a cycle only when an ``__init__`` imports eagerly,
    which the fresh-interpreter test below would show.
    """
    modules = set(MODULES)
    graph = {}
    for name in MODULES:
        path = PACKAGE.parent / (name.replace(".", "/") + ".py")
        is_package = not path.exists()
        if is_package:
            path = PACKAGE.parent / name.replace(".", "/") / "__init__.py"
        tree = ast.parse(path.read_text(), str(path))
        here = name if is_package else name.rpartition(".")[0]
        edges = set()
        for node in _top_level_imports(tree):
            if isinstance(node, ast.Import):
                targets = [alias.name for alias in node.names]
            else:
                base = node.module or ""
                if node.level:
                    parent = here.rsplit(".", node.level - 1)[0] if node.level > 1 else here
                    base = f"{parent}.{base}" if base else parent
                targets = [
                    f"{base}.{alias.name}" if f"{base}.{alias.name}" in modules else base
                    for alias in node.names
                ]
            edges |= {t for t in targets if t in modules and t != name}
        graph[name] = edges
    return graph


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One import cycle of ``graph`` (depth-first search), or ``None``."""
    state: dict[str, int] = {}  # 1: on the current path, 2: done
    path: list[str] = []

    def visit(node):
        state[node] = 1
        path.append(node)
        for nxt in sorted(graph[node]):
            if state.get(nxt) == 1:
                return path[path.index(nxt) :] + [nxt]
            if nxt not in state and (cycle := visit(nxt)):
                return cycle
        state[node] = 2
        path.pop()
        return None

    for node in sorted(graph):
        if node not in state and (cycle := visit(node)):
            return cycle
    return None


def test_the_module_list_is_complete():
    assert "hipocp.solve" in MODULES and "hipocp.contact.foundation" in MODULES
    assert len(MODULES) > 40


def test_the_cycle_finder_finds_a_cycle():
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": set()}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b"}, "b": set()}) is None


def test_no_import_cycles_between_modules():
    graph = import_graph()
    assert graph["hipocp.solve"] >= {"hipocp.nlp", "hipocp.results"}
    cycle = find_cycle(graph)
    assert cycle is None, "import cycle: " + " -> ".join(cycle)


def test_every_module_imports_in_a_fresh_interpreter():
    """Each module imported first in its own interpreter, so that no module relies on another
    having been imported before it (an import cycle shows up here as an ImportError)."""
    script = (
        "import importlib, json, sys, traceback\n"
        "failed = {}\n"
        "for name in json.loads(sys.argv[1]):\n"
        "    try:\n"
        "        importlib.import_module(name)\n"
        "    except Exception:\n"
        "        failed[name] = traceback.format_exc(limit=3)\n"
        "    for loaded in [m for m in sys.modules if m.startswith('hipocp')]:\n"
        "        del sys.modules[loaded]\n"
        "print(json.dumps(failed))\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", script, json.dumps(MODULES)],
        capture_output=True,
        text=True,
        check=True,
        cwd=ROOT,
    )
    failed = json.loads(done.stdout.strip().splitlines()[-1])
    assert failed == {}, "\n".join(f"{k}:\n{v}" for k, v in failed.items())


def test_import_hipocp_is_cheap():
    done = subprocess.run(
        [sys.executable, "-c", "import sys, hipocp; print(sorted(sys.modules))"],
        capture_output=True,
        text=True,
        check=True,
    )
    loaded = done.stdout
    for heavy in ("casadi", "matplotlib", "scipy", "meshio"):
        assert f"'{heavy}'" not in loaded, heavy


def readme_names() -> set[str]:
    """Names the README's Python examples import from the package's core modules."""
    names = set()
    for block in re.findall(r"```python\n(.*?)```", README.read_text(), re.S):
        for node in ast.walk(ast.parse(block)):
            if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("hipocp."):
                module = node.module
                for alias in node.names:
                    if f"{module}.{alias.name}" not in MODULES:  # not a submodule
                        names.add(alias.name)
            elif isinstance(node, ast.Attribute) and getattr(node.value, "id", "") == "hipocp":
                names.add(node.attr)
    return names


def test_readme_names_work_from_import_hipocp():
    names = readme_names()
    assert {"solve", "default_problem", "Term", "builtin_term"} <= names
    for name in sorted(names | {"Problem", "Results", "Trial", "Model", "Cartilage"}):
        assert name in hipocp.__all__, name
        assert getattr(hipocp, name) is not None


def test_hipocp_solve_stays_the_solver_after_its_module_is_imported():
    import hipocp.solve  # rebinds the package attribute to the module
    from hipocp.solve import solve as solve_function

    problem = hipocp.default_problem(n_instants=2)
    results = hipocp.solve(problem, progress=False)
    assert isinstance(results, hipocp.Results)
    assert results.n_instants == 2 and callable(solve_function)


@pytest.mark.parametrize("name", ["no_such_name", "np"])
def test_unknown_names_are_refused(name):
    with pytest.raises(AttributeError, match=f"no attribute '{name}'"):
        getattr(hipocp, name)


def test_plain_pytest_runs_the_slow_tests_too():
    """CI runs plain ``python -m pytest``: the configuration must not deselect ``slow``."""
    text = (ROOT / "pyproject.toml").read_text()
    addopts = re.search(r"^addopts = (.*)$", text, re.M)
    assert re.search(r'^markers = \[.*"slow:', text, re.M)
    assert addopts is None or "slow" not in addopts.group(1)
    assert "-m" not in (ROOT / ".ci" / "run").read_text().split("python -m pytest")[-1].split()


SCRIPTS = sorted(p for p in (ROOT / "problems").glob("*.py") if p.name != "__init__.py")
STILL_LONG = {"make_representative_stance.py"}  # its logic is moving into hipocp.generic


@pytest.mark.parametrize("path", SCRIPTS, ids=[p.stem for p in SCRIPTS])
def test_problem_scripts_are_thin(path):
    """A problem script parses arguments, calls the library and writes: a ``main()``, a
    ``__main__`` guard, and under 150 lines."""
    text = path.read_text()
    tree = ast.parse(text)
    assert any(isinstance(n, ast.FunctionDef) and n.name == "main" for n in tree.body)
    assert 'if __name__ == "__main__":' in text
    if path.name not in STILL_LONG:
        assert len(text.splitlines()) < 150, f"{path.name}: {len(text.splitlines())} lines"
