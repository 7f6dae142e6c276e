"""The shipped .pyi stubs of the compiled core match it: every runtime name has a stub and every
stub a runtime name (module level for dlomimic._core, _core.sim and _core.so3; class members too
for _core.sim and _core.so3)."""
import ast
import inspect
from pathlib import Path

import pytest

import dlomimic
from dlomimic import _core

STUBS = Path(dlomimic.__file__).parent / "_core"


def stub_tree(name):
    return ast.parse((STUBS / name).read_text())


def stub_names(body):
    """Names a stub declares: classes, functions, annotated attributes (`x: float`) and explicit
    re-exports (`from . import sim as sim`); a plain `X = ...` is a typing alias of the stub."""
    names = set()
    for node in body:
        if isinstance(node, (ast.ClassDef, ast.FunctionDef)):
            names.add(node.name)
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            names.add(node.target.id)
        elif isinstance(node, ast.ImportFrom) and node.level == 1:
            names.update(a.asname for a in node.names if a.asname == a.name)
    return {n for n in names if not (n.startswith("__") and n != "__version__")}


def runtime_names(obj):
    return {n for n in dir(obj) if not n.startswith("_")} | ({"__version__"} if obj is _core else set())


@pytest.mark.parametrize("module, stub", [(_core, "__init__.pyi"), (_core.sim, "sim.pyi"), (_core.so3, "so3.pyi"),
                                          (_core.remote, "remote.pyi")])
def test_every_runtime_name_has_a_stub_and_every_stub_a_runtime_name(module, stub):
    names = stub_names(stub_tree(stub).body)
    runtime = runtime_names(module)
    assert runtime - names == set(), f"{module.__name__}: no stub for"
    assert names - runtime == set(), f"{stub}: stubs without a runtime name"


@pytest.mark.parametrize("module, stub", [(_core.sim, "sim.pyi"), (_core.remote, "remote.pyi")])
def test_every_class_member_has_a_stub(module, stub):
    for node in stub_tree(stub).body:
        if not isinstance(node, ast.ClassDef):
            continue
        cls = getattr(module, node.name)
        runtime = {n for n in vars(cls) if not n.startswith("_")}  # its own members (bases: their stubs)
        names = stub_names(node.body)
        assert runtime - names == set(), f"{node.name}: no stub for"
        assert names - runtime == set(), f"{node.name}: stubs without a runtime member"


def test_the_stubs_are_package_data():
    pyproject = (Path(__file__).parents[2] / "pyproject.toml").read_text()
    assert '"_core/*.pyi"' in pyproject
