#!/usr/bin/env python3
"""Writes the configuration sections of ``python/pylander/_pylander.pyi`` from the Rust sources.

One definition per parameter: a configuration field is declared once, with its doc comment, in
the Rust struct of its section, and this script carries it to the Python type stubs. Starting
from ``pub struct Config`` in ``crates/lander-sim/src/config/mod.rs``, every field ``<section>:
<Type>`` is a section; ``pub struct <Type>`` is looked up in ``crates/*/src/**/*.rs`` and becomes
a class ``<Section>Section`` (the section's path in CamelCase: ``phase_a`` -> ``PhaseASection``,
``phase_a.flat`` -> ``PhaseAFlatSection``; the runtime, ``crates/pylander/src/config.rs``, names
its classes by the same rule). Field types: ``f64``/``f32`` -> ``float`` (``Option<f64>`` -> ``float | None``), ``bool`` -> ``bool``,
integers -> ``int``, ``String`` -> ``str``, a struct -> a nested section (a read-only property),
a unit-variant enum with ``#[serde(rename_all = "snake_case")]`` -> ``Literal["..."]``; anything
else is an error naming the field. A class's docstring is its struct's doc comment, a field's
docstring its ``///`` comment (Markdown code spans and intra-doc links become reST literals).

Two marked regions of the stub are rewritten, nothing else:

- ``# BEGIN GENERATED SECTION PROPERTIES`` ... ``# END GENERATED SECTION PROPERTIES`` in the
  body of ``class Config``: one property per section;
- ``# BEGIN GENERATED SECTIONS`` ... ``# END GENERATED SECTIONS`` at module level: the section
  classes (subclasses of ``Section``) and their names added to ``__all__``.

The extension reads the docstrings of these regions back (``include_str!``) for the runtime
classes' ``__doc__``, so keep their layout to what this script writes.

Usage: ``python3 scripts/gen_stubs.py`` rewrites the stub; ``--check`` writes nothing and exits 1
with a unified diff when the stub is out of date (tests/test_stubs.py runs it). Exit code 2: the
Rust sources hold something this script cannot translate, or the stub lacks its markers.
Standard library only.
"""

from __future__ import annotations

import argparse
import difflib
import re
import sys
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CONFIG_RS = Path("crates/lander-sim/src/config/mod.rs")
STUB = Path("python/pylander/_pylander.pyi")
SOURCES = "crates/*/src/**/*.rs"

BEGIN_PROPS = "    # BEGIN GENERATED SECTION PROPERTIES"
END_PROPS = "    # END GENERATED SECTION PROPERTIES"
BEGIN_CLASSES = "# BEGIN GENERATED SECTIONS"
END_CLASSES = "# END GENERATED SECTIONS"
NOTE = ": written by scripts/gen_stubs.py from the Rust sources, do not edit"

SCALARS = {
    "f64": "float",
    "f32": "float",
    "bool": "bool",
    "String": "str",
    **{t: "int" for t in ("u8", "u16", "u32", "u64", "usize", "i8", "i16", "i32", "i64", "isize")},
}


class GenError(Exception):
    """The Rust sources hold something this script cannot translate (exit code 2)."""


@dataclass
class Member:
    """A field of a struct or a variant of an enum."""

    name: str
    rest: str  # the text after the name: ": Type," for a field, "," or "(..." for a variant
    doc: list[str]
    attrs: list[str]
    line: int


@dataclass
class Item:
    """A ``pub struct`` or ``pub enum`` with a braced body."""

    kind: str
    name: str
    crate: str
    path: Path
    line: int
    doc: list[str]
    attrs: list[str]
    members: list[Member] = field(default_factory=list)

    def where(self, line: int | None = None) -> str:
        return f"{self.path}:{self.line if line is None else line}"


ITEM_RE = re.compile(r"^pub (struct|enum) (\w+)\s*\{\s*$")
FIELD_RE = re.compile(r"^(?:pub(?:\([^)]*\))? )?(\w+)\s*(:.*)$")
VARIANT_RE = re.compile(r"^(\w+)\s*(.*)$")


def parse_file(path: Path, crate: str) -> list[Item]:
    """The top-level structs and enums with braced bodies of one file (rustfmt layout)."""
    lines = path.read_text(encoding="utf-8").splitlines()
    items: list[Item] = []
    doc: list[str] = []
    attrs: list[str] = []
    item: Item | None = None
    i = 0
    while i < len(lines):
        raw = lines[i]
        text = raw.strip()
        lineno = i + 1
        i += 1
        if item is not None and raw.startswith("}"):
            items.append(item)
            item, doc, attrs = None, [], []
            continue
        if text.startswith("///"):
            doc.append(text[4:] if text.startswith("/// ") else text[3:])
            continue
        if text.startswith("#["):
            attr = text
            depth = attr.count("[") - attr.count("]")
            while depth > 0 and i < len(lines):
                attr += " " + lines[i].strip()
                depth = attr.count("[") - attr.count("]")
                i += 1
            attrs.append(attr)
            continue
        if text.startswith("//") or not text:
            if not text:
                doc, attrs = [], []
            continue
        if item is None:
            m = ITEM_RE.match(raw)
            if m:
                item = Item(m.group(1), m.group(2), crate, path.relative_to(ROOT), lineno, doc, attrs)
        elif raw.startswith("    ") and not raw.startswith("     "):
            m = (FIELD_RE if item.kind == "struct" else VARIANT_RE).match(text)
            if m:
                item.members.append(Member(m.group(1), m.group(2), doc, attrs, lineno))
        doc, attrs = [], []
    return items


def index_sources() -> dict[str, list[Item]]:
    """Every ``pub struct`` and ``pub enum`` of the workspace, by name."""
    found: dict[str, list[Item]] = {}
    for path in sorted(ROOT.glob(SOURCES)):
        crate = path.relative_to(ROOT).parts[1].replace("-", "_")
        for item in parse_file(path, crate):
            found.setdefault(item.name, []).append(item)
    return found


def serde_args(attrs: list[str]) -> str:
    """The arguments of every ``serde(...)`` in the attributes (also inside ``cfg_attr``)."""
    return " ".join(m.group(1) for a in attrs for m in re.finditer(r"serde\((.*?)\)(?=\s*[,)\]])", a))


def serde_value(attrs: list[str], key: str) -> str | None:
    m = re.search(rf'\b{key}\s*=\s*"([^"]*)"', serde_args(attrs))
    return m.group(1) if m else None


def serde_flag(attrs: list[str], *keys: str) -> str | None:
    args = serde_args(attrs)
    return next((k for k in keys if re.search(rf"\b{k}\b(?!\s*=)", args)), None)


def snake_case(name: str) -> str:
    return re.sub(r"(?<=[a-z0-9])([A-Z])", r"_\1", name).lower()


def class_name(path: list[str]) -> str:
    """``["phase_a", "flat"]`` -> ``PhaseAFlatSection`` (the runtime uses the same rule)."""
    return "".join(p[:1].upper() + p[1:] for seg in path for p in seg.split("_")) + "Section"


def docstring(lines: list[str], indent: str) -> list[str]:
    """A Rust doc comment as the lines of a Python docstring at ``indent``."""
    text = "\n".join(lines).strip()
    if not text:
        return []
    text = re.sub(r"\[`([^`]+)`\](?:\([^)]*\)|\[[^\]]*\])?", r"``\1``", text)  # intra-doc links
    text = re.sub(r"\[([^\]`]+)\]\([^)]*\)", r"\1", text)  # Markdown links
    text = re.sub(r"(?<!`)`([^`]+)`(?!`)", r"``\1``", text)  # code spans
    text = text.replace("\\", "\\\\").replace('"""', '\\"\\"\\"')
    if text.endswith('"'):
        text = text[:-1] + '\\"'
    out = text.split("\n")
    out[0] = '"""' + out[0]
    out[-1] += '"""'
    return [indent + line if line else "" for line in out]


@dataclass
class Section:
    path: list[str]
    item: Item
    lines: list[str] = field(default_factory=list)


class Generator:
    def __init__(self) -> None:
        self.items = index_sources()
        self.sections: list[Section] = []

    def find(self, rust_type: str, user: Item, line: int, kinds: tuple[str, ...]) -> Item | None:
        *prefix, name = rust_type.split("::")
        candidates = [it for it in self.items.get(name, []) if it.kind in kinds]
        if prefix and prefix[0] not in ("crate", "self", "super"):
            candidates = [it for it in candidates if it.crate == prefix[0]]
        if len(candidates) > 1:
            candidates = [it for it in candidates if it.crate == user.crate] or candidates
        if len(candidates) > 1:
            where = ", ".join(it.where() for it in candidates)
            raise GenError(f"{user.where(line)}: `{rust_type}` is ambiguous ({where})")
        return candidates[0] if candidates else None

    def field_type(self, rust_type: str, owner: Item, member: Member, path: list[str]) -> tuple[str, bool]:
        """The stub type of a field and whether it is a nested section (whose class it adds)."""
        if rust_type in SCALARS:
            return SCALARS[rust_type], False
        inner = re.fullmatch(r"Option<\s*(\w+)\s*>", rust_type)
        if inner and inner.group(1) in SCALARS:
            return f"{SCALARS[inner.group(1)]} | None", False
        target = self.find(rust_type, owner, member.line, ("struct", "enum"))
        dotted = ".".join(path)
        if target is None:
            raise GenError(
                f"{owner.where(member.line)}: `{dotted}` has type `{rust_type}`, which is neither a "
                f"scalar ({', '.join(SCALARS)}) nor a `pub struct`/`pub enum` of {SOURCES}"
            )
        if target.kind == "struct":
            self.section(path, target)
            return class_name(path), True
        return self.literal(target, dotted), False

    def literal(self, enum: Item, dotted: str) -> str:
        rename_all = serde_value(enum.attrs, "rename_all")
        values = []
        for v in enum.members:
            if v.rest.strip() != ",":
                raise GenError(f"{enum.where(v.line)}: `{dotted}`: variant `{v.name}` is not a unit variant")
            renamed = serde_value(v.attrs, "rename")
            if renamed is None and rename_all != "snake_case":
                raise GenError(
                    f"{enum.where()}: `{dotted}`: enum `{enum.name}` needs #[serde(rename_all = \"snake_case\")]"
                )
            values.append(renamed if renamed is not None else snake_case(v.name))
        if not values:
            raise GenError(f"{enum.where()}: `{dotted}`: enum `{enum.name}` has no variants")
        return "Literal[" + ", ".join(f'"{v}"' for v in values) + "]"

    def fields(self, item: Item, path: list[str]) -> list[tuple[str, str, Member]]:
        """(serde name, Rust type, member) of every serialised field of a struct."""
        if serde_value(item.attrs, "rename_all") not in (None, "snake_case"):
            raise GenError(f"{item.where()}: #[serde(rename_all)] other than snake_case is not supported")
        out = []
        for m in item.members:
            unsupported = serde_flag(m.attrs, "flatten", "skip_serializing", "skip_deserializing")
            if unsupported:
                raise GenError(f"{item.where(m.line)}: `{'.'.join(path + [m.name])}`: serde({unsupported})")
            if serde_flag(m.attrs, "skip"):
                continue
            tm = re.match(r":\s*([\w:]+(?:<\s*\w+\s*>)?)\s*,\s*(//.*)?$", m.rest)
            if not tm:
                raise GenError(f"{item.where(m.line)}: cannot read the type of `{m.name}{m.rest}`")
            out.append((serde_value(m.attrs, "rename") or m.name, tm.group(1), m))
        return out

    def section(self, path: list[str], item: Item) -> None:
        sec = Section(path, item)
        self.sections.append(sec)  # before its nested sections: parents come first
        lines = ["@final", f"class {class_name(path)}(Section):"]
        lines += docstring(item.doc, "    ") or [f'    """The ``{".".join(path)}`` section."""']
        lines.append("")
        for name, rust_type, m in self.fields(item, path):
            ty, nested = self.field_type(rust_type, item, m, path + [name])
            doc = docstring(m.doc, "        " if nested else "    ")
            if not doc:
                raise GenError(f"{item.where(m.line)}: `{'.'.join(path + [name])}` has no doc comment")
            if nested:
                lines += ["    @property", f"    def {name}(self) -> {ty}:", *doc]
            else:
                lines += [f"    {name}: {ty}", *doc]
        sec.lines = lines

    def run(self) -> tuple[list[str], list[str]]:
        """The lines of the two regions (properties of Config, section classes)."""
        configs = [it for it in self.items.get("Config", []) if it.path == CONFIG_RS and it.kind == "struct"]
        if len(configs) != 1:
            raise GenError(f"{CONFIG_RS}: no `pub struct Config {{`")
        config = configs[0]
        props = []
        for name, rust_type, m in self.fields(config, []):
            target = self.find(rust_type, config, m.line, ("struct",))
            if target is None:
                raise GenError(f"{config.where(m.line)}: section `{name}`: no `pub struct {rust_type}` in {SOURCES}")
            self.section([name], target)
            doc = docstring(m.doc, "        ") or [f'        """The ``{name}`` section."""']
            props += ["    @property", f"    def {name}(self) -> {class_name([name])}:", *doc]
        classes: list[str] = []
        for sec in self.sections:
            classes += sec.lines + ["", ""]
        names = [class_name(s.path) for s in self.sections]
        classes.append("__all__ += [")
        classes += [f'    "{n}",' for n in names]
        classes.append("]")
        return props, classes


def replace_region(text: str, begin: str, end: str, body: list[str]) -> str:
    lines = text.split("\n")
    starts = [i for i, line in enumerate(lines) if line.startswith(begin)]
    ends = [i for i, line in enumerate(lines) if line.startswith(end)]
    if len(starts) != 1 or len(ends) != 1 or ends[0] < starts[0]:
        raise GenError(f"{STUB}: needs exactly one `{begin.strip()}` line followed by one `{end.strip()}` line")
    return "\n".join(lines[: starts[0]] + [begin + NOTE] + body + [end] + lines[ends[0] + 1 :])


def generate(current: str) -> str:
    props, classes = Generator().run()
    text = replace_region(current, BEGIN_PROPS, END_PROPS, props)
    return replace_region(text, BEGIN_CLASSES, END_CLASSES, classes)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--check", action="store_true", help="exit 1 with a diff when the stub is out of date")
    args = parser.parse_args(argv)
    stub = ROOT / STUB
    current = stub.read_text(encoding="utf-8")
    try:
        new = generate(current)
    except GenError as e:
        print(f"gen_stubs: {e}", file=sys.stderr)
        return 2
    if args.check:
        if new == current:
            return 0
        sys.stdout.writelines(
            difflib.unified_diff(
                current.splitlines(keepends=True), new.splitlines(keepends=True), f"{STUB} (now)", f"{STUB} (generated)"
            )
        )
        print(f"gen_stubs: {STUB} is out of date: run `python3 scripts/gen_stubs.py`", file=sys.stderr)
        return 1
    if new != current:
        stub.write_text(new, encoding="utf-8")
        print(f"gen_stubs: wrote {STUB}")
    else:
        print(f"gen_stubs: {STUB} is up to date")
    return 0


if __name__ == "__main__":
    sys.exit(main())
