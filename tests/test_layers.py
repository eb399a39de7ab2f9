"""The package's layers, read from its own imports: each imports only from the layers before it."""

import ast
from pathlib import Path

import quadawc

PACKAGE = Path(quadawc.__file__).parent
#: The layers in order, as README.md draws them ("quadawc" is the top-level package: its API and version).
LAYERS = ["_lanes", "_jit", "validate", "model", "control", "strategies", "design", "scenario", "sim", "quadawc", "envs", "campaign",
          "plots", "analysis", "cli"]


def _layer(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "quadawc"


def _imports():
    """(importing module, imported module) for every quadawc import in the package, lazy ones included."""
    for path in PACKAGE.rglob("*.py"):
        module = ".".join(("quadawc",) + path.relative_to(PACKAGE).with_suffix("").parts).removesuffix(".__init__")
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module and node.module.split(".")[0] == "quadawc":
                yield module, node.module
            elif isinstance(node, ast.Import):
                yield from ((module, a.name) for a in node.names if a.name.split(".")[0] == "quadawc")


def test_every_module_belongs_to_a_layer():
    assert {_layer(m) for m, _ in _imports()} <= set(LAYERS)


def test_no_layer_imports_from_a_later_one():
    backwards = sorted({(a, b) for a, b in _imports()
                        if a != "quadawc" and LAYERS.index(_layer(b)) > LAYERS.index(_layer(a))})
    assert backwards == []


def test_no_module_imports_another_modules_private_names():
    private = []
    for path in PACKAGE.rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("quadawc"):
                private += [(str(path.relative_to(PACKAGE)), node.module, a.name) for a in node.names
                            if a.name.startswith("_") and not a.name.startswith("__")]
    # quadawc._jit is the package's own compile wrapper, a module that is private as a whole.
    assert private == []
