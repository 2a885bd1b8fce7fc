"""Which skyloc module imports which (module-level, function-local and ``lazy("...")`` strings).

``python tools/import_map.py src/skyloc`` prints the count of imports between top-level packages,
then every upward one against the layering that tests/test_layering.py enforces (``LAYERS``), then
every planning -> mission one, then the re-exports kept at old import paths for one release
(``alias()`` / ``moved()`` of skyloc/_compat.py, listed apart). Imports under
``if TYPE_CHECKING:`` are annotations only and are not counted.
"""

from __future__ import annotations

import ast
import pathlib
import sys

#: The layering, lowest first: a module may import its own layer and any layer below, never above.
#: A top-level module (``skyloc/x.py``) or package (``skyloc/x/``) not listed is an error.
LAYERS: list[set[str]] = [
    {"exceptions", "reasons", "_io", "_json", "_validate", "seeding", "_compat"},
    {"scenario", "guards"},
    {"model"},
    {"field", "secure", "connectivity"},  # the world: geodesy, flight physics, files; distance bounding; meshes
    {"planning"},
    {"mission"},
    {"localize", "flightlog", "plotting", "viewer", "viewer_assets"},
    {"workflows", "testing"},
    {"experiments"},
    {"demo", "demo_mission"},
    {"cli", "__main__"},
]


def _target(mod: str, level: int, name: str | None, package: str) -> str | None:
    """The absolute module an ``import``/``from`` (or a ``lazy()`` string) names, if it is skyloc's."""
    if level:
        base = package.split(".")
        base = base[: len(base) - level + 1]
        full = ".".join(base + ([mod] if mod else []))
    else:
        full = mod
    if not full.startswith("skyloc"):
        return None
    return full


def _moved_target(node: ast.Call) -> str | None:
    """``moved("skyloc.x", ...)`` / ``alias(__name__, "skyloc.x")`` (skyloc/_compat.py): what an old path re-exports."""
    fn = node.func
    name = fn.id if isinstance(fn, ast.Name) else fn.attr if isinstance(fn, ast.Attribute) else ""
    args = [a.value for a in node.args if isinstance(a, ast.Constant) and isinstance(a.value, str)]
    if name in ("moved", "alias") and args:
        return str(args[-1] if name == "alias" else args[0])
    return None


def _type_checking_nodes(tree: ast.AST) -> set[int]:
    """The ids of the nodes under ``if TYPE_CHECKING:`` (annotations only, never imported at run time)."""
    out: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            for child in node.body:
                out |= {id(n) for n in ast.walk(child)}
    return out


def _lazy_string(node: ast.Call) -> tuple[str, int] | None:
    """``lazy("..mission.omni", "x")`` / ``lazy("skyloc.mission.omni", ...)``: (module, level)."""
    fn = node.func
    name = fn.id if isinstance(fn, ast.Name) else fn.attr if isinstance(fn, ast.Attribute) else ""
    if name not in ("lazy", "import_module") or not node.args:
        return None
    a = node.args[0]
    if not (isinstance(a, ast.Constant) and isinstance(a.value, str)):
        return None
    s = a.value
    level = len(s) - len(s.lstrip("."))
    return s.lstrip("."), level


def imports(root: pathlib.Path, compat: bool = False):
    """Yield ``(importer module, line, imported module)`` for every skyloc import under ``root``.

    With ``compat`` only the re-exports at old paths (``moved(...)``), which are not imports.
    """
    for f in sorted(root.rglob("*.py")):
        rel = f.relative_to(root.parent).with_suffix("")
        parts = list(rel.parts)
        is_pkg = parts[-1] == "__init__"
        if is_pkg:
            parts = parts[:-1]
        module = ".".join(parts)
        package = module if is_pkg else ".".join(parts[:-1])
        tree = ast.parse(f.read_text(), str(f))
        skip = _type_checking_nodes(tree)
        for node in ast.walk(tree):
            if id(node) in skip:
                continue
            if compat:
                t = _moved_target(node) if isinstance(node, ast.Call) else None
                if t:
                    yield module, node.lineno, t
                continue
            if isinstance(node, ast.Import):
                for a in node.names:
                    t = _target(a.name, 0, None, package)
                    if t:
                        yield module, node.lineno, t
            elif isinstance(node, ast.ImportFrom):
                t = _target(node.module or "", node.level, None, package)
                if t:
                    if t == "skyloc":
                        for a in node.names:  # from . import x / from skyloc import x: a module, or the root's
                            sub = root / a.name
                            is_mod = sub.is_dir() or sub.with_suffix(".py").exists()
                            yield module, node.lineno, f"skyloc.{a.name}" if is_mod else "skyloc"
                    else:
                        yield module, node.lineno, t
            elif isinstance(node, ast.Call):
                ls = _lazy_string(node)
                if ls:  # lazy() resolves a relative name against skyloc.planning (workflows/registry.py)
                    t = _target(ls[0], ls[1], None, "skyloc.planning" if ls[1] else package)
                    if t:
                        yield module, node.lineno, t


def top(module: str) -> str:
    """``skyloc.planning.auto`` -> ``planning``; ``skyloc`` -> ``""``."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else ""


def layer(name: str) -> int:
    """The index in :data:`LAYERS` of the top-level module ``name``; KeyError if it is in none."""
    for i, names in enumerate(LAYERS):
        if name in names:
            return i
    raise KeyError(name)


def upward(root: pathlib.Path):
    """The imports that go up the layering: ``(importer, line, imported)``; the root package is exempt."""
    for src, line, dst in imports(root):
        a, b = top(src), top(dst)
        if not a or not b or a == b:
            continue
        if layer(b) > layer(a):
            yield src, line, dst


def main(argv: list[str]) -> None:
    """Print the cross-package counts, the upward imports and the planning -> mission ones."""
    root = pathlib.Path(argv[1] if len(argv) > 1 else "src/skyloc")
    pairs: dict[tuple[str, str], int] = {}
    for src, _line, dst in imports(root):
        a, b = top(src), top(dst)
        if a and b and a != b:
            pairs[(a, b)] = pairs.get((a, b), 0) + 1
    print("cross-package imports (count):")
    for (a, b), n in sorted(pairs.items()):
        print(f"  {a} -> {b}: {n}")
    up = list(upward(root))
    print(f"upward imports against LAYERS: {len(up)}")
    for src, line, dst in up:
        print(f"  {src}:{line} -> {dst}")
    pm = [(s, ln, d) for s, ln, d in imports(root) if top(s) == "planning" and top(d) == "mission"]
    print(f"planning -> mission: {len(pm)}")
    for src, line, dst in pm:
        print(f"  {src}:{line} -> {dst}")
    cp = list(imports(root, compat=True))
    print(f"re-exports at old paths (one release): {len(cp)}")
    for src, line, dst in cp:
        print(f"  {src}:{line} -> {dst}")


if __name__ == "__main__":
    main(sys.argv)
