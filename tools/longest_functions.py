"""The longest functions of a source tree (def to last line): ``python tools/longest_functions.py src/skyloc [N]``.

With ``--args``, the widest signatures instead (parameters of the ``def``, ``self``/``cls`` not counted):
``python tools/longest_functions.py src/skyloc [N] --args``; the count of those with >= 10 is split
into CLI commands (``cli/``: typer's one parameter per option), compiled kernels (decorated with
numba's ``njit``/``jit``/``vectorize`` or registered with a ``LazyKernels``: plain arrays in, no
objects) and the rest of the library. Kernels defined in a factory function and compiled there are
not recognized (they count as library).

A review aid for keeping functions small (issue 9's before/after list was made with it; issue 22's
signatures too).
"""

import ast
import pathlib
import sys

argv = [a for a in sys.argv[1:] if a != "--args"]
width = "--args" in sys.argv[1:]
root = pathlib.Path(argv[0])
rows = []
for f in root.rglob("*.py"):
    for node in ast.walk(ast.parse(f.read_text())):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            if width:
                a = node.args
                names = [x.arg for x in (*a.posonlyargs, *a.args, *a.kwonlyargs)] + [
                    x.arg for x in (a.vararg, a.kwarg) if x is not None]
                n = len([x for x in names if x not in ("self", "cls")])
            else:
                n = node.end_lineno - node.lineno + 1
            deco = " ".join(ast.unparse(d) for d in node.decorator_list)
            kernel = any(k in deco for k in ("jit", "vectorize", "KERNELS.register", "kernels.register"))
            kind = "cli" if f.relative_to(root).parts[0] == "cli" else "kernel" if kernel else "library"
            rows.append((n, f"{f.relative_to(root)}:{node.name}", kind))
for n, name, kind in sorted(rows, reverse=True)[: int(argv[1]) if len(argv) > 1 else 10]:
    print(n, name, f"({kind})" if width else "")
if width:
    wide = [kind for n, _, kind in rows if n >= 10]
    print(f"functions with >= 10 parameters: {len(wide)} (cli commands {wide.count('cli')}, compiled kernels "
          f"{wide.count('kernel')}, library {wide.count('library')})")
