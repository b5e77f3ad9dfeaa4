"""Print the biggest dashboard modules and functions (web/msk_web/static/*.js, vendor/
left out), as tools/size_report.py does for Python and C.

    python tools/js_size_report.py [--top N] [--check]

A function is a ``function name(``, a ``name = (...) =>`` / ``name = async (...) =>`` or
a method ``name(...) {`` whose line opens a brace; its length runs to the line where that
brace closes (braces in strings and comments are counted too: an estimate, good to a
line or two). With ``--check`` it fails (exit 1) on a module over 400 lines or a function
over 60.
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

STATIC = Path(__file__).resolve().parents[1] / "web" / "msk_web" / "static"
MAX_MODULE = 400
MAX_FUNCTION = 60
_START = re.compile(r"^\s*(?:export\s+)?(?:async\s+)?(?:function\s+(\w+)\s*\("
                    r"|(?:const|let)\s+(\w+)\s*=\s*(?:async\s*)?\(?[^=]*\)?\s*=>\s*\{"
                    r"|(\w+)\s*\([^;]*\)\s*\{\s*$)")
_KEYWORDS = {"if", "for", "while", "switch", "catch", "return", "else"}


def functions(path: Path) -> list[tuple[int, str]]:
    """(length, name) of every function found in ``path``."""
    lines = path.read_text().splitlines()
    out = []
    for i, line in enumerate(lines):
        m = _START.match(line)
        if not m or "{" not in line:
            continue
        name = next(g for g in m.groups() if g)
        if name in _KEYWORDS:
            continue
        depth = 0
        for j in range(i, len(lines)):
            depth += lines[j].count("{") - lines[j].count("}")
            if depth <= 0:
                out.append((j - i + 1, f"{path.name}:{name}"))
                break
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--top", type=int, default=10)
    ap.add_argument("--check", action="store_true")
    args = ap.parse_args(argv)
    files = sorted(p for p in STATIC.glob("*.js"))
    modules = sorted(((len(p.read_text().splitlines()), p.name) for p in files), reverse=True)
    funcs = sorted((f for p in files for f in functions(p)), reverse=True)
    print(f"biggest modules (lines), of {len(modules)}:")
    for n, name in modules[:args.top]:
        print(f"  {n:5d}  {name}")
    print(f"biggest functions (lines), of {len(funcs)}:")
    for n, name in funcs[:args.top]:
        print(f"  {n:5d}  {name}")
    bad = [f"{name}: {n} lines" for n, name in modules if n > MAX_MODULE]
    bad += [f"{name}: {n} lines" for n, name in funcs if n > MAX_FUNCTION]
    if args.check and bad:
        print("over the limits:\n  " + "\n  ".join(bad), file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
