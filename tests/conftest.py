import os
import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import settings

ROOT = Path(__file__).resolve().parent.parent

# CI (CI set in the environment) draws the same property-test examples on every run, so a red build
# always reproduces; elsewhere hypothesis explores new examples each run and keeps failures in
# .hypothesis/. `--hypothesis-profile explore` or `ci` picks one explicitly.
# No deadline: a timing is a benchmark, and a loaded machine would fail a slow first call.
settings.register_profile("ci", derandomize=True, print_blob=True, deadline=None)
settings.register_profile("explore", print_blob=True, deadline=None)
settings.load_profile("ci" if os.environ.get("CI") else "explore")


def pytest_configure(config):
    # Build the host firmware once, before xdist's workers start, so they never run cmake on one
    # build directory at the same time (make test has built it already; then this is a no-op).
    if hasattr(config, "workerinput") or not getattr(config.option, "numprocesses", None):
        return
    if "not slow" in (config.option.markexpr or ""):
        return  # make test-fast: the tests that need the C build are all marked slow
    from quadsim.firmware.binding import build_library

    try:
        build_library()
    except (OSError, subprocess.CalledProcessError):
        pass  # no cmake or a broken build: the firmware tests say so themselves
    try:  # and the MuJoCo adapter's C loop, for the same reason
        from quadsim.sim.mujoco_engine import build_tick_library

        build_tick_library()
    except (ImportError, OSError, RuntimeError):
        pass  # no mujoco or no compiler: the engine's tests say so themselves


def run_cli(*args, cwd=ROOT, timeout=600):
    """Run the real console entry point in a subprocess; returns CompletedProcess (text)."""
    env = dict(os.environ, PYTHONHASHSEED="0")
    return subprocess.run([sys.executable, "-m", "quadsim", *map(str, args)], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=timeout)


@pytest.fixture
def cli():
    return run_cli


def load_benchmark(name: str):
    """The module of ``benchmarks/NAME.py``, loaded afresh (its globals may be patched by the test)."""
    import importlib.util

    spec = importlib.util.spec_from_file_location(name, ROOT / "benchmarks" / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def compare_runs(folder: Path, variants: dict, amount: float, runs: dict) -> tuple:
    """A small 2-scenario turn comparison of ``variants`` (a variants-file mapping) through the real CLI,
    once per ``runs`` entry ({name: extra args}), each into ``folder / name``. Returns (the variants
    file, the common arguments, and each run's folder in ``runs``' order)."""
    import yaml

    f = folder / "small.yaml"
    f.write_text(yaml.safe_dump(variants))
    common = ("compare", f, "--gait", "turn", "--amount", amount, "--scenarios", 2, "--no-progress")
    for name, extra in runs.items():
        r = run_cli(*common, "--out", folder / name, *extra)
        assert r.returncode == 0, r.stderr
    return (f, common, *(folder / name for name in runs))
