"""The package's layers, read from its import graph (no module is imported).

Every module of ``bedsim/`` is parsed with :mod:`ast` and each of its imports of
a bedsim module is collected: absolute (``bedsim.core.jit``) and relative
(``from ..core import jit``) ones, at module level and inside functions. The
layers, outermost first, and what each may import (besides its own layer):

=========  ==========================================================
edge       ``bedsim.edge.*`` and ``bedsim/__init__.py``, ``__main__.py``,
           ``api.py``: may import every layer
commands   build, driver, core, io
build      driver, core
driver     core
core       nothing outside core
io         ``bedsim.core.state`` and ``bedsim.core.records`` (numba-free)
analysis   io, ``bedsim.core.state``
=========  ==========================================================

Every module may import ``bedsim.edge.errors`` (the one error type, a leaf) and
``__version__`` from ``bedsim`` itself.
"""

from __future__ import annotations

import ast
import subprocess
import sys
import textwrap
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "bedsim"

LAYERS = ("edge", "commands", "build", "driver", "core", "io", "analysis")
# top-level modules that belong to the edge
EDGE_TOP = {"bedsim", "bedsim.__main__", "bedsim.api"}
# other layers each layer may import (its own layer is always allowed)
MAY_IMPORT = {
    "edge": set(LAYERS),
    "commands": {"build", "driver", "core", "io"},
    "build": {"driver", "core"},
    "driver": {"core"},
    "core": set(),
    "io": set(),
    "analysis": {"io"},
}
# single modules a layer may import although their layer is not allowed to it
MAY_IMPORT_MODULES = {
    "io": {"bedsim.core.state", "bedsim.core.records"},
    "analysis": {"bedsim.core.state"},
}
ANYONE_MAY_IMPORT = {"bedsim.edge.errors"}
LEAVES = ("bedsim.edge.errors", "bedsim.core.state", "bedsim.core.records")


@dataclass(frozen=True)
class Import:
    source: str  # importing module
    target: str  # imported bedsim module (or package)
    names: tuple[str, ...]  # names taken from it by `from target import ...`; () for `import`
    file: str
    line: int


def module_name(path: Path, package: Path) -> str:
    parts = list(path.relative_to(package.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def source_modules(package: Path = PACKAGE) -> dict[str, Path]:
    """Every module of the source tree, by dotted name."""
    return {module_name(p, package): p for p in sorted(package.rglob("*.py"))
            if "__pycache__" not in p.parts}


def imports_of(name: str, path: Path, modules: dict[str, Path]) -> Iterator[Import]:
    """The bedsim imports of one module, wherever they are in it."""
    is_package = path.name == "__init__.py"
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    file = path.relative_to(ROOT).as_posix() if path.is_relative_to(ROOT) else str(path)
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name == "bedsim" or alias.name.startswith("bedsim."):
                    yield Import(name, alias.name, (), file, node.lineno)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = name.split(".") if is_package else name.split(".")[:-1]
                up = node.level - 1
                if up > len(base) - 1:
                    raise AssertionError(f"{file}:{node.lineno}: relative import above bedsim")
                base = base[:len(base) - up]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if not (target == "bedsim" or target.startswith("bedsim.")):
                continue
            plain = []
            for alias in node.names:
                sub = f"{target}.{alias.name}"
                if sub in modules:  # `from bedsim.core import jit`: the module jit
                    yield Import(name, sub, (), file, node.lineno)
                else:
                    plain.append(alias.name)
            if plain:
                yield Import(name, target, tuple(plain), file, node.lineno)


def all_imports(package: Path = PACKAGE) -> list[Import]:
    modules = source_modules(package)
    return [imp for name, path in modules.items() for imp in imports_of(name, path, modules)]


def layer_of(module: str) -> str | None:
    if module in EDGE_TOP:
        return "edge"
    parts = module.split(".")
    if len(parts) >= 2 and parts[1] in LAYERS:
        return parts[1]
    return None


def violation(imp: Import) -> str | None:
    """Why this import breaks the layers, or None."""
    if imp.target in ANYONE_MAY_IMPORT:
        return None
    if imp.target == "bedsim" and imp.names == ("__version__",):
        return None
    src, dst = layer_of(imp.source), layer_of(imp.target)
    if src is None:
        return f"{imp.source} is in no layer (add it to one of {', '.join(LAYERS)})"
    if dst is None:
        return f"imports {imp.target}, which is in no layer"
    if src == dst or dst in MAY_IMPORT[src] or imp.target in MAY_IMPORT_MODULES.get(src, ()):
        return None
    allowed = sorted(MAY_IMPORT[src] | MAY_IMPORT_MODULES.get(src, set()))
    return (f"{src} imports {dst} ({imp.target}); {src} may import "
            f"{', '.join(allowed) or 'nothing outside ' + src}")


def describe(imp: Import, why: str) -> str:
    what = imp.target + (f" ({', '.join(imp.names)})" if imp.names else "")
    return f"{imp.file}:{imp.line}: {imp.source} -> {what}: {why}"


def test_every_module_is_in_a_layer():
    loose = sorted(m for m in source_modules() if layer_of(m) is None)
    assert not loose, f"modules in no layer: {loose}"


def test_imports_follow_the_layers():
    bad = [describe(imp, why) for imp in all_imports() if (why := violation(imp))]
    assert not bad, "layer violations:\n" + "\n".join(bad)


def test_core_imports_no_outer_layer():
    # the rule above, stated for the core alone: it runs without the CLI, the
    # case reader, the builders or the output files
    bad = [describe(imp, "core imports an outer layer")
           for imp in all_imports()
           if layer_of(imp.source) == "core" and imp.target not in ANYONE_MAY_IMPORT
           and layer_of(imp.target) != "core"]
    assert not bad, "\n".join(bad)


def test_leaves_import_no_bedsim_module():
    modules = source_modules()
    for leaf in LEAVES:
        assert leaf in modules, f"{leaf} is missing"
        found = [describe(imp, "a leaf imports bedsim")
                 for imp in imports_of(leaf, modules[leaf], modules)]
        assert not found, "\n".join(found)


def test_the_collector_sees_relative_and_local_imports(tmp_path):
    pkg = tmp_path / "bedsim"
    (pkg / "core").mkdir(parents=True)
    (pkg / "io").mkdir()
    for f in ("__init__.py", "core/__init__.py", "core/jit.py", "core/state.py",
              "io/__init__.py"):
        (pkg / f).write_text("")
    (pkg / "io" / "netcdf.py").write_text(textwrap.dedent("""
        from . import other
        from ..core import jit, CONSTANT
        from bedsim import __version__
        def f():
            from ..core.state import FREE
            import bedsim.core.jit
    """))
    modules = source_modules(pkg)
    found = {(i.target, i.names) for i in imports_of("bedsim.io.netcdf", pkg / "io" / "netcdf.py",
                                                       modules)}
    assert found == {("bedsim.io", ("other",)), ("bedsim.core.jit", ()),
                     ("bedsim.core", ("CONSTANT",)), ("bedsim", ("__version__",)),
                     ("bedsim.core.state", ("FREE",))}
    io = next(i for i in imports_of("bedsim.io.netcdf", pkg / "io" / "netcdf.py", modules)
              if i.target == "bedsim.core.jit")
    assert "io may import" in violation(io)


def test_state_records_and_analysis_load_no_numba():
    code = textwrap.dedent("""
        import sys
        import bedsim.core.state, bedsim.core.records, bedsim.analysis
        bad = sorted(m for m in sys.modules if m.split(".")[0] in ("numba", "llvmlite"))
        assert not bad, bad
        print("clean")
    """)
    proc = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 0 and proc.stdout.strip() == "clean", proc.stderr
