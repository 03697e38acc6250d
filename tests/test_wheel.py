"""The package works outside its checkout: a wheel built from the tree holds the robot file, the URDF
and the gait files, and the installed command writes the committed thesis turn report from another
directory, byte for byte."""
import filecmp
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import pytest

from .conftest import ROOT

pytestmark = pytest.mark.slow

DATA = ["quadsim/data/urdf/robot.yaml", "quadsim/data/urdf/quadruped.urdf.xacro", "quadsim/data/urdf/quadruped.urdf",
        "quadsim/data/gaits/default.yaml", "quadsim/data/gaits/variants.yaml", "quadsim/data/gaits/turn_pass.yaml",
        "quadsim/data/gaits/recipe.yaml", "quadsim/data/gaits/seeds.yaml", "quadsim/data/results/tuned-turn/tuned.yaml"]


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """A fresh venv holding the built wheel, not editable; its dependencies are seen through a .pth
    naming this venv's site-packages (whose own .pth files, the editable install among them, stay unread),
    so the test needs no network."""
    tmp = tmp_path_factory.mktemp("wheel")
    subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "--no-build-isolation", "-w",
                    str(tmp / "dist"), str(ROOT)], check=True, capture_output=True, text=True, timeout=300)
    wheel = next((tmp / "dist").glob("quadsim-*.whl"))
    venv = tmp / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True)
    site = Path(subprocess.run([venv / "bin" / "python", "-c", "import sysconfig; print(sysconfig.get_path('purelib'))"],
                               check=True, capture_output=True, text=True).stdout.strip())
    (site / "deps.pth").write_text(sysconfig.get_path("purelib") + "\n")
    subprocess.run([sys.executable, "-m", "pip", "--python", str(venv / "bin" / "python"), "install", "-q",
                    "--no-deps", "--no-index", str(wheel)], check=True, capture_output=True, text=True, timeout=300)
    return wheel, venv, tmp


def test_the_wheel_ships_the_package_data(installed):
    wheel, _, _ = installed
    names = set(zipfile.ZipFile(wheel).namelist())
    assert set(DATA) <= names
    for name in DATA:  # real copies, not links into a checkout
        assert zipfile.ZipFile(wheel).read(name) == (ROOT / name).read_bytes()


def test_the_installed_command_writes_the_committed_report_from_another_folder(installed):
    _, venv, tmp = installed
    elsewhere = tmp / "elsewhere"
    elsewhere.mkdir()
    where = subprocess.run([venv / "bin" / "python", "-c", "import quadsim; print(quadsim.__file__)"], cwd=elsewhere,
                           check=True, capture_output=True, text=True).stdout
    assert where.startswith(str(venv)), where
    r = subprocess.run([venv / "bin" / "quadsim", "report", "--gait", "turn", "--variant", "thesis", "--out", "x"], cwd=elsewhere,
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    for name in ("report.md", "report.json"):
        assert filecmp.cmp(elsewhere / "x" / name, ROOT / "results" / "turn-thesis" / name, shallow=False), name


def test_the_installed_command_says_what_needs_a_checkout(installed):
    _, venv, tmp = installed
    r = subprocess.run([venv / "bin" / "quadsim", "firmware", "regen", "--check"], cwd=tmp, capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 2 and "source checkout" in r.stderr and "Traceback" not in r.stderr, r.stderr
    v = subprocess.run([venv / "bin" / "quadsim", "--version"], cwd=tmp, capture_output=True, text=True)
    assert v.returncode == 0 and v.stdout.strip() == f"quadsim {__import__('quadsim').__version__}"


def test_the_installed_validation_reads_its_recipe_and_seed_registry(installed):
    """Outside the checkout the recipe and the seed registry come from the package: a development seed
    is refused naming the registry, and --check of an empty folder names the recipe's first episode."""
    _, venv, tmp = installed
    r = subprocess.run([venv / "bin" / "quadsim", "validate", "--seeds", "0", "--out", "v"], cwd=tmp,
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "seed 0 is a development seed (gaits/seeds.yaml" in r.stderr, r.stderr
    r = subprocess.run([venv / "bin" / "quadsim", "validate", "--seeds", "2026", "--out", "v", "--check"], cwd=tmp,
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 1 and "episode sweep_wide@2026#1 missing" in r.stderr, r.stderr
