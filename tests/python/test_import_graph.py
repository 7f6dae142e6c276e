"""The library's import graph: every module of python/dlomimic (a package's `__init__` is a module),
its imports at module level and inside functions (not those under `if TYPE_CHECKING:`, which never
run), relative ones resolved; no cycle among the library's modules. `dlomimic._core`, the compiled
module, is a leaf."""
import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[2] / "python" / "dlomimic"

#: Cycles not broken yet, each the set of the modules on it; the test asserts exactly these, so
#: breaking one means deleting it here, and the set only shrinks.
KNOWN_CYCLES: set[frozenset[str]] = set()


def _module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def library_modules() -> dict[str, Path]:
    """Module name -> source file of every module of the package."""
    return {_module_name(path): path for path in sorted(PACKAGE.rglob("*.py"))}


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


class _Imports(ast.NodeVisitor):
    """The library modules one module imports."""

    def __init__(self, name: str, is_package: bool, modules):
        self.package = name if is_package else name.rpartition(".")[0]
        self.modules = modules
        self.found: set[str] = set()

    def visit_If(self, node: ast.If) -> None:
        if _is_type_checking(node.test):
            for child in node.orelse:
                self.visit(child)
        else:
            self.generic_visit(node)

    def visit_Import(self, node: ast.Import) -> None:
        for alias in node.names:
            self._add(alias.name)

    def visit_ImportFrom(self, node: ast.ImportFrom) -> None:
        if node.level:
            base = self.package.split(".")
            base = base[:len(base) - (node.level - 1)]
            base = ".".join(base + ([node.module] if node.module else []))
        else:
            base = node.module
        for alias in node.names:
            # `from package import submodule` depends on the submodule; `from module import name`
            # on the module (for a package: its __init__).
            if f"{base}.{alias.name}" in self.modules:
                self._add(f"{base}.{alias.name}")
            else:
                self._add(base)

    def _add(self, name: str) -> None:
        if name in self.modules:
            self.found.add(name)


def import_graph() -> dict[str, set[str]]:
    """Module -> the library modules it imports."""
    modules = library_modules()
    graph = {}
    for name, path in modules.items():
        visitor = _Imports(name, path.name == "__init__.py", modules)
        visitor.visit(ast.parse(path.read_text(), str(path)))
        graph[name] = visitor.found - {name}
    return graph


def cycles(graph: dict[str, set[str]]) -> set[frozenset[str]]:
    """The strongly connected components of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: set[frozenset[str]] = set()

    def visit(node: str) -> None:
        index[node] = low[node] = len(index)
        stack.append(node)
        on_stack.add(node)
        for target in sorted(graph[node]):
            if target not in index:
                visit(target)
                low[node] = min(low[node], low[target])
            elif target in on_stack:
                low[node] = min(low[node], index[target])
        if low[node] == index[node]:
            component = set()
            while True:
                member = stack.pop()
                on_stack.discard(member)
                component.add(member)
                if member == node:
                    break
            if len(component) > 1:
                found.add(frozenset(component))

    for node in sorted(graph):
        if node not in index:
            visit(node)
    return found


def test_the_walker_sees_relative_and_function_level_imports():
    graph = import_graph()
    assert "dlomimic.perception.camera" in graph["dlomimic.perception.detection"]
    assert "dlomimic.so3" in graph["dlomimic.perception.detection"]  # from .. import so3
    # VisionLocator imports the detection inside a method (OpenCV loads with its first frame).
    assert "dlomimic.perception.detection" in graph["dlomimic.perception.locators"]
    assert "dlomimic.perception" in graph["dlomimic.execution.session"]  # from .perception import MarkerNotFound
    assert not any(name.startswith("dlomimic._core") for targets in graph.values() for name in targets)


def test_the_cycle_finder_finds_a_cycle_and_not_a_diamond():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == {frozenset("abc")}
    assert cycles({"a": {"b", "c"}, "b": {"d"}, "c": {"d"}, "d": set()}) == set()


def test_the_perception_base_imports_no_detection_and_no_locator():
    graph = import_graph()
    assert not graph["dlomimic.perception.camera"] & {"dlomimic.perception", "dlomimic.perception.detection",
                                                      "dlomimic.perception.axis_fit", "dlomimic.perception.locators"}
    assert "dlomimic.perception.locators" not in graph["dlomimic.perception.detection"]


def test_no_library_module_is_longer_than_500_lines():
    lengths = {name: path.read_text().count("\n") for name, path in library_modules().items()}
    assert {name: lines for name, lines in lengths.items() if lines > 500} == {}


def test_no_import_cycle_among_library_modules():
    found = cycles(import_graph())
    assert found == KNOWN_CYCLES, (
        "new cycles: " + "; ".join(" <-> ".join(sorted(c)) for c in found - KNOWN_CYCLES)
        + " | cycles broken (delete them from KNOWN_CYCLES): "
        + "; ".join(" <-> ".join(sorted(c)) for c in KNOWN_CYCLES - found))
