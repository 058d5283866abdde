"""Output targets: refused before any work starts when they cannot be written, and hidden temporaries
beside them (renamed into place when complete) created with the user's umask, as ``open`` would.

``tempfile.mkdtemp`` / ``mkstemp`` create ``drwx------`` / ``-rw-------`` whatever the umask; a
results directory renamed from one would stay private to its owner, so both are re-moded here.
"""

from __future__ import annotations

import os
import tempfile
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


def temp_file_beside(target: Path, suffix: str = "") -> tuple[int, str]:
    """(fd, path) of a new hidden file ``.<name>.partial-XXXX<suffix>`` beside ``target``, mode 0666
    less the umask."""
    parent = Path(target).absolute().parent
    parent.mkdir(parents=True, exist_ok=True)
    fd, path = tempfile.mkstemp(prefix=f".{Path(target).name}.partial-", suffix=suffix, dir=parent)
    os.fchmod(fd, 0o666 & ~umask())
    return fd, path
