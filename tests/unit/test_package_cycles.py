"""No import cycles between the top-level parts of auvcli (issue 11, item 5).

The nodes are the top-level subpackages and modules of ``auvcli`` (``config``, ``control``,
``vehicle``, ``trim``, ...); an edge a -> b is any ``import`` / ``from ... import`` statement
(module level or inside a function) in a module of a that names a module of b. The graph
must be acyclic: e.g. ``config`` may build the library's specs (config -> control), but
nothing in the library may import ``config``.
"""

from __future__ import annotations

import ast
from pathlib import Path

import auvcli

ROOT = Path(auvcli.__file__).resolve().parent


def _node(module: str, root: Path) -> str | None:
    parts = module.split(".")
    if len(parts) < 2 or parts[0] != "auvcli":
        return None
    top = parts[1]
    return top if (root / top).is_dir() or (root / f"{top}.py").is_file() else None


def import_graph(root: Path = ROOT) -> dict[str, dict[str, set[str]]]:
    """a -> b -> {modules of a importing b} over the top-level parts of the package."""
    edges: dict[str, dict[str, set[str]]] = {}
    for f in sorted(root.rglob("*.py")):
        rel = f.relative_to(root.parent).with_suffix("")
        mod = ".".join(rel.parts).removesuffix(".__init__")
        src = _node(mod, root)
        if src is None:
            continue
        for n in ast.walk(ast.parse(f.read_text(encoding="utf-8"))):
            if isinstance(n, ast.Import):
                targets = [a.name for a in n.names]
            elif isinstance(n, ast.ImportFrom) and n.module and n.level == 0:
                targets = [n.module]
            else:
                continue
            for t in targets:
                dst = _node(t, root)
                if dst is not None and dst != src:
                    edges.setdefault(src, {}).setdefault(dst, set()).add(mod)
    return edges


def find_cycle(edges: dict[str, dict[str, set[str]]]) -> list[str] | None:
    """One cycle ``[a, b, ..., a]`` of the graph, or ``None`` (depth-first search)."""
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(v: str) -> list[str] | None:
        state[v] = 1
        stack.append(v)
        for w in sorted(edges.get(v, {})):
            if state.get(w) == 1:
                return stack[stack.index(w):] + [w]
            if w not in state:
                found = visit(w)
                if found:
                    return found
        stack.pop()
        state[v] = 2
        return None

    for v in sorted(edges):
        if v not in state:
            found = visit(v)
            if found:
                return found
    return None


def test_no_cycle_between_top_level_parts():
    edges = import_graph()
    cycle = find_cycle(edges)
    if cycle:
        detail = "; ".join(f"{a} -> {b} in {sorted(edges[a][b])}" for a, b in zip(cycle, cycle[1:], strict=False))
        raise AssertionError(f"import cycle {' -> '.join(cycle)}: {detail}")


#: The edge that parses configs and the public entry points built on it: the only parts that may import config.
EDGE = ("config", "cli", "api", "__main__")


def test_library_does_not_import_config():
    """Specs are parsed at the edge: no domain package (every top-level part of auvcli but the config
    reader, the CLI and the public API) imports config; they take specs."""
    edges = import_graph()
    domain = sorted({f.stem if f.is_file() else f.name for f in ROOT.iterdir()
                     if (f.is_dir() and (f / "__init__.py").is_file()) or (f.suffix == ".py" and f.stem != "__init__")}
                    - set(EDGE))
    assert {"sweep", "montecarlo", "study", "paper", "autopilot", "mission", "report", "simulate"} <= set(domain)
    bad = {part: sorted(edges[part]["config"]) for part in domain if "config" in edges.get(part, {})}
    assert not bad, bad


def test_the_config_check_can_fail(tmp_path):
    """The check itself can fail: a domain module of a scratch package that imports config is found."""
    pkg = tmp_path / "auvcli"
    for name, body in (("config", "x = 1\n"), ("sweep", "def f():\n    from auvcli.config import x\n")):
        (pkg / name).mkdir(parents=True)
        (pkg / name / "__init__.py").write_text(body)
    (pkg / "__init__.py").write_text("")
    assert import_graph(pkg)["sweep"] == {"config": {"auvcli.sweep"}}


def test_the_cycle_finder_finds_a_cycle(tmp_path):
    """The check itself can fail: a two-package cycle written to a scratch package is found."""
    pkg = tmp_path / "auvcli"
    for name, body in (("a", "from auvcli.b import x\n"), ("b", "import auvcli.a\nx = 1\n")):
        (pkg / name).mkdir(parents=True)
        (pkg / name / "__init__.py").write_text(body)
    (pkg / "__init__.py").write_text("")
    assert find_cycle(import_graph(pkg)) == ["a", "b", "a"]
