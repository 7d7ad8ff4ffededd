"""The studio's modules import each other without a circle (module-level and function-level
imports alike): the scene builders live in ``figures.py``, so ``app.py`` sits on top alone."""

import ast
from pathlib import Path

STUDIO = Path(__file__).resolve().parents[2] / "src" / "manikin" / "studio"


def _graph() -> dict[str, set[str]]:
    mods = {}
    for p in STUDIO.rglob("*.py"):
        parts = list(p.relative_to(STUDIO).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        mods[".".join(parts)] = p
    edges: dict[str, set[str]] = {m: set() for m in mods}
    for m, p in mods.items():
        pkg = m.split(".") if p.name == "__init__.py" else m.split(".")[:-1]
        pkg = [x for x in pkg if x]
        for node in ast.walk(ast.parse(p.read_text(encoding="utf-8"))):
            if not isinstance(node, ast.ImportFrom) or node.level == 0:
                continue
            up = node.level - 1
            if up > len(pkg):
                continue  # outside the studio (manikin's core)
            base = pkg[:len(pkg) - up]
            target = ".".join(base + (node.module.split(".") if node.module else []))
            for c in [target] + [f"{target}.{a.name}".lstrip(".") for a in node.names]:
                if c in mods and c != m:
                    edges[m].add(c)
    return edges


def _cycle(edges):
    """One import circle as a list of modules, or ``None``."""
    state: dict[str, int] = {}
    path: list[str] = []

    def visit(m):
        state[m] = 1
        path.append(m)
        for n in sorted(edges[m]):
            if state.get(n) == 1:
                return path[path.index(n):] + [n]
            if n not in state:
                found = visit(n)
                if found:
                    return found
        state[m] = 2
        path.pop()
        return None

    for m in sorted(edges):
        if m not in state:
            found = visit(m)
            if found:
                return found
    return None


def test_the_studio_has_no_import_circle():
    edges = _graph()
    assert "app" in edges and "panels.session" in edges and "exchange" in edges
    assert "figures" in edges["exchange"]  # what used to close app -> panels -> exchange -> app
    assert _cycle(edges) is None, " -> ".join(_cycle(edges))
    assert not [m for m, e in edges.items() if "app" in e], "nothing imports app.py"


def test_the_cycle_finder_finds_a_circle():
    assert _cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert _cycle({"a": {"b"}, "b": set()}) is None
