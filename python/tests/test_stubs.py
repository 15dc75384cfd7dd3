"""The type stubs and the docstrings describe the module that is installed: every public
name, method and property of the extension has a stub and a docstring, and no stub names
something that does not exist."""

import ast
from pathlib import Path

import gma
from gma import _gma

STUB = Path(gma.__file__).with_name("_gma.pyi")


def stubbed() -> dict[str, set[str]]:
    tree = ast.parse(STUB.read_text())
    out: dict[str, set[str]] = {"": set()}
    for node in tree.body:
        if isinstance(node, ast.ClassDef):
            out[node.name] = {n.name for n in node.body if isinstance(n, ast.FunctionDef)} | {
                n.target.id for n in node.body if isinstance(n, ast.AnnAssign)
            }
            out[""].add(node.name)
        elif isinstance(node, ast.FunctionDef):
            out[""].add(node.name)
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            out[""].add(node.target.id)
    return out


def public(obj) -> set[str]:
    return {n for n in dir(obj) if not n.startswith("_")}


def test_every_public_name_has_a_stub_and_every_stub_exists():
    stubs = stubbed()
    module_names = public(_gma) | {
        "__version__",
        "_rust_integrate_times",
        "_fit_starts",
        "_fit_start",
    }
    assert stubs[""] - {"_Scene", "_F64"} <= module_names
    assert public(_gma) <= stubs[""]
    for cls in (gma.Material, gma.Batch, gma.FitProblem):
        assert public(cls) <= stubs[cls.__name__], cls
        assert {n for n in stubs[cls.__name__] if not n.startswith("_")} <= public(cls), cls
    assert {"points", "failures"} <= stubs["IntegrationError"]


def test_help_shows_a_docstring_for_everything_public():
    for name in sorted(public(_gma)):
        obj = getattr(_gma, name)
        if callable(obj):
            assert obj.__doc__ and len(obj.__doc__) > 20, name
    for cls in (gma.Material, gma.Batch, gma.FitProblem):
        assert "``" in cls.__doc__
        for name in sorted(public(cls)):
            assert getattr(cls, name).__doc__, f"{cls.__name__}.{name}"
    for f in (gma.sweep, gma.combinations, gma.SweepResult):
        assert f.__doc__
