"""Atomic writes and the --check mode shared by every generator."""
from __future__ import annotations

import os
import tempfile
from pathlib import Path


def write_atomic(path: str | Path, data: str | bytes) -> None:
    """Write ``data`` to ``path`` via a temporary file in the same folder and a rename.

    A reader never sees a half-written file; on any error the old file is left as it was.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    raw = data.encode() if isinstance(data, str) else data
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        # mkstemp makes the file private (0600); a generated file is as readable as any other.
        os.fchmod(fd, 0o644)
        with os.fdopen(fd, "wb") as f:
            f.write(raw)
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


def is_stale(path: str | Path, expected: str | bytes) -> bool:
    """True when ``path`` is missing or its bytes differ from ``expected``."""
    path = Path(path)
    raw = expected.encode() if isinstance(expected, str) else expected
    try:
        return path.read_bytes() != raw
    except FileNotFoundError:
        return True


def repo_relative(path: str | Path) -> str:
    """``path`` relative to the repository when it lies inside it (so outputs match in every clone)."""
    from .robot import REPO_ROOT

    p = Path(path).resolve()
    try:
        return p.relative_to(REPO_ROOT).as_posix()
    except ValueError:
        return str(p)


def read_yaml(path: str | Path):
    """Parse a YAML file; a missing/unreadable file or bad YAML is an InputError naming the file."""
    import yaml

    from .errors import InputError

    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise InputError(str(path), "(file)", f"cannot read: {exc.strerror or exc}") from None
    try:
        # LibYAML when the wheel has it: parsing the gait and variant files is part of every episode.
        return yaml.load(text, Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader))
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}" if mark else "(file)"
        raise InputError(str(path), where, f"invalid YAML: {getattr(exc, 'problem', exc)}") from None
