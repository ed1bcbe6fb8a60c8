#!/usr/bin/env python3
"""Writes the generated references ``docs/configuration.md`` and ``docs/outputs.md``.

One definition per parameter and per column: the references are made from the code, never
written by hand.

- ``docs/configuration.md``: every key of every section of the configuration, found as
  ``scripts/gen_stubs.py`` finds them (``pub struct Config`` in ``crates/lander-sim/src/config/mod.rs``,
  its fields the sections, nested structs the sub-sections). A key's meaning is its ``///``
  comment, its unit the comment's ("Initial mass m0, kg.") or its name's (``_deg``, ``_deg_s``),
  its default (and, where it differs, the value under ``--paper-rules``) what ``montecarlo
  --print-config`` writes, and its bound what the validation itself reports: each key is set
  alone to probe values (NaN, -1e300, 0, 1e300 for a float; 0 and -1 for an integer) in a
  ``--config`` file, and every "<key> = <value>: must be <bound>" message ``montecarlo`` gives for
  that key is collected. A bound added to the validation therefore appears here without any
  edit of this script.
- ``docs/outputs.md``: the files of a campaign directory and of a single run, with the columns of
  ``runs.csv`` (``RUN_COLUMNS``) and of ``history_<I>.csv`` (``HISTORY_COLUMNS``) in
  ``crates/lander-sim/src/output/table.rs``: each ``col!`` line's record field is traced through
  the record structs (``r.touchdown.map(|t| t.pads[0].v_r)`` -> ``Touchdown.pads`` ->
  ``PadVelocity.v_r``) and described by that field's doc comment; and the keys of
  ``summary.json`` (``Summary``), ``manifest.json`` (``Manifest``) and ``checkpoint.json``
  (``Checkpoint``) from their structs.

Usage: ``python3 scripts/gen_docs.py [--montecarlo PATH]`` rewrites both files; ``--check``
writes nothing and exits 1 with a unified diff when they are out of date (tests/test_docs.py
runs it). The binary is PATH, else ``$PYLANDER_MONTECARLO``, else the newer of
``target/release/montecarlo`` and ``target/debug/montecarlo`` (build it first: ``cargo build
--bin montecarlo``). Exit code 2: the sources hold something this script cannot read, or no
binary. Standard library only (Python 3.11+).
"""

from __future__ import annotations

import argparse
import concurrent.futures
import difflib
import math
import os
import re
import subprocess
import sys
import tempfile
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))
import gen_stubs  # noqa: E402
from gen_stubs import CONFIG_RS, GenError, Item, Member, serde_flag, serde_value, snake_case  # noqa: E402

ROOT = gen_stubs.ROOT
CONFIG_MD = Path("docs/configuration.md")
OUTPUTS_MD = Path("docs/outputs.md")
TABLE_RS = Path("crates/lander-sim/src/output/table.rs")
FSW_LOG_RS = Path("crates/lander-sim/src/flight/fsw_log.rs")
NOTE = "<!-- Written by scripts/gen_docs.py from the Rust sources and `montecarlo --print-config`: do not edit. -->"

INTS = {"u8", "u16", "u32", "u64", "usize", "i8", "i16", "i32", "i64", "isize"}
FLOATS = {"f64", "f32"}
UNITS = {
    "m", "s", "kg", "N", "N m", "rad", "rad/s", "deg", "deg/s", "deg/s^2", "m/s", "m/s^2", "m^3/s^2",
    "kg m^2", "kg m^2/s", "rad/s^2", "Hz", "1/s", "bytes",
}
NAME_UNITS = [
    ("_deg_s2", "deg/s^2"),
    ("_deg_s", "deg/s"),
    ("_deg", "deg"),
    ("_kg", "kg"),
    ("_km", "km"),
    ("_m_s", "m/s"),
    ("_m", "m"),
    ("_s", "s"),
]


# ---------------------------------------------------------------------------------------------
# Text helpers


def md_text(lines: list[str]) -> str:
    """A Rust doc comment as one line of Markdown (for a table cell)."""
    text = " ".join(line.strip() for line in lines).strip()
    text = re.sub(r"\[`([^`]+)`\](?:\([^)]*\)|\[[^\]]*\])?", r"`\1`", text)  # intra-doc links
    text = re.sub(r"\[([^\]`]+)\]\((?!http)[^)]*\)", r"\1", text)  # relative links
    return text.replace("|", "\\|")


def md_paragraphs(lines: list[str]) -> str:
    """A Rust doc comment as Markdown paragraphs (intra-doc links as code)."""
    text = "\n".join(lines).strip()
    text = re.sub(r"\[`([^`]+)`\](?:\([^)]*\)|\[[^\]]*\])?", r"`\1`", text)
    return re.sub(r"\[([^\]`]+)\]\((?!http)[^)]*\)", r"\1", text)


def first_sentence(text: str) -> str:
    """Up to the first ". ", ": " or "; " outside parentheses."""
    depth = 0
    for i, ch in enumerate(text):
        depth += {"(": 1, ")": -1}.get(ch, 0)
        if depth == 0 and ch in ".:;" and (i + 1 == len(text) or text[i + 1] == " "):
            return text[:i].strip()
    return text.strip()


def unit_of(name: str, doc: str, degrees: bool = False, rust_type: str = "f64", relative: bool = True) -> str:
    """The unit of a key or column: its name's suffix (``_deg``, ``_deg_s``, ``_s``, ``_kg``),
    else the first ", <unit>" of its doc comment's first sentence ("Initial mass m0, kg.",
    "Guard band of step 6, m/s (...)"), else "fraction" for a relative (``_rel``) term."""
    if rust_type == "bool" or rust_type in INTS:
        return ""
    for suffix, unit in NAME_UNITS:
        if name.endswith(suffix):
            return unit
    sentence = re.split(r"\.(?:\s|$)", doc.replace("\\|", "|"), maxsplit=1)[0]
    for m in re.finditer(r", ([^,;:()]+?)(?=$|[\s]*[.:;(,]|\s+(?:drawn|on|along|per)\b)", sentence):
        unit = m.group(1).strip()
        if unit.startswith("fraction"):
            return "fraction"
        if unit in UNITS:
            return unit.replace("rad", "deg") if degrees else unit
    if relative and re.search(r"_rel(?:_|$)", name):
        return "fraction"
    return ""


def cell(value: str) -> str:
    return value if value else "-"


# ---------------------------------------------------------------------------------------------
# Rust sources


class Sources:
    def __init__(self) -> None:
        self.items = gen_stubs.index_sources()
        self.gen = gen_stubs.Generator()
        self.gen.items = self.items

    def item(self, rust_type: str, user: Item, line: int, kinds: tuple[str, ...] = ("struct", "enum")) -> Item | None:
        return self.gen.find(rust_type, user, line, kinds)

    def by_name(self, name: str, path: Path | None = None) -> Item:
        found = [it for it in self.items.get(name, []) if path is None or it.path == path]
        if len(found) != 1:
            raise GenError(f"`pub struct {name}` found {len(found)} times in {gen_stubs.SOURCES}")
        return found[0]


def inner_type(rust_type: str) -> tuple[str, list[str]]:
    """Strips wrappers: ``Option<[PadStats; 4]>`` -> ("PadStats", ["option", "array"])."""
    wrappers = []
    t = rust_type.strip()
    while True:
        m = re.fullmatch(r"(?:std::option::)?Option<(.*)>", t)
        if m:
            wrappers.append("option")
            t = m.group(1).strip()
            continue
        m = re.fullmatch(r"(?:std::vec::)?Vec<(.*)>", t)
        if m:
            wrappers.append("list")
            t = m.group(1).strip()
            continue
        m = re.fullmatch(r"\[(.*);\s*\w+\]", t)
        if m:
            wrappers.append("array")
            t = m.group(1).strip()
            continue
        return t, wrappers


def field_type_text(member: Member) -> str:
    m = re.match(r":\s*(.*?),?\s*(//.*)?$", member.rest)
    if not m:
        raise GenError(f"cannot read the type of `{member.name}{member.rest}` (line {member.line})")
    return m.group(1).rstrip(",").strip()


# ---------------------------------------------------------------------------------------------
# Configuration


@dataclass
class Key:
    section: str
    name: str
    rust_type: str
    doc: str
    enum: Item | None = None
    optional: bool = False

    @property
    def dotted(self) -> str:
        return f"{self.section}.{self.name}"


@dataclass
class SectionDoc:
    path: str
    item: Item
    doc: str
    keys: list[Key]


def config_sections(src: Sources) -> list[SectionDoc]:
    configs = [it for it in src.items.get("Config", []) if it.path == CONFIG_RS and it.kind == "struct"]
    if len(configs) != 1:
        raise GenError(f"{CONFIG_RS}: no `pub struct Config {{`")
    config = configs[0]
    out: list[SectionDoc] = []

    def walk(path: str, item: Item, doc: str) -> None:
        sec = SectionDoc(path, item, doc, [])
        out.append(sec)
        nested = []
        for name, rust_type, m in src.gen.fields(item, path.split(".")):
            optional = re.fullmatch(r"Option<\s*(\w+)\s*>", rust_type)
            if optional and (optional.group(1) in FLOATS or optional.group(1) in INTS):
                # An optional scalar: absent from --print-config's TOML unless set.
                sec.keys.append(Key(path, name, optional.group(1), md_text(m.doc), optional=True))
                continue
            if rust_type in FLOATS or rust_type in INTS or rust_type in ("bool", "String"):
                sec.keys.append(Key(path, name, rust_type, md_text(m.doc)))
                continue
            target = src.item(rust_type, item, m.line)
            if target is None:
                raise GenError(f"{item.where(m.line)}: `{path}.{name}`: type `{rust_type}` not found")
            if target.kind == "enum":
                sec.keys.append(Key(path, name, rust_type, md_text(m.doc), target))
            else:
                nested.append((f"{path}.{name}", target, md_text(m.doc)))
        for sub in nested:
            walk(*sub)

    for name, rust_type, m in src.gen.fields(config, []):
        target = src.item(rust_type, config, m.line, ("struct",))
        if target is None:
            raise GenError(f"{config.where(m.line)}: section `{name}`: no `pub struct {rust_type}`")
        walk(name, target, md_text(m.doc))
    return out


def enum_values(enum: Item) -> list[tuple[str, str]]:
    rename_all = serde_value(enum.attrs, "rename_all")
    values = []
    for v in enum.members:
        name = serde_value(v.attrs, "rename") or (snake_case(v.name) if rename_all == "snake_case" else v.name.lower())
        values.append((name, md_text(v.doc)))
    return values


class Montecarlo:
    def __init__(self, exe: Path) -> None:
        self.exe = exe
        self.tmp = Path(tempfile.mkdtemp(prefix="gen_docs_"))

    def print_config(self, *extra: str) -> dict[str, Any]:
        proc = subprocess.run([str(self.exe), "--print-config", *extra], capture_output=True, text=True, timeout=60)
        if proc.returncode != 0:
            raise GenError(f"{self.exe} --print-config {' '.join(extra)}: exit {proc.returncode}: {proc.stderr.strip()}")
        return tomllib.loads(proc.stdout)

    def errors(self, section: str, key: str, value: str, n: int) -> list[str]:
        """The validation messages for ``[section] key = value`` alone, as (key, rest) texts."""
        path = self.tmp / f"probe{n}.toml"
        path.write_text(f"[{section}]\n{key} = {value}\n", encoding="utf-8")
        proc = subprocess.run(
            [str(self.exe), "--print-config", "--config", str(path)], capture_output=True, text=True, timeout=60
        )
        if proc.returncode == 0:
            return []
        text = proc.stderr.strip()
        _, sep, rest = text.partition("invalid configuration: ")
        if not sep:
            raise GenError(f"{path}: unexpected message: {text}")
        return re.split(r"; (?=[a-z0-9_]+(?:\.[a-z0-9_]+)+ = )", rest)


PROBES = {"float": ["-1e300", "0.0", "1e300", "nan"], "int": ["0", "-1"]}


def bounds_of(mc: Montecarlo, keys: list[Key]) -> dict[str, str]:
    jobs = []
    for key in keys:
        kind = "float" if key.rust_type in FLOATS else "int" if key.rust_type in INTS else None
        if kind is None:
            continue
        for value in PROBES[kind]:
            jobs.append((key, value))
    results: dict[str, list[tuple[str, list[str]]]] = {}
    with concurrent.futures.ThreadPoolExecutor(max_workers=4) as pool:
        futures = {
            pool.submit(mc.errors, key.section, key.name, value, i): (key, value) for i, (key, value) in enumerate(jobs)
        }
        for fut in concurrent.futures.as_completed(futures):
            key, value = futures[fut]
            results.setdefault(key.dotted, []).append((value, fut.result()))
    out = {}
    for key in keys:
        if key.rust_type == "bool":
            out[key.dotted] = "`true` or `false`"
            continue
        if key.enum is not None:
            out[key.dotted] = " or ".join(f'`"{v}"`' for v, _ in enum_values(key.enum))
            continue
        if key.rust_type == "String":
            out[key.dotted] = "text"
            continue
        found: list[str] = []
        nan_rejected = False
        order = {v: i for i, v in enumerate(PROBES["float"] + PROBES["int"])}
        for value, messages in sorted(results.get(key.dotted, []), key=lambda vm: order[vm[0]]):
            for msg in messages:
                m = re.match(rf"{re.escape(key.dotted)} = [^:]*: (.*)$", msg, re.S)
                if not m:
                    if msg.lstrip().startswith(f"{key.dotted} ") or f"`{key.dotted}`" in msg:
                        raise GenError(f"{key.dotted} = {value}: a message this script cannot read: {msg}")
                    continue
                bound = m.group(1).strip()
                bound = bound.removeprefix("must be ")
                if value == "nan":
                    nan_rejected = True
                    if bound in ("finite", "finite and > 0", "finite and >= 0"):
                        continue
                bound = bound.removeprefix("finite and ")
                if bound not in found and bound != "finite":
                    found.append(bound)
        if key.rust_type in INTS:
            if not found and key.rust_type.startswith("u"):
                found.append(">= 0")
            text = "integer " + "; ".join(found)
        else:
            text = "; ".join(found) if found else ("finite" if nan_rejected else "any")
        out[key.dotted] = text.replace("|", "\\|")
    return out


def toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return f'"{v}"'
    if isinstance(v, float):
        if math.isinf(v) or math.isnan(v):
            return str(v)
        return repr(v)
    return str(v)


ABSENT = object()


def lookup(table: dict[str, Any], dotted: str, optional: bool = False) -> Any:
    """The value at ``dotted``; an optional key the TOML omits is ``ABSENT``."""
    for part in dotted.split("."):
        if optional and part not in table:
            return ABSENT
        table = table[part]
    return table


def configuration_md(src: Sources, mc: Montecarlo) -> str:
    sections = config_sections(src)
    defaults = mc.print_config()
    paper = mc.print_config("--paper-rules")
    keys = [k for s in sections for k in s.keys]
    bounds = bounds_of(mc, keys)
    lines = [
        "# Configuration reference",
        "",
        NOTE,
        "",
        "A configuration is a TOML file of the sections below (`montecarlo --config FILE`, Python",
        "`pylander.Config.from_toml(path)` or `Config.from_dict({...})`). A key the file omits keeps its",
        "default (the column below; with `--paper-rules`, Python `Config.paper_rules()`, the value in",
        "parentheses where it differs); an unknown key is an error naming it. `montecarlo --print-config`",
        "writes the whole configuration in use as TOML, a template to edit. Angles are in degrees at",
        "this interface (keys ending in `_deg`, `_deg_s`) and in radians inside.",
        "",
        "The bound of a key is what the validation reports for a value outside it with every other key",
        "at its default (a value out of bound is exit 2, Python `ValueError`, with the same text);",
        "every float must also be finite unless its bound says `any`. Bounds that name another key",
        "(`< dt`) hold against that key's value.",
        "",
        "## Sections",
        "",
        "| section | what | defined by |",
        "|---|---|---|",
    ]
    for s in sections:
        anchor = s.path.replace(".", "")
        lines.append(f"| [`[{s.path}]`](#{anchor}) | {s.doc} | `{s.item.name}` ({s.item.path}) |")
    lines.append("")
    for s in sections:
        lines += [f"## [{s.path}]", ""]
        if s.item.doc:
            lines += [md_paragraphs(s.item.doc), ""]
        if not s.keys:
            lines += ["(Sub-sections only.)", ""]
            continue
        lines += ["| key | meaning | unit | default | bound |", "|---|---|---|---|---|"]
        for k in s.keys:
            values = [lookup(t, k.dotted, k.optional) for t in (defaults, paper)]
            default, alt = ("absent" if v is ABSENT else f"`{toml_value(v)}`" for v in values)
            shown = default + (f" ({alt})" if alt != default else "")
            meaning = k.doc
            if k.enum is not None:
                meaning += " " + " ".join(f'`"{v}"`: {d}' for v, d in enum_values(k.enum))
            unit = unit_of(k.name, k.doc, rust_type=k.rust_type if k.enum is None else "String")
            lines.append(f"| `{k.name}` | {meaning} | {cell(unit)} | {shown} | {bounds[k.dotted]} |")
        lines.append("")
    return "\n".join(lines).rstrip() + "\n"


# ---------------------------------------------------------------------------------------------
# Outputs


COL_RE = re.compile(r'^\s*col!\("(\w+)",\s*(\w+),\s*\|(\w+)\|\s*(.*)\),\s*$')
PATH_RE = r"\.(\w+(?:\[\d+\])?(?:\.\w+(?:\[\d+\])?)*)"
KINDS = {"Float": "float", "Int": "int", "Bool": "bool", "Text": "text"}
KIND_TYPES = {"Float": "f64", "Int": "i64", "Bool": "bool", "Text": "String"}


@dataclass
class ColumnDoc:
    name: str
    kind: str
    unit: str
    meaning: str
    field: str


def parse_columns(static: str) -> tuple[str, list[tuple[str, str, str, str, int, str]]]:
    """The row type and the (name, kind, var, expr, line, comment above) of each ``col!``."""
    lines = (ROOT / TABLE_RS).read_text(encoding="utf-8").splitlines()
    start = next((i for i, line in enumerate(lines) if re.match(rf"pub static {static}: &\[Column<(\w+)>\]", line)), None)
    if start is None:
        raise GenError(f"{TABLE_RS}: no `pub static {static}: &[Column<...>]`")
    row = re.match(rf"pub static {static}: &\[Column<(\w+)>\]", lines[start]).group(1)  # type: ignore[union-attr]
    cols = []
    comment: list[str] = []
    for i in range(start + 1, len(lines)):
        line = lines[i]
        if line.startswith("];"):
            break
        if line.strip().startswith("//"):
            comment.append(line.strip().lstrip("/").strip())
            continue
        if not line.strip():
            comment = []
            continue
        m = COL_RE.match(line)
        if not m:
            raise GenError(f"{TABLE_RS}:{i + 1}: not a `col!(\"name\", Kind, |r| expr),` line: {line.strip()}")
        cols.append((m.group(1), m.group(2), m.group(3), m.group(4), i + 1, " ".join(comment)))
        comment = []
    return row, cols


def trace(src: Sources, row: Item, var: str, expr: str, line: int) -> tuple[list[tuple[Member, str]], Item | None]:
    """The chain of (field, owner) an expression reads, and the final field's enum if any."""
    m = re.search(rf"\b{var}{PATH_RE}", expr)
    if not m:
        raise GenError(f"{TABLE_RS}:{line}: `{expr}` reads no field of `{var}`")
    chain: list[tuple[Member, str]] = []
    owner: Item | None = row
    segments = m.group(1).split(".")
    rest = expr[m.start():]
    while True:
        for seg in segments:
            name = re.sub(r"\[\d+\]$", "", seg)
            if owner is None or owner.kind != "struct":
                break
            member = next((f for f in owner.members if f.name == name), None)
            if member is None:
                break  # a method (`.code()`, `.to_degrees()`): the chain ends
            chain.append((member, seg))
            target, _ = inner_type(field_type_text(member))
            owner = src.item(target, owner, member.line) if target not in FLOATS | INTS | {"bool", "String"} else None
        mm = re.search(rf"\.map\(\|(\w+)\|\s*\1{PATH_RE}", rest)
        if not mm or owner is None:
            break
        segments = mm.group(2).split(".")
        rest = rest[mm.end():]
    if not chain:
        raise GenError(f"{TABLE_RS}:{line}: `{expr}`: no documented field found")
    return chain, owner if owner is not None and owner.kind == "enum" else None


def columns_doc(src: Sources, static: str) -> tuple[Item, list[ColumnDoc]]:
    row_name, cols = parse_columns(static)
    row = src.by_name(row_name)
    out = []
    for name, kind, var, expr, line, comment in cols:
        try:
            chain, enum = trace(src, row, var, expr, line)
        except GenError as e:
            # A column computed from no documented field: its `//` comment above describes it.
            if not comment:
                raise GenError(f"{e}; document the field it reads, or put a `//` comment above the column")
            out.append(ColumnDoc(name, KINDS[kind], unit_of(name, comment, relative=False), comment, "-"))
            continue
        member, _ = chain[-1]
        meaning = md_text(member.doc)
        if enum is not None:
            if ".code()" in expr:
                meaning += " Empty, or one of: " + " ".join(f"`{v}`: {d}" for v, d in enum_values(enum))
            elif "to_string" in expr.lower():
                meaning += " The failure's message (empty for a soft touchdown)."
        if len(chain) > 1:
            context = first_sentence(md_text(chain[0][0].doc)).rstrip(".")
            for _, seg in chain[1:-1]:
                idx = re.search(r"\[(\d+)\]$", seg)
                if idx:
                    context += f", {seg[: idx.start()].rstrip('s')} {int(idx.group(1)) + 1}"
            meaning = f"{context}: {meaning[:1].lower()}{meaning[1:]}"
        path = ".".join(seg for _, seg in chain)
        if "to_degrees" in expr:
            # The field is in radians, the column in degrees: the meaning names the column's unit.
            meaning, n = re.subn(r", rad(/s)?\b", lambda m: ", deg" + (m.group(1) or ""), meaning, count=1)
            if not n:
                meaning += " Written in degrees."
        unit = unit_of(name, md_text(member.doc), degrees="to_degrees" in expr, rust_type=KIND_TYPES[kind], relative=False)
        out.append(ColumnDoc(name, KINDS[kind], unit, meaning, path))
    return row, out


LEAVES = {"Stats", "SummaryAccumulator", "Value", "serde_json::Value", "Config"}


def keys_doc(src: Sources, item: Item, prefix: str = "") -> list[tuple[str, str, str]]:
    """(key, type, meaning) of a serde struct, nested structs flattened with dotted keys."""
    out = []
    for m in item.members:
        if serde_flag(m.attrs, "skip"):
            continue
        key = prefix + (serde_value(m.attrs, "rename") or m.name)
        rust_type = field_type_text(m)
        inner, wrappers = inner_type(rust_type)
        doc = md_text(m.doc)
        if inner in FLOATS:
            ty = "number"
        elif inner in INTS:
            ty = "integer"
        elif inner == "bool":
            ty = "boolean"
        elif inner == "String":
            ty = "string"
        elif re.match(r"(?:\w+::)*(?:BTreeMap|HashMap)<", inner):
            ty = "object"
        elif inner.split("::")[-1] in LEAVES:
            ty = {"Stats": "statistics"}.get(inner, "object")
        else:
            target = src.item(inner, item, m.line)
            if target is None:
                ty = inner
            elif target.kind == "enum":
                ty = "string: " + " or ".join(f'`"{v}"`' for v, _ in enum_values(target))
            else:
                sub = key + ("[i]" if "list" in wrappers or "array" in wrappers else "")
                out.append((key, "object" + (" list" if "list" in wrappers or "array" in wrappers else ""), doc))
                out += keys_doc(src, target, sub + ".")
                continue
        if "list" in wrappers or "array" in wrappers:
            ty = f"list of {ty}"
        if "option" in wrappers:
            ty += " or null"
        out.append((key, ty, doc))
    return out


def doc_comment_of_module(path: Path) -> list[str]:
    lines = []
    for line in (ROOT / path).read_text(encoding="utf-8").splitlines():
        if line.startswith("//!"):
            lines.append(line[4:] if line.startswith("//! ") else line[3:])
        elif lines:
            break
    return lines


def fsw_columns() -> list[str]:
    text = (ROOT / FSW_LOG_RS).read_text(encoding="utf-8")
    m = re.search(r"pub const COLUMNS: \[&str; \d+\] = \[(.*?)\];", text, re.S)
    if not m:
        raise GenError(f"{FSW_LOG_RS}: no `pub const COLUMNS: [&str; N] = [...]`")
    return re.findall(r'"(\w+)"', m.group(1))


def outputs_md(src: Sources) -> str:
    run_row, runs = columns_doc(src, "RUN_COLUMNS")
    hist_row, history = columns_doc(src, "HISTORY_COLUMNS")
    summary = src.by_name("Summary")
    manifest = src.by_name("Manifest")
    checkpoint = src.by_name("Checkpoint")
    stats = src.by_name("Stats")
    files = [
        ("`summary.json`", "every campaign (at the end; on an interruption with `\"complete\": false`)", md_text(summary.doc)),
        ("`runs.csv`", "every campaign (`--format csv`, the default)", md_text(run_row.doc) + " Columns below."),
        ("`runs.parquet/part-<first run, 10 digits>.parquet`", "`--format parquet`", "The columns of runs.csv, typed (float64 with nulls for the empty cells, int64, bool, utf8), one file per block of runs."),
        ("`manifest.json`", "every campaign, first", md_text(manifest.doc)),
        ("`checkpoint.json`", "every campaign, after every block", md_text(checkpoint.doc)),
        ("`.lock`", "while a campaign writes the directory", "Exclusive lock on the directory, released by the operating system however the process ends."),
        ("`history_<I>.csv`", "`--run-index I`", md_text(hist_row.doc) + " Columns below."),
        ("`fsw_log_<I>.csv`", "`--run-index I --fsw-log`", "Every call of the flight computer in run I, with its inputs and outputs (format below)."),
    ]
    lines = [
        "# Output reference",
        "",
        NOTE,
        "",
        "What `montecarlo --out DIR` (default `montecarlo-out`) and the Python package write. The same",
        "tables are `Campaign.to_pandas()` (runs.csv) and `Run.history_frame()` (the history) in Python.",
        "",
        "## Files",
        "",
        "| file | written | content |",
        "|---|---|---|",
    ]
    lines += [f"| {f} | {w} | {c} |" for f, w, c in files]
    lines += [
        "",
        "## runs.csv",
        "",
        "One row per run, in run order. An empty cell (NaN in pandas, null in Parquet) is a value the",
        "run does not have (a failed run has no touchdown; the optimality columns without",
        "`--optimality`). Floats are written in shortest round-trip form, so the bytes are a pure",
        "function of the values.",
        "",
        "| column | type | unit | meaning | record field |",
        "|---|---|---|---|---|",
    ]
    lines += [f"| `{c.name}` | {c.kind} | {cell(c.unit)} | {c.meaning} | `{c.field}` |" for c in runs]
    lines += [
        "",
        "## history_<I>.csv",
        "",
        "One row per integration step and event of run I (`montecarlo --run-index I`; Python",
        "`pylander.simulate(...).history_frame()`).",
        "",
        "| column | type | unit | meaning |",
        "|---|---|---|---|",
    ]
    lines += [f"| `{c.name}` | {c.kind} | {cell(c.unit)} | {c.meaning} |" for c in history]
    # The members a sealed file adds to its struct's (crates/lander-sim/src/output/sealed.rs).
    checksum = "The file's checksum: CRC-32C of its other members in canonical JSON (compact, numbers as they read back)."
    seal = ("crc32c", "integer", checksum)
    in_dir = " (in a campaign directory; not in the summary of a campaign held in memory)."
    of_manifest = ("manifest_crc32c", "integer", "The checksum of the manifest.json whose campaign this is" + in_dir)
    sealed = {
        "summary.json": [of_manifest, ("crc32c", "integer", checksum[:-1] + in_dir)],
        "manifest.json": [seal],
        "checkpoint.json": [seal],
    }
    for title, item in [("summary.json", summary), ("manifest.json", manifest), ("checkpoint.json", checkpoint)]:
        lines += ["", f"## {title}", "", md_paragraphs(item.doc), "", "| key | type | meaning |", "|---|---|---|"]
        lines += [f"| `{k}` | {t} | {d} |" for k, t, d in keys_doc(src, item) + sealed[title]]
    lines += ["", "A *statistics* value is an object:", "", "| key | type | meaning |", "|---|---|---|"]
    lines += [f"| `{k}` | {t} | {d} |" for k, t, d in keys_doc(src, stats)]
    lines += [
        "",
        "## fsw_log_<I>.csv",
        "",
        md_paragraphs(doc_comment_of_module(FSW_LOG_RS)),
        "",
        "Columns, in order: " + ", ".join(f"`{c}`" for c in fsw_columns()) + ".",
    ]
    return "\n".join(lines).rstrip() + "\n"


# ---------------------------------------------------------------------------------------------


def find_montecarlo(arg: str | None) -> Path:
    if arg:
        return Path(arg)
    env = os.environ.get("PYLANDER_MONTECARLO")
    if env:
        return Path(env)
    target = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    found = [p for p in (target / "release" / "montecarlo", target / "debug" / "montecarlo") if p.is_file()]
    if not found:
        raise GenError("no montecarlo binary: build it (`cargo build --bin montecarlo`) or pass --montecarlo PATH")
    return max(found, key=lambda p: p.stat().st_mtime)


def generate(exe: Path) -> dict[Path, str]:
    src = Sources()
    mc = Montecarlo(exe)
    return {CONFIG_MD: configuration_md(src, mc), OUTPUTS_MD: outputs_md(src)}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--check", action="store_true", help="exit 1 with a diff when a reference is out of date")
    parser.add_argument("--montecarlo", help="the montecarlo binary to ask for defaults and bounds")
    args = parser.parse_args(argv)
    try:
        docs = generate(find_montecarlo(args.montecarlo))
    except GenError as e:
        print(f"gen_docs: {e}", file=sys.stderr)
        return 2
    stale = 0
    for path, new in docs.items():
        file = ROOT / path
        current = file.read_text(encoding="utf-8") if file.exists() else ""
        if new == current:
            if not args.check:
                print(f"gen_docs: {path} is up to date")
            continue
        if args.check:
            stale += 1
            sys.stdout.writelines(
                difflib.unified_diff(
                    current.splitlines(keepends=True), new.splitlines(keepends=True), f"{path} (now)", f"{path} (generated)"
                )
            )
            print(f"gen_docs: {path} is out of date: run `python3 scripts/gen_docs.py`", file=sys.stderr)
        else:
            file.write_text(new, encoding="utf-8")
            print(f"gen_docs: wrote {path}")
    return 1 if stale else 0


if __name__ == "__main__":
    sys.exit(main())
