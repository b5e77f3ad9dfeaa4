"""A small renderer of the Go-template subset the Helm chart uses, for machines
without ``helm`` (the tests use ``helm template`` where it exists).

Supported: ``{{ }}`` with ``-`` trimming, comments, if/else/with/define/end,
pipelines, parentheses, fields of ``.`` (``.Values.a.b``), string and number
literals, and the functions include, toYaml, nindent, indent, quote, default,
printf, mul, not, trunc, trimSuffix, replace. A field missing from the values
is an error here (Helm would render it empty): a typo in a template fails.
"""

from __future__ import annotations

import json
import re
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

_TAG = re.compile(r"\{\{(-\s)?(.*?)(\s-)?\}\}", re.DOTALL)


class TemplateError(ValueError):
    pass


@dataclass
class _Node:
    kind: str  # text, action, if, with, define
    arg: str = ""
    body: list[_Node] = field(default_factory=list)
    orelse: list[_Node] = field(default_factory=list)


def _lex(src: str) -> list[tuple[str, str]]:
    out: list[tuple[str, str]] = []
    pos = 0
    trim_next = False
    for m in _TAG.finditer(src):
        text = src[pos:m.start()]
        if trim_next:
            text = text.lstrip()
        if m.group(1):
            text = text.rstrip()
        out.append(("text", text))
        out.append(("tag", m.group(2).strip()))
        trim_next = bool(m.group(3))
        pos = m.end()
    tail = src[pos:]
    out.append(("text", tail.lstrip() if trim_next else tail))
    return out


def _parse(tokens: list[tuple[str, str]]) -> tuple[list[_Node], dict[str, list[_Node]]]:
    defines: dict[str, list[_Node]] = {}
    root: list[_Node] = []
    stack: list[tuple[_Node | None, list[_Node]]] = [(None, root)]
    for kind, value in tokens:
        current = stack[-1][1]
        if kind == "text":
            if value:
                current.append(_Node("text", value))
            continue
        if value.startswith("/*"):
            continue
        word, _, rest = value.partition(" ")
        if word in ("if", "with", "define"):
            node = _Node(word, rest.strip())
            if word != "define":
                current.append(node)
            stack.append((node, node.body))
        elif word == "else":
            node_or_none = stack[-1][0]
            if node_or_none is None or node_or_none.kind not in ("if", "with"):
                raise TemplateError("else outside if/with")
            stack[-1] = (node_or_none, node_or_none.orelse)
        elif word == "end":
            if len(stack) == 1:
                raise TemplateError("end without a block")
            node_or_none, _ = stack.pop()
            assert node_or_none is not None
            if node_or_none.kind == "define":
                defines[json.loads(node_or_none.arg)] = node_or_none.body
        else:
            current.append(_Node("action", value))
    if len(stack) != 1:
        raise TemplateError(f"unclosed block: {stack[-1][0]}")
    return root, defines


def _truthy(v: Any) -> bool:
    return v not in (None, False, 0, "", [], {})


def _text(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, dict | list):
        return json.dumps(v)
    return str(v)


def _to_yaml(v: Any) -> str:
    return yaml.safe_dump(v, default_flow_style=False, sort_keys=True).rstrip("\n")


def _split(s: str, sep: str) -> list[str]:
    """Split ``s`` at ``sep`` outside quotes and parentheses."""
    parts, depth, quote, cur = [], 0, False, ""
    for ch in s:
        if ch == '"' and not cur.endswith("\\"):
            quote = not quote
        elif not quote and ch == "(":
            depth += 1
        elif not quote and ch == ")":
            depth -= 1
        if ch == sep and depth == 0 and not quote:
            parts.append(cur)
            cur = ""
        else:
            cur += ch
    parts.append(cur)
    return [p.strip() for p in parts if p.strip()]


def _args(s: str) -> list[str]:
    toks, depth, quote, cur = [], 0, False, ""
    for ch in s:
        if ch == '"':
            quote = not quote
        if not quote and ch == "(":
            depth += 1
        if not quote and ch == ")":
            depth -= 1
        if ch == " " and depth == 0 and not quote:
            if cur:
                toks.append(cur)
            cur = ""
        else:
            cur += ch
    if cur:
        toks.append(cur)
    return toks


class Renderer:
    def __init__(self, values: dict[str, Any], release: dict[str, Any],
                 chart: dict[str, Any]) -> None:
        self.root = {"Values": values, "Release": release, "Chart": chart}
        self.defines: dict[str, list[_Node]] = {}
        self.funcs: dict[str, Callable[..., Any]] = {
            "toYaml": _to_yaml,
            "nindent": lambda n, s: "\n" + "\n".join(" " * n + line if line else line
                                                     for line in str(s).split("\n")),
            "indent": lambda n, s: "\n".join(" " * n + line for line in str(s).split("\n")),
            "quote": lambda v: json.dumps(_text(v)),
            "default": lambda d, v=None: v if _truthy(v) else d,
            "printf": lambda fmt, *a: fmt.replace("%d", "%s") % tuple(_text(x) for x in a),
            "mul": lambda *a: _product(a),
            "not": lambda v: not _truthy(v),
            "trunc": lambda n, s: str(s)[:n],
            "trimSuffix": lambda suf, s: s[:-len(suf)] if suf and s.endswith(suf) else s,
            "replace": lambda old, new, s: str(s).replace(old, new),
            "include": self._include,
        }

    def load(self, src: str) -> list[_Node]:
        nodes, defines = _parse(_lex(src))
        self.defines.update(defines)
        return nodes

    def _include(self, name: str, dot: Any) -> str:
        if name not in self.defines:
            raise TemplateError(f"include of undefined template {name!r}")
        return self.render_nodes(self.defines[name], dot)

    def _atom(self, tok: str, dot: Any) -> Any:
        if tok.startswith("(") and tok.endswith(")"):
            return self.eval(tok[1:-1], dot)
        if tok.startswith('"'):
            return json.loads(tok)
        if re.fullmatch(r"-?\d+", tok):
            return int(tok)
        if tok == ".":
            return dot
        if tok.startswith("."):
            v: Any = dot
            path = tok[1:].split(".")
            for i, key in enumerate(path):
                if not isinstance(v, dict) or key not in v:
                    raise TemplateError(f"no value {'.'.join(path[:i + 1])!r} (in {tok})")
                v = v[key]
            return v
        if tok in ("true", "false"):
            return tok == "true"
        raise TemplateError(f"cannot evaluate {tok!r}")

    def _command(self, cmd: str, dot: Any, piped: list[Any]) -> Any:
        toks = _args(cmd)
        if toks[0] in self.funcs:
            args = [self._atom(t, dot) for t in toks[1:]] + piped
            return self.funcs[toks[0]](*args)
        if len(toks) != 1 or piped:
            raise TemplateError(f"not a function: {toks[0]!r}")
        return self._atom(toks[0], dot)

    def eval(self, expr: str, dot: Any) -> Any:
        value: list[Any] = []
        for cmd in _split(expr, "|"):
            value = [self._command(cmd, dot, value)]
        return value[0] if value else None

    def render_nodes(self, nodes: list[_Node], dot: Any) -> str:
        out = []
        for n in nodes:
            if n.kind == "text":
                out.append(n.arg)
            elif n.kind == "action":
                out.append(_text(self.eval(n.arg, dot)))
            elif n.kind == "if":
                out.append(self.render_nodes(n.body if _truthy(self.eval(n.arg, dot))
                                             else n.orelse, dot))
            elif n.kind == "with":
                v = self.eval(n.arg, dot)
                out.append(self.render_nodes(n.body, v) if _truthy(v)
                           else self.render_nodes(n.orelse, dot))
        return "".join(out)


def _product(a: tuple[Any, ...]) -> int:
    p = 1
    for x in a:
        p *= int(x)
    return p


def _merge(base: dict[str, Any], over: dict[str, Any]) -> dict[str, Any]:
    out = dict(base)
    for k, v in over.items():
        out[k] = _merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out


def render_chart(chart_dir: Path, overrides: dict[str, Any] | None = None, *,
                 release: str = "test", namespace: str = "default"
                 ) -> dict[str, list[dict[str, Any]]]:
    """Rendered objects of every template, by file name (like ``helm template``)."""
    chart = yaml.safe_load((chart_dir / "Chart.yaml").read_text())
    values = _merge(yaml.safe_load((chart_dir / "values.yaml").read_text()), overrides or {})
    r = Renderer(values, {"Name": release, "Namespace": namespace, "Service": "Helm"},
                 {"Name": chart["name"], "Version": chart["version"],
                  "AppVersion": chart.get("appVersion", "")})
    templates = sorted((chart_dir / "templates").glob("*"))
    for t in templates:
        if t.name.startswith("_"):
            r.load(t.read_text())
    out: dict[str, list[dict[str, Any]]] = {}
    for t in templates:
        if t.name.startswith("_") or t.suffix not in (".yaml", ".yml"):
            continue
        text = r.render_nodes(r.load(t.read_text()), r.root)
        out[t.name] = [d for d in yaml.safe_load_all(text) if d]
    return out
