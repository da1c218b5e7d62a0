"""The layout rules (docs/design.md, "Layout"), checked on the sources: no import circle between modules,
no module over 400 lines, and a package's tests import only that package and the packages it stands on
(its package.xml's dependencies, transitively); cross-package tests live in tests/, rclpy's in tests/ros."""

import ast
import re
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src"
PACKAGES = {d.name: d / d.name for d in SRC.iterdir() if (d / d.name / "__init__.py").exists()}
MAX_LINES = 400


def _imports(path: Path) -> set[str]:
    """Every absolute import of the file, at any depth (a lazy import closes a circle too), as module names
    and as module.name (``from a import b`` may import the module a.b)."""
    out: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out |= {node.module} | {f"{node.module}.{a.name}" for a in node.names}
    return out


def _modules() -> dict[str, Path]:
    out = {}
    for package in PACKAGES.values():
        for f in package.rglob("*.py"):
            name = ".".join(f.relative_to(package.parent).with_suffix("").parts)
            out[name.removesuffix(".__init__")] = f
    return out


def _setup_requires(package: str) -> set[str]:
    listed = re.search(r"install_requires=\[(.*?)\]", (SRC / package / "setup.py").read_text(), re.S)
    return {n for n in re.findall(r'"([a-z_]+)', listed.group(1)) if n in PACKAGES} if listed else set()


def _manifest_depends(package: str) -> set[str]:
    text = (SRC / package / "package.xml").read_text()
    return {n for n in re.findall(r"<(?:exec_)?depend>([a-z_]+)</", text) if n in PACKAGES}


def _requires(package: str) -> set[str]:
    """The project's packages ``package`` stands on (its package.xml), transitively."""
    direct = _manifest_depends(package)
    return direct.union(*(_requires(d) for d in direct))


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan's algorithm, iterative)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found = []
    for root in graph:
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = len(index)
        stack.append(root)
        on_stack.add(root)
        while work:
            v, children = work[-1]
            child = next(children, None)
            if child is None:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[v])
                if low[v] == index[v]:
                    component = []
                    while True:
                        w = stack.pop()
                        on_stack.discard(w)
                        component.append(w)
                        if w == v:
                            break
                    if len(component) > 1:
                        found.append(sorted(component))
            elif child not in index:
                index[child] = low[child] = len(index)
                stack.append(child)
                on_stack.add(child)
                work.append((child, iter(sorted(graph[child]))))
            elif child in on_stack:
                low[v] = min(low[v], index[child])
    return found


def test_the_cycle_finder_finds_a_circle():
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert _cycles({"a": {"b"}, "b": set()}) == []


def test_no_import_circles():
    modules = _modules()
    graph = {m: {i for i in _imports(f) if i in modules and i != m} for m, f in modules.items()}
    assert _cycles(graph) == []


@pytest.mark.parametrize("package", sorted(PACKAGES))
def test_no_module_over_400_lines(package):
    long = {str(f.relative_to(SRC)): n for f in PACKAGES[package].rglob("*.py")
            if (n := len(f.read_text().splitlines())) > MAX_LINES}
    assert not long


@pytest.mark.parametrize("package", sorted(PACKAGES))
def test_a_packages_tests_import_only_what_it_stands_on(package):
    allowed = {package} | _requires(package)
    above = {f.name: sorted({i.split(".")[0] for i in _imports(f)} & set(PACKAGES) - allowed)
             for f in (SRC / package / "test").glob("*.py")}
    assert not {k: v for k, v in above.items() if v}


@pytest.mark.parametrize("package", sorted(PACKAGES))
def test_setup_py_requires_no_project_package_its_manifest_does_not(package):
    assert _setup_requires(package) <= _manifest_depends(package)


def test_glintguard_sim_s_subpackages_stand_in_layers():
    """Collapsed to glintguard_sim's subpackages and top-level modules (world, perception, flight, experiments,
    live, bags, mission, cli, node), the imports still form no circle: each part stands on those below it."""
    modules = _modules()

    def part(name: str) -> str:
        return ".".join(name.split(".")[:2])

    graph: dict[str, set[str]] = {}
    for m, f in modules.items():
        if m.startswith("glintguard_sim."):
            graph.setdefault(part(m), set()).update(
                part(i) for i in _imports(f) if i in modules and i.startswith("glintguard_sim.") and part(i) != part(m))
    assert len(graph) > 5 and _cycles(graph) == []
