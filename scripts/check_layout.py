#!/usr/bin/env python3
"""The layout rules of the Rust sources: no file of `crates/*/src` over 900 lines (inline test
modules count), and no import circle between the files of a crate.

    python3 scripts/check_layout.py            # check every crate; exit 1 naming what breaks
    python3 scripts/check_layout.py --graph    # also print each crate's file dependencies
    python3 scripts/check_layout.py --root DIR # the crates under DIR/crates instead

A file depends on another when its code (comments and doc comments left out) names an item of
the other's module by a `crate::` or `super::` path, in a `use` declaration or inline. A module
and its own submodules (a parent that declares and re-exports them, a child that uses its
parent's types) are one unit and never count as a circle; every other pair of files that
reach each other, directly or through others, does.
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

MAX_LINES = 900
ROOT = Path(__file__).resolve().parent.parent

# Comments, string literals (raw ones too) and character literals, in one pass: whichever
# starts first wins, so that a quote inside a comment or a `//` inside a string is no token.
_TOKENS = re.compile(
    r"//[^\n]*|/\*.*?\*/|r(#*)\"(?:.|\n)*?\"\1|\"(?:\\.|[^\"\\])*\"|'(?:\\.|[^'\\])'", re.S
)
_USE = re.compile(r"\buse\s+((?:crate|super|self)\b[^;]*);")
_INLINE = re.compile(r"\b((?:crate|super)(?:::[A-Za-z_][A-Za-z0-9_]*)+)")


def module_of(src: Path, file: Path) -> tuple[str, ...]:
    """The module path of `file` in the crate whose source root is `src`."""
    parts = list(file.relative_to(src).with_suffix("").parts)
    if parts[-1] in ("lib", "main", "mod"):
        parts.pop()
    if parts and parts[0] == "bin":
        return ("bin", *parts[1:])
    return tuple(parts)


def expand_use(tree: str) -> list[str]:
    """The paths of a `use` tree: `crate::a::{b, c::{d, e}}` gives `crate::a::b`, ... ."""
    tree = re.sub(r"\s+", "", re.sub(r"\s+as\s+\w+", "", tree))
    depth = 0
    for i, ch in enumerate(tree):
        if ch == "{":
            if depth == 0:
                prefix, inner = tree[:i], tree[i + 1 : tree.rindex("}")]
                out, depth2, start = [], 0, 0
                for j, c in enumerate(inner + ","):
                    if c == "{":
                        depth2 += 1
                    elif c == "}":
                        depth2 -= 1
                    elif c == "," and depth2 == 0:
                        item = inner[start:j]
                        start = j + 1
                        if item:
                            out += [prefix + p for p in expand_use(item)]
                return out
            depth += 1
    return [tree]


def strip(text: str) -> str:
    """The code of `text`: comments removed, literals emptied."""
    return _TOKENS.sub(lambda m: "" if m.group(0).startswith("/") else '""', text)


def resolve(path: str, here: tuple[str, ...], modules: set[tuple[str, ...]]) -> tuple[str, ...] | None:
    """The longest module (a file of the crate) that `path` names, seen from module `here`."""
    segs = path.split("::")
    if segs[0] == "crate":
        base, rest = (), segs[1:]
    else:
        base = here
        rest = segs
        while rest and rest[0] in ("super", "self"):
            if rest[0] == "super":
                base = base[:-1]
            rest = rest[1:]
    best = None
    for k in range(len(rest) + 1):
        cand = (*base, *rest[:k])
        if cand in modules:
            best = cand
    return best


def related(a: tuple[str, ...], b: tuple[str, ...]) -> bool:
    """Whether one module is the other or contains it."""
    n = min(len(a), len(b))
    return a[:n] == b[:n]


def crate_graph(src: Path) -> dict[tuple[str, ...], set[tuple[str, ...]]]:
    files = {module_of(src, f): f for f in sorted(src.rglob("*.rs"))}
    modules = set(files)
    graph: dict[tuple[str, ...], set[tuple[str, ...]]] = {m: set() for m in modules}
    for here, f in files.items():
        if here and here[0] == "bin":
            continue
        code = strip(f.read_text())
        paths = [p for m in _USE.finditer(code) for p in expand_use(m.group(1))]
        paths += [m.group(1) for m in _INLINE.finditer(code)]
        for p in paths:
            target = resolve(p, here, modules)
            if target is not None and not related(here, target):
                graph[here].add(target)
    return graph


def circles(graph: dict[tuple[str, ...], set[tuple[str, ...]]]) -> list[list[tuple[str, ...]]]:
    """The strongly connected components of more than one file (Tarjan)."""
    index: dict = {}
    low: dict = {}
    stack: list = []
    on: set = set()
    out: list = []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    sys.setrecursionlimit(10000)
    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def name(m: tuple[str, ...]) -> str:
    return "::".join(m) or "(crate root)"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--graph", action="store_true", help="print each crate's file dependencies")
    ap.add_argument("--root", type=Path, default=ROOT, help="the workspace (default: this repository)")
    args = ap.parse_args()
    root = args.root.resolve()
    failures = []
    for src in sorted(root.glob("crates/*/src")):
        crate = src.parent.name
        for f in sorted(src.rglob("*.rs")):
            n = len(f.read_text().splitlines())
            if n > MAX_LINES:
                failures.append(f"{f.relative_to(root)}: {n} lines (at most {MAX_LINES})")
        graph = crate_graph(src)
        if args.graph:
            print(f"== {crate}")
            for m in sorted(graph):
                if graph[m]:
                    print(f"  {name(m)} -> {', '.join(name(t) for t in sorted(graph[m]))}")
        for comp in circles(graph):
            failures.append(f"{crate}: import circle between {', '.join(name(m) for m in comp)}")
    for line in failures:
        print(line, file=sys.stderr)
    if not failures:
        print(f"layout: every file of crates/*/src within {MAX_LINES} lines, no import circle")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
