"""Atomic file writing: a temporary file in the target's folder, fsync, rename.

Readers never see a half-written file, and a run killed at any moment leaves
either the previous version or the new one.  Temporary files are named
``.<name>.<random>.hipdyn-tmp<suffix>`` (the suffix is kept so that writers which
infer a format from it, such as matplotlib, still work; the ``hipdyn-tmp`` mark
is what lets the clean-up tell hipdyn's own leftovers from a user's ``*.tmp``
files, which it never touches).  A writer unlinks its
temporary on any failure; a temporary left by a killed process is removed by
:func:`remove_stale_temporaries`, which the result-directory writer calls once
it holds the directory's lock.
"""

from __future__ import annotations

import contextlib
import errno
import hashlib
import os
import re
import tempfile
from pathlib import Path

from hipdyn.errors import HipdynError, ResultsError


def file_sha256(path: str | os.PathLike) -> str | None:
    """SHA-256 of a file's bytes (read in 1 MiB blocks), None when it cannot be read: what
    hipdyn's proofs of its own files compare (the result directory's manifest, the
    registry of files a user named)."""
    h = hashlib.sha256()
    try:
        with open(path, "rb") as fh:
            for block in iter(lambda: fh.read(1 << 20), b""):
                h.update(block)
    except OSError:
        return None
    return h.hexdigest()


#: the mark in every temporary's name (never in a name a user would choose by accident)
TEMPORARY_MARK = "hipdyn-tmp"


@contextlib.contextmanager
def atomic_target(path: str | os.PathLike, error: type[HipdynError] = ResultsError):
    """Yield a temporary path next to ``path``; on success fsync and rename it onto ``path``.

    Parameters
    ----------
    path : path-like
        Final file name.
    error : HipdynError subclass
        Raised (with the file name and the reason) when the folder is not writable.
    """
    target = Path(path)
    folder = target.parent if str(target.parent) else Path(".")
    try:
        fd, name = tempfile.mkstemp(dir=folder, prefix=f".{target.name}.",
                                    suffix=f".{TEMPORARY_MARK}{target.suffix}")
        os.close(fd)
    except OSError as exc:
        raise error(f"{target}: cannot write there ({exc.strerror or exc}); check that the "
                    "folder exists and is writable") from None
    tmp = Path(name)
    try:
        yield tmp
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, target)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        if exc.errno in (errno.ENOSPC, errno.EDQUOT):
            # the old file (if any) is untouched: the temporary took the blocks that ran out
            raise error(f"{target}: cannot write the file: the disk is full "
                        f"({exc.strerror or exc}); free disk space and run the command again "
                        "(a run continues from its last checkpoint with 'hipdyn run --resume "
                        "DIR')") from None
        raise error(f"{target}: cannot write the file ({exc.strerror or exc})") from None
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


#: names :func:`atomic_target` gives its temporaries (``.NAME.RANDOM.hipdyn-tmpSUFFIX``)
TEMPORARY_NAME = re.compile(r"^\..+\.[A-Za-z0-9_]+\.hipdyn-tmp(\.[^.]*)?$")


def remove_stale_temporaries(folder: str | os.PathLike) -> list[Path]:
    """Delete the temporaries a killed writer left in ``folder``; return them.

    Call only while no other writer uses the folder (hold its lock).
    """
    removed = []
    try:
        entries = list(Path(folder).iterdir())
    except OSError:
        return removed
    for entry in entries:
        if TEMPORARY_NAME.match(entry.name) and entry.is_file():
            try:
                entry.unlink()
                removed.append(entry)
            except OSError:
                pass
    return removed


def make_folder(folder: str | os.PathLike, error: type[HipdynError] = ResultsError,
                what: str = "folder") -> Path:
    """``mkdir -p`` with hipdyn's one-line error when it is impossible (a file in the way,
    no permission)."""
    folder = Path(folder)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        raise error(f"{folder}: cannot create the {what}: a file of that name (or of one of its "
                    "parents) is in the way; choose another path") from None
    except OSError as exc:
        raise error(f"{folder}: cannot create the {what} ({exc.strerror or exc}); choose a "
                    "writable path") from None
    return folder


def write_bytes_atomic(path: str | os.PathLike, data: bytes,
                       error: type[HipdynError] = ResultsError) -> Path:
    """Write ``data`` to ``path`` atomically; return the path."""
    if not str(path).strip():
        raise error("an empty file name was given; name the output file")
    make_folder(Path(path).parent, error)
    if Path(path).is_dir():
        raise error(f"{path}: is a folder; give a file name")
    with atomic_target(path, error) as tmp:
        tmp.write_bytes(data)
    return Path(path)


def write_text_atomic(path: str | os.PathLike, text: str,
                      error: type[HipdynError] = ResultsError) -> Path:
    """Write UTF-8 ``text`` (LF line ends) to ``path`` atomically; return the path."""
    return write_bytes_atomic(path, text.encode("utf-8"), error)


def replace_between_markers(path: str | os.PathLike, begin: str, end: str, text: str) -> Path:
    """Replace what lies between the ``begin`` and ``end`` markers of a text file by ``text``.

    The markers stay; the file is rewritten atomically.  A file without both
    markers stops the caller with one line saying where to add them (the
    validation scripts write their tables into README.md and docs this way).
    """
    path = Path(path)
    whole = path.read_text(encoding="utf-8")
    if begin not in whole or end not in whole:
        raise SystemExit(f"{path}: no {begin} … {end} markers; add them where the table goes")
    head, rest = whole.split(begin, 1)
    _, tail = rest.split(end, 1)
    return write_text_atomic(path, f"{head}{begin}\n{text}\n{end}{tail}")
