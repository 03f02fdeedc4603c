"""Fails when a function is too long to read: Python under python/ over 80 lines, Rust under crates/*/src over
120 lines. A Rust function may be longer only when a comment right above it says why, starting with
`// long function:` (the SIMD kernels, where splitting would cost speed). `./dev test` runs it.

    python scripts/function_lengths.py [PY_LIMIT [RUST_LIMIT]]
"""

import ast
import re
import sys
from pathlib import Path

PY_LIMIT = int(sys.argv[1]) if len(sys.argv) > 1 else 80
RUST_LIMIT = int(sys.argv[2]) if len(sys.argv) > 2 else 120
ROOT = Path(__file__).resolve().parents[1]
RUST_FN = re.compile(r"^\s*(pub(\([^)]*\))?\s+)?(const\s+)?(unsafe\s+)?(extern\s+\"C\"\s+)?(async\s+)?fn\s+(\w+)")
EXEMPT = "// long function:"


def python_functions():
    for path in sorted((ROOT / "python").rglob("*.py")):
        if "proto_gen" in path.parts:
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                yield path, node.lineno, node.name, node.end_lineno - node.lineno + 1


def _code(line: str) -> str:
    """The line without comments and string/char literals, so their braces do not count."""
    line = re.sub(r'"(\\.|[^"\\])*"', '""', line)
    line = re.sub(r"'(\\.|[^'\\])'", "''", line)
    return re.sub(r"//.*", "", line)


def rust_functions():
    """(path, line, name, length, exempt) of every Rust fn with a body, by brace matching."""
    for path in sorted(ROOT.glob("crates/*/src/**/*.rs")):
        lines = path.read_text().split("\n")
        for i, line in enumerate(lines):
            m = RUST_FN.match(line)
            if not m:
                continue
            depth, started, j = 0, False, i
            while j < len(lines):
                code = _code(lines[j])
                for ch in code:
                    depth += (ch == "{") - (ch == "}")
                    started = started or ch == "{"
                if started and depth == 0:
                    break
                if not started and code.rstrip().endswith(";"):
                    break  # a declaration without a body (trait method)
                j += 1
            if started:
                above = [ln.strip() for ln in lines[max(0, i - 4):i]]
                exempt = any(ln.startswith(EXEMPT) for ln in above)
                yield path, i + 1, m.group(7), j - i + 1, exempt


def main() -> int:
    long = [f"{p.relative_to(ROOT)}:{ln} {name} {n} lines (limit {PY_LIMIT})"
            for p, ln, name, n in python_functions() if n > PY_LIMIT]
    long += [f"{p.relative_to(ROOT)}:{ln} fn {name} {n} lines (limit {RUST_LIMIT}; or say why: '{EXEMPT} …')"
             for p, ln, name, n, exempt in rust_functions() if n > RUST_LIMIT and not exempt]
    print("\n".join(long) or f"no Python function over {PY_LIMIT} lines, no Rust function over {RUST_LIMIT}")
    return 1 if long else 0


if __name__ == "__main__":
    sys.exit(main())
