"""Where quadsim finds its files.

Package data (the robot file, the xacro, the URDF, the gait files, the tuned gait) ships inside the
package as ``quadsim/data`` and is read through :mod:`importlib.resources`; in a source checkout that folder
links to the checkout's ``urdf/``, ``gaits/`` and ``results/tuned-turn/``. The C firmware and the committed
results exist in a checkout only: :func:`checkout_path` says so in one line when they are missing.
"""
from __future__ import annotations

from importlib.resources import files
from pathlib import Path

# A real folder: xacro, pybullet and cffi need file-system paths, and a wheel installs unzipped.
DATA_ROOT = Path(str(files("quadsim") / "data"))
# The source checkout this package sits in (the folder holding quadsim/ and firmware/), when it does.
REPO_ROOT = Path(__file__).resolve().parents[2]
IN_CHECKOUT = (REPO_ROOT / "firmware" / "CMakeLists.txt").is_file() and (REPO_ROOT / "quadsim").is_dir()


def data_path(relative: str) -> Path:
    """A package data file, e.g. ``data_path("gaits/default.yaml")`` (a path relative to the data root)."""
    return DATA_ROOT / relative


def checkout_path(relative: str, what: str) -> Path:
    """A file of the source checkout (``firmware/...``); an InputError naming ``what`` needs it outside one."""
    if not IN_CHECKOUT:
        from quadsim.common.errors import InputError

        raise InputError(what, relative, "needs the quadsim source checkout (it is not in the installed package); "
                         "run it from a clone of the repository")
    return REPO_ROOT / relative


def display_path(path: str | Path) -> str:
    """``path`` as outputs name it: relative to the data root or the checkout when it lies inside one
    (so reports match in every clone and install), else absolute."""
    p = Path(path).resolve()
    for root, ok in ((DATA_ROOT.resolve(), True), (REPO_ROOT, IN_CHECKOUT)):
        if ok:
            try:
                return p.relative_to(root).as_posix()
            except ValueError:
                pass
    return str(p)
