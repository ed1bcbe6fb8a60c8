"""The typed stubs match the extension module, their configuration sections match the Rust
sources (scripts/gen_stubs.py), and every public name has a docstring."""

from __future__ import annotations

import ast
import inspect
import subprocess
import sys
from pathlib import Path

import pytest

import pylander
import pylander.analysis
import pylander.distributed
import pylander.plots
from common import require


ROOT = Path(__file__).resolve().parents[1]


def test_stubs_match_the_runtime_and_the_package_type_checks() -> None:
    """One cold mypy build: stubtest over the installed package (with the settings of
    pyproject.toml) builds every module of it, the stubs of the extension included, fails on
    any mypy error in them (the package's type check), then compares each module with its
    runtime (the stubs' check)."""
    require("mypy")
    proc = subprocess.run(
        [sys.executable, "-m", "mypy.stubtest", "pylander", "--mypy-config-file", str(ROOT / "pyproject.toml")],
        capture_output=True, text=True, timeout=600,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    modules = len(list((ROOT / "python" / "pylander").glob("*.py"))) + 1  # and _pylander.pyi
    assert f"no issues found in {modules} modules" in proc.stdout, proc.stdout


def test_generated_sections_are_up_to_date() -> None:
    """The section classes of the stubs are what scripts/gen_stubs.py makes of the Rust sources."""
    proc = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "gen_stubs.py"), "--check"], capture_output=True, text=True, timeout=60
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr


def stub_sections() -> tuple[dict[str, str], dict[str, dict[str, str]]]:
    """From the stubs: the docstrings of Config's section properties, and of each section class
    (key ``""``) and its fields."""
    tree = ast.parse((ROOT / "python" / "pylander" / "_pylander.pyi").read_text(encoding="utf-8"))

    def members(cls: ast.ClassDef) -> dict[str, str]:
        docs = {"": ast.get_docstring(cls) or ""}
        body = cls.body
        for i, node in enumerate(body):
            doc = body[i + 1] if i + 1 < len(body) else None
            if isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
                if isinstance(doc, ast.Expr) and isinstance(doc.value, ast.Constant):
                    docs[node.target.id] = inspect.cleandoc(doc.value.value)
            elif isinstance(node, ast.FunctionDef):
                docs[node.name] = ast.get_docstring(node) or ""
        return docs

    classes = {n.name: n for n in tree.body if isinstance(n, ast.ClassDef)}
    config = {k: v for k, v in members(classes["Config"]).items() if k in pylander.Config().to_dict()}
    sections = {
        name: members(cls) for name, cls in classes.items()
        if any(isinstance(b, ast.Name) and b.id == "Section" for b in cls.bases)
    }
    return config, sections


def test_runtime_section_classes_are_the_stubs() -> None:
    """The runtime makes its section classes from the serde form of lander_sim::Config and takes
    their docstrings from the stubs: the same classes, fields and docstrings as the stubs."""
    config_docs, stubs = stub_sections()
    runtime = {n: c for n, c in vars(pylander._pylander).items() if inspect.isclass(c)
               and issubclass(c, pylander.Section) and c is not pylander.Section}
    assert set(runtime) == set(stubs)
    assert {n for n in pylander.__all__ if n.endswith("Section")} == set(runtime) | {"Section"}
    for name, cls in runtime.items():
        fields = {k: v.__doc__ for k, v in vars(cls).items() if isinstance(v, property)}
        assert {"": cls.__doc__, **fields} == stubs[name], name
    assert set(config_docs) == set(pylander.Config().to_dict())
    for key, doc in config_docs.items():
        assert getattr(pylander.Config, key).__doc__ == doc


def test_py_typed_marker_is_shipped() -> None:
    from importlib.resources import files

    assert files("pylander").joinpath("py.typed").is_file()
    assert files("pylander").joinpath("_pylander.pyi").is_file()


def public(obj: object) -> list[tuple[str, object]]:
    names = getattr(obj, "__all__", None) or [n for n in dir(obj) if not n.startswith("_")]
    return [(n, getattr(obj, n)) for n in names if not n.startswith("__")]


@pytest.mark.parametrize("module", [pylander, pylander.analysis, pylander.distributed, pylander.plots])
def test_every_public_name_has_a_docstring(module: object) -> None:
    assert (module.__doc__ or "").strip()
    missing = []
    for name, obj in public(module):
        if not (inspect.isclass(obj) or callable(obj)):
            continue
        if not (obj.__doc__ or "").strip():
            missing.append(name)
        if inspect.isclass(obj):
            for attr, member in vars(obj).items():
                if attr.startswith("_"):
                    continue
                if not (getattr(member, "__doc__", None) or "").strip():
                    missing.append(f"{name}.{attr}")
    assert not missing, missing
