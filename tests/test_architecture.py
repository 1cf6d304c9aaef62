"""The package's shape, as docs/architecture.md states it: layers import downward only, no module
takes another's private name, a function-level import says why, and modules and functions stay
readable in size (a compiled kernel whose length is the physics says so in its docstring)."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parents[1] / "moonraker_mj"

# lowest first; a module may import its own layer and those below it
LAYERS = (
    ("base", ("__init__", "errors", "_io", "_progress", "_jitcache", "figures", "benchmarks", "units")),
    ("parameters", ("parameters", "variants")),
    ("terramechanics", ("terramechanics",)),
    ("forcetable", ("forcetable",)),
    ("sim", ("sim",)),
    ("runs", ("viz", "batch", "uq", "compensate")),
    ("measured", ("measured", "static_tests")),
    ("diagnose", ("diagnose", "timeseries")),
    ("synth", ("synth",)),
    ("cli", ("cli", "__main__")),
)
MAX_MODULE_LINES = 600
MAX_FUNCTION_LINES = 80


def _modules():
    return sorted(p for p in PKG.rglob("*.py") if "__pycache__" not in p.parts)


def _dotted(path: Path) -> str:
    rel = path.relative_to(PKG).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__" and len(parts) > 1:
        parts = parts[:-1]
    return ".".join(parts)


def _layer(dotted: str) -> int:
    top = dotted.split(".")[0]
    for i, (_, tops) in enumerate(LAYERS):
        if top in tops:
            return i
    raise AssertionError(f"moonraker_mj.{dotted} is in no layer: add it to LAYERS here and to docs/architecture.md")


def _resolve(path: Path, node: ast.ImportFrom) -> str | None:
    """The imported module of ``from X import ...`` as a dotted name inside the package (None outside)."""
    if node.level == 0:
        mod = node.module or ""
        return mod[len("moonraker_mj."):] if mod.startswith("moonraker_mj.") else ("" if mod == "moonraker_mj" else None)
    pkg = list(path.relative_to(PKG).parent.parts)
    base = pkg[:len(pkg) - (node.level - 1)] if node.level > 1 else pkg
    return ".".join(base + ([node.module] if node.module else []))


def _imports(path: Path):
    """(line, imported module inside the package, imported names) of every import of the package."""
    tree = ast.parse(path.read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            mod = _resolve(path, node)
            if mod is not None:
                yield node, mod, [a.name for a in node.names]
        elif isinstance(node, ast.Import):
            for a in node.names:
                if a.name.startswith("moonraker_mj."):
                    yield node, a.name[len("moonraker_mj."):], []


def _is_module(dotted: str) -> bool:
    p = PKG.joinpath(*dotted.split(".")) if dotted else PKG
    return p.with_suffix(".py").is_file() or (p / "__init__.py").is_file()


@pytest.mark.parametrize("path", _modules(), ids=lambda p: _dotted(p))
def test_layers_import_downward(path):
    me = _layer(_dotted(path))
    for node, mod, names in _imports(path):
        targets = [mod] if mod else []
        if not mod:  # `from moonraker_mj import x` / `from .. import x`: x is a module or a root name
            targets = [n for n in names if _is_module(n)] or ["__init__"]
        for t in targets:
            assert _layer(t) <= me, (f"{path.relative_to(PKG.parent)}:{node.lineno} imports moonraker_mj.{t} "
                                     f"({LAYERS[_layer(t)][0]}), a layer above {LAYERS[me][0]}")


@pytest.mark.parametrize("path", _modules(), ids=lambda p: _dotted(p))
def test_no_private_names_across_modules(path):
    aliases = set()
    for node, mod, names in _imports(path):
        for a in node.names:
            full = f"{mod}.{a.name}".strip(".")
            if (isinstance(node, ast.ImportFrom) and a.name.startswith("_") and not a.name.startswith("__")
                    and not _is_module(full)):
                raise AssertionError(f"{path.relative_to(PKG.parent)}:{node.lineno} imports the private name "
                                     f"{a.name} of moonraker_mj.{mod}: make it public where it belongs")
            if _is_module(full):
                aliases.add(a.asname or a.name)
    tree = ast.parse(path.read_text())
    for node in ast.walk(tree):
        if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id in aliases
                and node.attr.startswith("_") and not node.attr.startswith("__")):
            raise AssertionError(f"{path.relative_to(PKG.parent)}:{node.lineno} uses {node.value.id}.{node.attr}, "
                                 "another module's private name")


def _function_level_imports(tree):
    """(function, its import statements) for every function that imports inside its body."""
    for fn in ast.walk(tree):
        if isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)):
            nodes = [n for stmt in fn.body for n in ast.walk(stmt) if isinstance(n, (ast.Import, ast.ImportFrom))]
            if nodes:
                yield fn, nodes


@pytest.mark.parametrize("path", _modules(), ids=lambda p: _dotted(p))
def test_function_level_imports_say_why(path):
    """An import inside a function is for an optional or heavy dependency (or a cycle), and a
    comment on one of the function's imports, on the line above one, or the function's docstring
    says which."""
    lines = path.read_text().splitlines()
    for fn, nodes in _function_level_imports(ast.parse("\n".join(lines))):
        near = {j for n in nodes for j in range(n.lineno - 2, n.end_lineno)}
        said = "import" in (ast.get_docstring(fn) or "")
        assert said or any("#" in lines[j] for j in near if j >= 0), (
            f"{path.relative_to(PKG.parent)}:{nodes[0].lineno}: {fn.name} imports inside the function with no comment "
            "saying why (an optional or heavy dependency, or an import cycle); otherwise import at the top")


@pytest.mark.parametrize("path", _modules(), ids=lambda p: _dotted(p))
def test_modules_and_functions_stay_readable(path):
    text = path.read_text()
    n = len(text.splitlines())
    assert n <= MAX_MODULE_LINES, f"{path.relative_to(PKG.parent)} has {n} lines (at most {MAX_MODULE_LINES}): split it"
    for node in ast.walk(ast.parse(text)):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            length = node.end_lineno - node.lineno + 1
            doc = ast.get_docstring(node) or ""
            compiled = any("njit" in ast.unparse(d) for d in node.decorator_list)
            if length > MAX_FUNCTION_LINES and not (compiled and "compiled kernel" in doc):
                raise AssertionError(f"{path.relative_to(PKG.parent)}:{node.lineno} {node.name} has {length} lines "
                                     f"(at most {MAX_FUNCTION_LINES}, or a compiled kernel that says so)")


def test_the_layer_check_catches_an_upward_import(tmp_path):
    """The check itself: a terramechanics module importing the diagnosis is refused."""
    fake = tmp_path / "moonraker_mj"
    (fake / "terramechanics").mkdir(parents=True)
    (fake / "diagnose").mkdir()
    (fake / "diagnose" / "__init__.py").write_text("")
    bad = fake / "terramechanics" / "bad.py"
    bad.write_text("from ..diagnose import diagnose\n")
    globals()["PKG"], old = fake, PKG
    try:
        with pytest.raises(AssertionError, match="a layer above terramechanics"):
            test_layers_import_downward(bad)
    finally:
        globals()["PKG"] = old
