"""The layers are folders, and imports only run down them: every import of every module (function
bodies included) is read from the source, so a lazy import cannot hide a cycle or a layer breach."""
import ast
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent

# Lowest first. A module may import its own package and any package of a lower rank.
LAYERS = {
    "quadsim.common": 0,
    "quadsim.model": 1,
    "quadsim.gait": 2,
    "quadsim.firmware": 3,
    "stm32emu": 0.5,  # the board emulator: imports nothing of quadsim
    "quadsim.sim": 4,
    "analysis": 5,
    "quadsim.studies": 6,
    "quadsim.link": 6,
    "quadsim.panel": 7,
    "quadsim.cli": 8,
    "quadsim.__main__": 9,
    "quadsim": -1,  # the package itself holds only __version__
}
# Pure layers: they take and return arrays and never import a physics engine.
PURE = ("quadsim.common", "quadsim.model", "quadsim.gait", "analysis")
ENGINES = ("pybullet", "mujoco")


def _modules():
    for top in ("quadsim", "analysis", "stm32emu"):
        for path in sorted((ROOT / top).rglob("*.py")):
            rel = path.relative_to(ROOT).with_suffix("")
            parts = rel.parts[:-1] if rel.name == "__init__" else rel.parts
            yield ".".join(parts), path, rel.name == "__init__"


MODULES = {name: (path, is_pkg) for name, path, is_pkg in _modules()}


def _layer(module: str) -> str:
    best = max((k for k in LAYERS if module == k or module.startswith(k + ".")), key=len)
    return best


def _imports(name: str, path: Path, is_pkg: bool) -> set[str]:
    """Absolute names of what the module imports (the longest known module each import names)."""
    tree = ast.parse(path.read_text(), str(path))
    package = name if is_pkg else name.rpartition(".")[0]
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")
                anchor = anchor[: len(anchor) - (node.level - 1)]
                base = ".".join(anchor + ([base] if base else []))
            targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in MODULES else base for a in node.names]
        else:
            continue
        out.update(targets)
    return out


GRAPH = {name: _imports(name, path, is_pkg) for name, (path, is_pkg) in MODULES.items()}


def test_every_import_runs_down_the_layers():
    breaches = []
    for name, targets in GRAPH.items():
        for t in targets:
            if not t.split(".")[0] in ("quadsim", "analysis", "stm32emu"):
                continue
            if LAYERS[_layer(t)] > LAYERS[_layer(name)] or (
                    LAYERS[_layer(t)] == LAYERS[_layer(name)] and _layer(t) != _layer(name)):
                breaches.append(f"{name} ({_layer(name)}) imports {t} ({_layer(t)})")
    assert not breaches, "\n".join(breaches)


def test_no_import_cycles():
    from graphlib import CycleError, TopologicalSorter

    internal = {n: {t for t in ts if t in MODULES and t != n and not n.startswith(t + ".")}
                for n, ts in GRAPH.items()}
    try:
        tuple(TopologicalSorter(internal).static_order())
    except CycleError as exc:
        pytest.fail(f"import cycle: {' -> '.join(exc.args[1])}")


@pytest.mark.parametrize("layer", PURE)
def test_pure_layers_never_import_an_engine(layer):
    for name, targets in GRAPH.items():
        if _layer(name) == layer:
            assert not {t.split(".")[0] for t in targets} & set(ENGINES), name


# Each engine has one adapter module, and it alone imports the engine.
ADAPTERS = {"pybullet": "quadsim.sim.pybullet_engine", "mujoco": "quadsim.sim.mujoco_engine"}


@pytest.mark.parametrize("engine", ENGINES)
def test_only_the_engine_adapter_imports_its_engine(engine):
    importers = sorted(n for n, ts in GRAPH.items() if engine in {t.split(".")[0] for t in ts})
    assert importers in ([], [ADAPTERS[engine]])


def test_importing_the_pure_layers_loads_no_engine():
    """What the source says, checked at run time too: no engine module ends up in sys.modules."""
    mods = [n for n in MODULES if _layer(n) in PURE]
    code = ("import importlib, sys\n"
            f"for m in {mods!r}: importlib.import_module(m)\n"
            f"print(sorted(m for m in sys.modules if m.split('.')[0] in {ENGINES!r}))")
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_every_package_has_a_layer():
    for name, (_, is_pkg) in MODULES.items():
        if is_pkg and name.count(".") <= 1:
            assert name in LAYERS or name.split(".")[0] in ("analysis", "stm32emu"), f"{name} has no layer"


def test_the_readme_layers_table_matches_the_folders():
    """README.md's layers table names every layer package, in the order of LAYERS, and nothing else."""
    import re

    text = (ROOT / "README.md").read_text()
    table = text[text.index("| layer | what it holds |"):].split("\n\n")[0]
    rows = [m.group(1).rstrip("/").replace("/", ".") for m in re.finditer(r"^\| `([\w/]+)` \|", table, re.M)]
    layered = sorted((k for k in LAYERS if k not in ("quadsim", "quadsim.__main__", "stm32emu")), key=LAYERS.get)
    assert [r for r in rows if r != "quadsim.data"] == layered
    on_disk = {p.parent.relative_to(ROOT).as_posix().replace("/", ".") for p in (ROOT / "quadsim").glob("*/__init__.py")}
    assert on_disk | {"quadsim.data", "analysis"} == set(rows)
