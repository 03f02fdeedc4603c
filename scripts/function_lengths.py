"""Lists Python functions under python/ longer than a limit (default 80 lines)."""

import ast
import sys
from pathlib import Path

LIMIT = int(sys.argv[1]) if len(sys.argv) > 1 else 80
long = []
for path in sorted(Path("python").rglob("*.py")):
    if "proto_gen" in path.parts:
        continue
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            n = node.end_lineno - node.lineno + 1
            if n > LIMIT:
                long.append(f"{path}:{node.lineno} {node.name} {n} lines")
print("\n".join(long) or f"no function over {LIMIT} lines")
sys.exit(1 if long else 0)
