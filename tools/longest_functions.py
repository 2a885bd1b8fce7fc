"""The longest functions of a source tree (def to last line): ``python tools/longest_functions.py src/skyloc [N]``.

A review aid for keeping functions small (issue 9's before/after list was made with it).
"""

import ast
import pathlib
import sys

root = pathlib.Path(sys.argv[1])
rows = []
for f in root.rglob("*.py"):
    for node in ast.walk(ast.parse(f.read_text())):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            rows.append((node.end_lineno - node.lineno + 1, f"{f.relative_to(root)}:{node.name}"))
for n, name in sorted(rows, reverse=True)[: int(sys.argv[2]) if len(sys.argv) > 2 else 10]:
    print(n, name)
