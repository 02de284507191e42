"""The folders are layers (docs/design.md, layers): a package imports only from itself and from
the layers below it, never upward or sideways, read from the source with `ast` (imports inside
functions count too); and importing the solver registry loads no back-end's library."""

from __future__ import annotations

import ast
import importlib.util
import subprocess
import sys
from pathlib import Path

import pytest

#: pathlife's packages, lowest first; bench and batch share a rank and must not import each other.
LAYERS = {"models": 0, "problems": 1, "solvers": 2, "runs": 3, "bench": 4, "batch": 4, "cli": 5}


def _package_folder(package: str) -> Path:
    return Path(importlib.util.find_spec(f"pathlife.{package}").submodule_search_locations[0])


def _imported_packages(path: Path, package: str, folder: Path) -> list[tuple[int, str]]:
    """(line, pathlife package) of every import in the file at `path`, which lies in `folder`,
    the folder of pathlife.<package>; relative imports are resolved against the file's place."""
    parts = ["pathlife", package, *path.relative_to(folder).parent.parts]
    found = []
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, ast.Import):
            targets = [alias.name.split(".") for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = parts[:len(parts) - node.level + 1] if node.level else []
            module = base + (node.module.split(".") if node.module else [])
            targets = [module] if len(module) > 1 else [module + [alias.name] for alias in node.names]
        else:
            continue
        found += [(node.lineno, target[1]) for target in targets if target[0] == "pathlife" and len(target) > 1]
    return found


def test_every_package_is_a_layer():
    """LAYERS names every package the project installs, so a new one cannot escape the check."""
    import tomllib
    pyproject = tomllib.loads((Path(__file__).parents[1] / "pyproject.toml").read_text())
    installed = {name.removeprefix("pathlife.") for name in pyproject["tool"]["setuptools"]["packages"]}
    assert installed == set(LAYERS)


@pytest.mark.parametrize("package", sorted(LAYERS))
def test_no_upward_or_sideways_import(package):
    folder = _package_folder(package)
    wrong = [f"{path.relative_to(folder.parent)}:{line} imports pathlife.{target}"
             for path in sorted(folder.rglob("*.py"))
             for line, target in _imported_packages(path, package, folder)
             if target != package and not LAYERS[target] < LAYERS[package]]
    assert not wrong, f"pathlife.{package} (layer {LAYERS[package]}) imports upward or sideways: {wrong}"


def test_the_import_reader_resolves_relative_imports(tmp_path):
    """The checker itself: `from ..x import y`, `from . import z` and `from .. import w` map to
    the packages they name, so a wrong import cannot pass for lack of parsing."""
    folder = tmp_path / "runs"
    (folder / "sub").mkdir(parents=True)
    source = folder / "sub" / "m.py"
    source.write_text("from ...bench.runner import Sweep\nfrom .. import figures\nfrom . import m2\n"
                      "def f():\n    from ...cli import entry\nimport pathlife.batch.run\nimport numpy\n")
    assert _imported_packages(source, "runs", folder) == [(1, "bench"), (2, "runs"), (3, "runs"), (6, "batch"),
                                                          (5, "cli")]


def test_importing_the_solvers_loads_no_back_end_library():
    """`import pathlife.solvers` (and listing its names) leaves casadi, numba, toppra and cvxpy
    unloaded: the registry imports a back-end on first use. In a fresh interpreter, since this
    one has loaded them already."""
    code = ("import sys, pathlife.solvers as s; names = list(s.SOLVERS); 'ipopt' in s.SOLVERS; "
            "print(','.join(m for m in ('casadi', 'numba', 'toppra', 'cvxpy') if m in sys.modules))")
    loaded = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip()
    assert loaded == "", f"import pathlife.solvers loaded {loaded}"


def test_the_top_level_help_loads_no_model_code():
    """`pathlife --help` parses without importing pinocchio, numpy or a back-end (cli/entry.py
    builds only the named command's arguments)."""
    code = ("import sys\nfrom pathlife.cli.entry import main\n"
            "try:\n    main(['--help'])\nexcept SystemExit:\n    pass\n"
            "print(','.join(m for m in ('numpy', 'pinocchio', 'casadi', 'numba') if m in sys.modules), "
            "file=sys.stderr)")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert "usage: pathlife" in done.stdout and done.stderr.strip() == ""
