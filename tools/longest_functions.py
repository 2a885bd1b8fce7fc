"""The longest functions of a source tree (def to last line): ``python tools/longest_functions.py src/skyloc [N]``.

With ``--args``, the widest signatures instead (parameters of the ``def``, ``self``/``cls`` not counted):
``python tools/longest_functions.py src/skyloc [N] --args``.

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
            rows.append((n, f"{f.relative_to(root)}:{node.name}"))
for n, name in sorted(rows, reverse=True)[: int(argv[1]) if len(argv) > 1 else 10]:
    print(n, name)
if width:
    print(f"functions with >= 10 parameters: {sum(n >= 10 for n, _ in rows)}")
