"""Output targets: refused before any work starts when they cannot be written, and hidden temporaries
beside them (renamed into place when complete) created with the user's umask, as ``open`` would.

``tempfile.mkdtemp`` / ``mkstemp`` create ``drwx------`` / ``-rw-------`` whatever the umask; a
results directory renamed from one would stay private to its owner, so both are re-moded here.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from drake_runner.errors import InputError


def umask() -> int:
    """The process's umask (read by setting it and putting it back)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def check_writable(target: Path) -> None:
    """Refuse ``target`` (a file or directory to be created or replaced) when it could not be
    written: its nearest existing ancestor must be a directory this process may write into."""
    target = Path(target)
    parent = target.absolute().parent
    while not parent.exists() and parent != parent.parent:
        parent = parent.parent
    if not parent.is_dir():
        raise InputError(f"{target}: cannot be created ({parent} is not a directory)")
    try:                     # a probe, not os.access: that says yes to root on a read-only mount
        fd, probe = tempfile.mkstemp(prefix=".drake-runner-probe-", dir=parent)
    except OSError as error:
        raise InputError(f"{target}: cannot be written ({parent}: {error.strerror}); choose a writable place") from None
    os.close(fd)
    os.unlink(probe)


def temp_dir_beside(target: Path, kind: str = "partial") -> Path:
    """A new hidden directory ``.<name>.<kind>-XXXX`` beside ``target``, mode 0777 less the umask."""
    parent = Path(target).absolute().parent
    parent.mkdir(parents=True, exist_ok=True)
    path = Path(tempfile.mkdtemp(prefix=f".{Path(target).name}.{kind}-", dir=parent))
    os.chmod(path, 0o777 & ~umask())
    return path


@contextmanager
def directory_replaced_when_complete(target: Path) -> Iterator[Path]:
    """Yield a hidden directory beside ``target`` to write into; when the block ends normally it
    replaces ``target`` (an existing one is moved aside first, then removed), otherwise it is
    removed and ``target`` is left as it was."""
    target = Path(target)
    tmp = temp_dir_beside(target)
    try:
        yield tmp
        if target.exists():
            old = temp_dir_beside(target, "old")
            os.rename(target, old / "previous")
            os.rename(tmp, target)
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.rename(tmp, target)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


@contextmanager
def file_replaced_when_complete(target: Path, suffix: str = "") -> Iterator[str]:
    """Yield the path of a hidden file beside ``target`` to write; when the block ends normally it
    replaces ``target``, otherwise it is removed and ``target`` is left as it was."""
    fd, tmp = temp_file_beside(target, suffix)
    os.close(fd)
    try:
        yield tmp
        os.replace(tmp, target)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def temp_file_beside(target: Path, suffix: str = "") -> tuple[int, str]:
    """(fd, path) of a new hidden file ``.<name>.partial-XXXX<suffix>`` beside ``target``, mode 0666
    less the umask."""
    parent = Path(target).absolute().parent
    parent.mkdir(parents=True, exist_ok=True)
    fd, path = tempfile.mkstemp(prefix=f".{Path(target).name}.partial-", suffix=suffix, dir=parent)
    os.fchmod(fd, 0o666 & ~umask())
    return fd, path
