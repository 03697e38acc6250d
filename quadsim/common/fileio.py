"""Atomic writes and the --check mode shared by every generator."""
from __future__ import annotations

import os
import sys
import tempfile
from pathlib import Path


def write_atomic(path: str | Path, data: str | bytes) -> None:
    """Write ``data`` to ``path`` via a temporary file in the same folder and a rename.

    A reader never sees a half-written file; on any error the old file is left as it was.
    """
    path = Path(path)
    raw = data.encode() if isinstance(data, str) else data
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    except OSError as exc:
        # Name the file the caller asked for, not the temporary one beside it.
        raise OSError(exc.errno, exc.strerror, str(path)) from None
    try:
        # mkstemp makes the file private (0600); a generated file is as readable as any other.
        os.fchmod(fd, 0o644)
        with os.fdopen(fd, "wb") as f:
            f.write(raw)
        os.replace(tmp, path)
    except BaseException as exc:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        if isinstance(exc, OSError):
            raise OSError(exc.errno, exc.strerror, str(path)) from None
        raise


def is_stale(path: str | Path, expected: str | bytes) -> bool:
    """True when ``path`` is missing or its bytes differ from ``expected``."""
    path = Path(path)
    raw = expected.encode() if isinstance(expected, str) else expected
    try:
        return path.read_bytes() != raw
    except FileNotFoundError:
        return True


def check_or_write(path: str | Path, expected: str | bytes, check: bool, shown: str, regenerate: str) -> int:
    """A generator's last step: with ``check``, compare ``path`` with ``expected`` and write nothing; else
    write it atomically. Prints one line naming ``shown`` (stale: on stderr, with the ``regenerate``
    command). Returns the exit status: 1 when stale, else 0."""
    if not check:
        write_atomic(path, expected)
        print(f"wrote {shown}")
        return 0
    if is_stale(path, expected):
        print(f"{shown}: stale; regenerate with `{regenerate}`", file=sys.stderr)
        return 1
    print(f"{shown}: up to date")
    return 0


def repo_relative(path: str | Path) -> str:
    """``path`` as outputs name it (relative to the package data or the checkout; see resources.display_path)."""
    from quadsim.common.resources import display_path

    return display_path(path)


def read_yaml(path: str | Path):
    """Parse an input YAML file strictly (:mod:`quadsim.common.yamlio`); any problem is an InputError naming the file."""
    from quadsim.common.yamlio import read_yaml as strict_read_yaml

    return strict_read_yaml(path)


# Linux renameat2(2): swap two paths in one step.
_RENAME_EXCHANGE = 2
_AT_FDCWD = -100


def _exchange(a: Path, b: Path) -> bool:
    """Swap the directories ``a`` and ``b`` atomically (Linux renameat2 RENAME_EXCHANGE); False where the
    system call is missing (another OS, an old kernel or a file system without it)."""
    import ctypes
    import errno
    import sys

    if not sys.platform.startswith("linux"):
        return False
    libc = ctypes.CDLL(None, use_errno=True)
    renameat2 = getattr(libc, "renameat2", None)
    if renameat2 is None:
        return False
    renameat2.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint]
    if renameat2(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE) == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.ENOSYS, errno.EINVAL, errno.ENOTSUP):
        return False
    raise OSError(err, os.strerror(err), str(b))


def _fsync_dir(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY | os.O_DIRECTORY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def write_folder_atomic(out_dir: str | Path, files: dict, may_replace=lambda name: False) -> list[Path]:
    """Make ``out_dir`` hold exactly ``files`` (name -> str, bytes, or a callable writing that path), all
    at once: a process killed at any moment leaves the old folder or the new one, never a mix.

    The new folder is built in a hidden sibling, ``.NAME.staging``, then swapped with the old one in one
    system call (Linux renameat2 RENAME_EXCHANGE) and the old one, now in the sibling, deleted. A sibling
    a killed run left behind is deleted by the next run. Writers into one parent folder take turns (a
    lock on the parent). A folder holding anything but these files and names ``may_replace`` allows is
    refused (InputError) and left alone: the swap would delete it. Without renameat2 the old folder is
    moved aside first, so for a moment there is none. Returns the paths written.
    """
    import fcntl
    import shutil

    out = Path(out_dir)
    parent = out.absolute().parent
    parent.mkdir(parents=True, exist_ok=True)
    check_replaceable_folder(out, lambda n: n in files or may_replace(n))
    staging = parent / f".{out.name}.staging"
    lock = os.open(parent, os.O_RDONLY | os.O_DIRECTORY)
    try:
        fcntl.flock(lock, fcntl.LOCK_EX)
        for stale in (staging, parent / f".{out.name}.old"):
            shutil.rmtree(stale, ignore_errors=True)  # a killed run's
        staging.mkdir()
        for name, data in files.items():
            path = staging / name
            if callable(data):
                data(path)
            else:
                with open(path, "xb") as f:
                    f.write(data.encode() if isinstance(data, str) else data)
                    f.flush()
                    os.fsync(f.fileno())
        _fsync_dir(staging)
        if not out.exists():
            os.rename(staging, out)
        elif not _exchange(staging, out):
            aside = parent / f".{out.name}.old"
            shutil.rmtree(aside, ignore_errors=True)
            os.rename(out, aside)
            os.rename(staging, out)
            staging = aside
        shutil.rmtree(staging, ignore_errors=True)  # the old folder
        _fsync_dir(parent)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    finally:
        os.close(lock)
    return [out / name for name in files]


def check_replaceable_folder(out_dir: str | Path, may_replace) -> None:
    """InputError unless ``out_dir`` is missing or a folder (not a link to one) holding only names that
    ``may_replace`` allows: :func:`write_folder_atomic` replaces it whole."""
    from quadsim.common.errors import InputError

    out = Path(out_dir)
    if not (out.exists() or out.is_symlink()):
        return
    if out.is_symlink():
        raise InputError(str(out), "--out", "is a symbolic link; the folder is replaced whole, so give the "
                                            "folder itself")
    if not out.is_dir():
        raise InputError(str(out), "--out", "is not a folder")
    foreign = sorted(n for n in os.listdir(out) if not may_replace(n))
    if foreign:
        raise InputError(str(out), "--out", f"holds {foreign[0]!r}, which is not part of this output; the whole "
                                            "folder is replaced, so choose an empty folder or an earlier one")
