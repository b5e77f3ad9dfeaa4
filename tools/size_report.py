"""Print the biggest product modules and functions (Python and the C core).

    python tools/size_report.py [--top N] [--check] [ROOT]

With ``--check`` it fails (exit 1) on a module over ``MAX_MODULE`` lines or a function
over ``MAX_FUNCTION`` lines that is not one of the ``KNOWN`` exceptions (``make lint``).
The dashboard's JavaScript is not counted.

Lines of a module are its physical lines (``wc -l``). A Python function's length is
``end_lineno - lineno + 1`` of its ``def`` (decorators excluded, nested functions counted
both on their own and inside their parent). A C function is a line at column 0 that opens
a brace after a parameter list, up to the ``}`` at column 0 that closes it.
"""

from __future__ import annotations

import argparse
import ast
import re
import sys
from pathlib import Path

PACKAGES = ("model", "services", "worker", "api", "web", "cli", "pyapi")
MAX_MODULE = 400
MAX_FUNCTION = 60
# Known exceptions to the limits: none since issue 12 split the API, the store and the CLI.
KNOWN: set[str] = set()
_C_START = re.compile(r"^[A-Za-z_][\w \*]*?\b(\w+)\s*\(")


def python_functions(path: Path) -> list[tuple[int, str]]:
    """(length, qualified name) of every function in ``path``."""
    tree = ast.parse(path.read_text(), filename=str(path))
    out: list[tuple[int, str]] = []

    def visit(node: ast.AST, prefix: str) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef):
                name = f"{prefix}{child.name}"
                out.append((int(child.end_lineno or child.lineno) - child.lineno + 1, name))
                visit(child, name + ".")
            elif isinstance(child, ast.ClassDef):
                visit(child, f"{prefix}{child.name}.")

    visit(tree, "")
    return out


def c_functions(path: Path) -> list[tuple[int, str]]:
    """(length, name) of every top-level C function definition in ``path``."""
    lines = path.read_text().splitlines()
    out: list[tuple[int, str]] = []
    i = 0
    while i < len(lines):
        m = _C_START.match(lines[i])
        if m is None or lines[i].startswith(("typedef", "#", "return")):
            i += 1
            continue
        j = i
        while j < len(lines) and "{" not in lines[j] and ";" not in lines[j]:
            j += 1
        if j == len(lines) or "{" not in lines[j]:
            i = j + 1
            continue
        k = j
        while k < len(lines) and not (lines[k].startswith("}") or (
                k == j and lines[k].rstrip().endswith("}"))):
            k += 1
        out.append((k - i + 1, m.group(1)))
        i = k + 1
    return out


def over_limits(modules: list[tuple[int, Path]], funcs: list[tuple[int, str]]) -> list[str]:
    """The modules and functions over the limits that are not ``KNOWN``."""
    out = [f"module {rel}: {n} lines > {MAX_MODULE}" for n, rel in modules
           if n > MAX_MODULE and str(rel) not in KNOWN]
    out += [f"function {name}: {n} lines > {MAX_FUNCTION}" for n, name in funcs
            if n > MAX_FUNCTION and name not in KNOWN]
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("root", nargs="?", default=Path(__file__).resolve().parents[1], type=Path)
    ap.add_argument("--top", type=int, default=15)
    ap.add_argument("--check", action="store_true", help="fail on sizes over the limits")
    args = ap.parse_args()
    root: Path = args.root
    files = sorted(p for pkg in PACKAGES for pattern in ("*.py", "*.c", "*.h")
                   for p in (root / pkg).rglob(pattern) if "_build" not in p.parts)
    modules = sorted(((len(p.read_text().splitlines()), p.relative_to(root)) for p in files),
                     reverse=True)
    funcs: list[tuple[int, str]] = []
    for p in files:
        rel = p.relative_to(root)
        found = python_functions(p) if p.suffix == ".py" else (
            c_functions(p) if p.suffix == ".c" else [])
        funcs += [(n, f"{rel}:{name}") for n, name in found]
    funcs.sort(reverse=True)
    print(f"biggest modules (lines), of {len(files)}:")
    for n, rel in modules[: args.top]:
        print(f"  {n:5d}  {rel}")
    print(f"biggest functions (lines), of {len(funcs)}:")
    for n, name in funcs[: args.top]:
        print(f"  {n:5d}  {name}")
    if not args.check:
        return 0
    bad = over_limits(modules, funcs)
    for line in bad:
        print(f"size_report: {line}", file=sys.stderr)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
