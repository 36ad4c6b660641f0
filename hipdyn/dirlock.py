"""One writer at a time: the lock on a result directory (``DIR/.hipdyn.lock``)."""

from __future__ import annotations

import contextlib
import errno
import fcntl
import os
from pathlib import Path

from hipdyn.errors import ResultsError

__all__ = ["LOCK_FILE", "DirectoryLock", "holder_text", "is_locked"]

LOCK_FILE = ".hipdyn.lock"


class DirectoryLock:
    """An exclusive, non-blocking lock on a result directory (``DIR/.hipdyn.lock``).

    ``fcntl.flock`` on the lock file: the kernel drops it when the holder dies,
    so a killed run never leaves the directory locked.  The file holds the
    holder's pid, for the message a second writer gets.

    Raises
    ------
    ResultsError
        From :meth:`acquire` when another process holds the lock.
    """

    def __init__(self, out_dir: str | Path):
        self.path = Path(out_dir) / LOCK_FILE
        self._fd: int | None = None

    def acquire(self) -> DirectoryLock:
        while True:
            try:
                fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
            except OSError as exc:
                raise ResultsError(f"{self.path.parent}: cannot create the lock file "
                                   f"({exc.strerror or exc}); check that the folder is "
                                   "writable") from None
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError as exc:
                os.close(fd)
                if exc.errno not in (errno.EAGAIN, errno.EACCES):
                    raise ResultsError(f"{self.path}: cannot lock ({exc.strerror})") from None
                raise ResultsError(f"{self.path.parent}: another hipdyn process "
                                   f"({holder_text(self.path)}) is writing this result "
                                   "directory; wait for it to finish or choose another "
                                   "--out") from None
            # the previous holder may have unlinked the file between our open and lock
            try:
                same = os.fstat(fd).st_ino == os.stat(self.path).st_ino
            except FileNotFoundError:
                same = False
            if same:
                break
            os.close(fd)
        try:
            os.ftruncate(fd, 0)
            os.write(fd, f"{os.getpid()}\n".encode())
        except OSError:
            pass  # a full disk: the lock holds all the same, only the pid is not shown
        self._fd = fd
        return self

    def release(self) -> None:
        if self._fd is None:
            return
        with contextlib.suppress(OSError):
            self.path.unlink()
        os.close(self._fd)
        self._fd = None

    def __enter__(self) -> DirectoryLock:
        return self.acquire()

    def __exit__(self, *exc) -> None:
        self.release()


def holder_text(lock_path: Path) -> str:
    try:
        pid = lock_path.read_text(encoding="ascii").strip()
    except (OSError, UnicodeDecodeError):
        pid = ""
    return f"pid {pid}" if pid.isdigit() else "pid unknown"


def is_locked(out_dir: str | Path) -> bool:
    """True while a live process holds the directory's lock."""
    path = Path(out_dir) / LOCK_FILE
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return False
    try:
        fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
    except OSError:
        return True
    finally:
        os.close(fd)
    return False
