"""Architecture guard (docs/architecture.md, DESIGN.md "Layout"): small modules, no import cycles,
a small Tracker, and the public API at the top of the package.

The code checked is the ``sss`` package Python finds (``PYTHONPATH=<src>`` chooses it): the src
root is resolved from that package's ``__file__``. Run as a script for a report without pytest:

    PYTHONPATH=/work/main/src python tests/test_layout.py
"""
from __future__ import annotations

import ast
import functools
import importlib.util
import sys
from pathlib import Path

MAX_MODULE_LINES = 400
MAX_TRACKER_LINES = 250  # the class spans fewer lines than this


@functools.lru_cache(maxsize=None)
def _tree(path: Path) -> ast.Module:
    return ast.parse(path.read_text(encoding="utf-8"), filename=str(path))


def package_dir() -> Path:
    """src/sss of the ``sss`` package that ``import sss`` would load (its ``__file__``'s folder)."""
    spec = importlib.util.find_spec("sss")
    assert spec is not None and spec.origin, "no importable sss package (set PYTHONPATH=<src>)"
    return Path(spec.origin).resolve().parent


def modules(pkg: Path | None = None) -> dict[str, Path]:
    """{dotted module name: file} of every .py under the package; a package's __init__ is the package."""
    pkg = pkg or package_dir()
    out = {}
    for path in sorted(pkg.rglob("*.py")):
        parts = (pkg.name,) + path.relative_to(pkg).with_suffix("").parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


def _resolve(name: str, known) -> str | None:
    """The longest prefix of dotted ``name`` that is one of the ``known`` modules (None: not ours)."""
    parts = name.split(".")
    while parts:
        candidate = ".".join(parts)
        if candidate in known:
            return candidate
        parts.pop()
    return None


def imports(module: str, path: Path, known, root: str = "sss") -> list[tuple[str, int]]:
    """(imported module, line) of every import of an ``sss`` module in ``path``, at any depth
    (inside functions, classes, ``if`` and ``try`` blocks too); relative imports resolved."""
    tree = _tree(path)
    is_package = path.name == "__init__.py"
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = module.split(".") if is_package else module.split(".")[:-1]
                base = base[:len(base) - (node.level - 1)] if node.level > 1 else base
                prefix = ".".join(base + ([node.module] if node.module else []))
            else:
                prefix = node.module or ""
            # `from X import name`: the submodule X.name when there is one, else X itself
            names = [f"{prefix}.{alias.name}" if f"{prefix}.{alias.name}" in known else prefix
                     for alias in node.names]
        else:
            continue
        for name in names:
            if name == root or name.startswith(root + "."):
                target = _resolve(name, known)
                if target is not None and target != module:
                    out.append((target, node.lineno))
    return out


def import_graph(pkg: Path | None = None) -> tuple[dict[str, set], dict]:
    """({module: {modules it imports}}, {(a, b): (file, line) of the first such import})."""
    mods = modules(pkg)
    root = next(iter(mods)).split(".")[0] if mods else "sss"
    graph, where = {m: set() for m in mods}, {}
    for m, path in mods.items():
        for target, line in imports(m, path, mods, root):
            graph[m].add(target)
            where.setdefault((m, target), (path, line))
    return graph, where


def strongly_connected(graph: dict[str, set]) -> list[list[str]]:
    """Tarjan's strongly connected components (iterative), each sorted; only those of size > 1."""
    index, low, on_stack, stack, out, counter = {}, {}, set(), [], [], [0]
    for start in sorted(graph):
        if start in index:
            continue
        work = [(start, iter(sorted(graph[start])))]
        index[start] = low[start] = counter[0]
        counter[0] += 1
        stack.append(start)
        on_stack.add(start)
        while work:
            node, children = work[-1]
            for child in children:
                if child not in index:
                    index[child] = low[child] = counter[0]
                    counter[0] += 1
                    stack.append(child)
                    on_stack.add(child)
                    work.append((child, iter(sorted(graph[child]))))
                    break
                if child in on_stack:
                    low[node] = min(low[node], index[child])
            else:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[node])
                if low[node] == index[node]:
                    component = []
                    while True:
                        member = stack.pop()
                        on_stack.discard(member)
                        component.append(member)
                        if member == node:
                            break
                    if len(component) > 1:
                        out.append(sorted(component))
    return sorted(out)


def a_cycle(graph: dict[str, set], component: list[str]) -> list[str]:
    """One shortest cycle through the component's first module, as [a, b, ..., a]."""
    members, start = set(component), component[0]
    previous, frontier = {start: None}, [start]
    while frontier:
        nxt = []
        for node in frontier:
            for child in sorted(graph[node] & members):
                if child == start:
                    path = [node]
                    while previous[path[-1]] is not None:
                        path.append(previous[path[-1]])
                    return path[::-1] + [start]
                if child not in previous:
                    previous[child] = node
                    nxt.append(child)
        frontier = nxt
    return component


def describe_cycles(pkg: Path | None = None) -> list[str]:
    graph, where = import_graph(pkg)
    lines = []
    for component in strongly_connected(graph):
        cycle = a_cycle(graph, component)
        steps = ", ".join(f"{a} -> {b} ({where[(a, b)][0].name}:{where[(a, b)][1]})"
                          for a, b in zip(cycle, cycle[1:]))
        lines.append(f"{len(component)} modules {{{', '.join(component)}}}; a cycle: {steps}")
    return lines


def long_modules(pkg: Path | None = None) -> list[tuple[str, int]]:
    out = []
    for name, path in modules(pkg).items():
        n = len(path.read_text(encoding="utf-8").splitlines())
        if n > MAX_MODULE_LINES:
            out.append((name, n))
    return sorted(out, key=lambda item: -item[1])


def tracker_classes(pkg: Path | None = None) -> list[tuple[str, int, int]]:
    """(module, first line, lines spanned) of every ``class Tracker`` (decorators included)."""
    out = []
    for name, path in modules(pkg).items():
        for node in ast.walk(_tree(path)):
            if isinstance(node, ast.ClassDef) and node.name == "Tracker":
                first = min([node.lineno] + [d.lineno for d in node.decorator_list])
                out.append((name, first, node.end_lineno - first + 1))
    return out


# ---------------------------------------------------------------- the tests

def test_no_module_over_400_lines():
    offenders = long_modules()
    print("\n".join(f"{name}: {n} lines" for name, n in offenders))
    assert not offenders, (f"modules over {MAX_MODULE_LINES} lines: "
                           + ", ".join(f"{name} ({n})" for name, n in offenders))


def test_no_import_cycle():
    cycles = describe_cycles()
    print("\n".join(cycles))
    assert not cycles, "import cycles among sss modules:\n" + "\n".join(cycles)


def test_tracker_is_small():
    found = tracker_classes()
    assert found, f"no class Tracker under {package_dir()}"
    big = [f"{m}:{line} spans {n} lines" for m, line, n in found if n >= MAX_TRACKER_LINES]
    assert not big, f"class Tracker must span under {MAX_TRACKER_LINES} lines: " + "; ".join(big)


def test_public_api():
    from sss import SkeletonParams, Tracker, skeletonize_video  # noqa: F401


def test_the_guard_sees_relative_and_function_level_imports(tmp_path):
    """The cycle finder on a planted package: relative imports of every form, one inside a function."""
    pkg = tmp_path / "sss"
    (pkg / "run").mkdir(parents=True)
    files = {
        "__init__.py": "from .run import driver\n",
        "params.py": "X = 1\n",
        "run/__init__.py": "",
        "run/driver.py": "from ..params import X\nfrom . import chunks\n",
        "run/chunks.py": "def f():\n    from sss.run.driver import g\n",
        "cli.py": "import sss.run.driver\nfrom sss import params\n",
    }
    for name, text in files.items():
        (pkg / name).write_text(text)
    graph, _ = import_graph(pkg)
    assert graph["sss"] == {"sss.run.driver"}
    assert graph["sss.run.driver"] == {"sss.params", "sss.run.chunks"}
    assert graph["sss.cli"] == {"sss.run.driver", "sss.params"}
    assert strongly_connected(graph) == [["sss.run.chunks", "sss.run.driver"]]
    assert describe_cycles(pkg)[0].endswith("sss.run.chunks -> sss.run.driver (chunks.py:2), "
                                            "sss.run.driver -> sss.run.chunks (driver.py:2)")


def main() -> int:
    pkg = package_dir()
    print(f"package: {pkg}")
    failed = 0
    for test in (test_no_module_over_400_lines, test_no_import_cycle, test_tracker_is_small, test_public_api):
        try:
            test()
            print(f"PASS {test.__name__}")
        except Exception as exc:  # AssertionError, ImportError
            failed += 1
            print(f"FAIL {test.__name__}: {type(exc).__name__}: {exc}")
    print(f"Tracker: {tracker_classes(pkg)}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
