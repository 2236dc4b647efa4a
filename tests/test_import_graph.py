"""The import graph drawn from the code: no cycle between any two modules (docs/architecture.md).

The layers themselves are import-linter contracts (.importlinter, run by the test command);
this adds what they do not cover: cycles inside a package."""

from __future__ import annotations

import grimp

PACKAGES = (
    "vines_msgs_py",
    "vines_theory",
    "vines_rig_sim",
    "vines_pll_node",
    "vines_decay_analyzer",
    "vines_experiment",
    "vines_ros",
    "vines_cli",
)


def strongly_connected(graph) -> list[set[str]]:
    """Tarjan's components with more than one module (iterative: no recursion limit)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[set[str]] = []
    for root in sorted(graph.modules):
        if root in index:
            continue
        work = [(root, iter(sorted(graph.find_modules_directly_imported_by(root))))]
        index[root] = low[root] = len(index)
        stack.append(root)
        on_stack.add(root)
        while work:
            node, children = work[-1]
            child = next(children, None)
            if child is not None:
                if child not in index:
                    index[child] = low[child] = len(index)
                    stack.append(child)
                    on_stack.add(child)
                    work.append(
                        (child, iter(sorted(graph.find_modules_directly_imported_by(child))))
                    )
                elif child in on_stack:
                    low[node] = min(low[node], index[child])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[node])
            if low[node] == index[node]:
                component = set()
                while True:
                    member = stack.pop()
                    on_stack.discard(member)
                    component.add(member)
                    if member == node:
                        break
                if len(component) > 1:
                    found.append(component)
    return found


def test_no_module_imports_itself_through_others():
    graph = grimp.build_graph(*PACKAGES, cache_dir=None)
    assert strongly_connected(graph) == []


def test_the_cycle_finder_finds_a_cycle():
    class Graph:
        def __init__(self, edges: dict[str, set[str]]) -> None:
            self.edges = edges
            self.modules = set(edges)

        def find_modules_directly_imported_by(self, module):
            return self.edges[module]

    cyclic = Graph({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}})  # a -> b -> c -> a
    assert strongly_connected(cyclic) == [{"a", "b", "c"}]
    assert strongly_connected(Graph({"a": {"b"}, "b": set()})) == []


def test_every_package_exports_its_public_api():
    """``from vines_rig_sim import ImpactPlant`` and kin: every name in ``__all__`` resolves."""
    import importlib

    for package in PACKAGES:
        module = importlib.import_module(package)
        missing = [name for name in getattr(module, "__all__", []) if not hasattr(module, name)]
        assert not missing, f"{package}: {missing}"
    for package in ("vines_msgs_py", "vines_theory", "vines_rig_sim", "vines_pll_node",
                    "vines_decay_analyzer", "vines_experiment", "vines_ros"):  # fmt: skip
        assert importlib.import_module(package).__all__, package
