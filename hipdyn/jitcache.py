"""numba's on-disk cache, keyed to the source of everything a kernel inlines.

Why
---
numba's ``cache=True`` keys a cached kernel to the modification stamp of the
file that defines it, and to nothing else.  A kernel in ``dynamics/reduced.py``
that calls ``normal_force`` from ``contact/law_kernels.py`` has the law compiled into
it: with numba's own keying, editing only ``law_kernels.py`` (or pulling an update
that changes only that file) would leave the cached ``reduced.py`` kernel
computing the old force.  Module-level constants (the friction codes of
``contact/law_codes.py``, the column numbers of ``layout.py``) are frozen into
kernels the same way.

How
---
Before any kernel is compiled, :func:`activate` points numba's cache at a
folder named by a hash of

* the source of every hipdyn module that imports numba (the kernel modules),
* the source of every hipdyn module those import at module level, transitively
  (the laws, layouts and constants a kernel inlines or freezes; an import inside
  a function body cannot reach a kernel),
* the hipdyn, numba and Python versions,

so any edit to any of those files selects a fresh, empty folder: every kernel
recompiles once and is cached again.  Folders not used for
:data:`MAX_AGE_DAYS` days are removed (a bounded number of recent keys is
kept, so switching between branches or worktrees does not recompile each
time).

The folder lives under ``$HIPDYN_CACHE_DIR`` if set, else
``$XDG_CACHE_HOME/hipdyn`` (``~/.cache/hipdyn``), as ``numba-<hash>``.
hipdyn owns ``NUMBA_CACHE_DIR`` for the process: it is set (in the
environment, so numba reads it at import and keeps it when it reloads its
configuration, and in ``numba.config`` when numba is already imported).
:func:`activate` runs from ``hipdyn/__init__.py``, which Python executes before
any submodule, so the order of imports does not matter.
"""

from __future__ import annotations

import hashlib
import os
import re
import shutil
import sys
import time
from importlib import metadata
from pathlib import Path

#: cache folders unused for this long are removed
MAX_AGE_DAYS = 14
#: at most this many key folders are kept (the most recently used)
MAX_FOLDERS = 12
#: a folder used within this many seconds is never removed (another process may be in it)
IN_USE_S = 3600.0

PACKAGE_DIR = Path(__file__).resolve().parent
_PREFIX = "numba-"
_NUMBA_IMPORT = re.compile(r"^\s*(import numba\b|from numba[\s.])", re.MULTILINE)
# module-level imports only: a kernel can reach only what its module's globals hold, and an
# import inside a Python function body never becomes one of those globals
_HIPDYN_FROM = re.compile(r"^from (hipdyn(?:\.\w+)*) import ([^\n(]+|\([^)]*\))", re.MULTILINE)
_HIPDYN_IMPORT = re.compile(r"^import (hipdyn(?:\.\w+)+)", re.MULTILINE)

_state: dict = {}


def _module_file(name: str, root: Path) -> Path | None:
    """Source file of the dotted module ``name`` inside the package at ``root``."""
    parts = name.split(".")[1:]
    base = root.joinpath(*parts)
    for cand in (base.with_suffix(".py"), base / "__init__.py"):
        if cand.is_file():
            return cand
    return None


def _imports(text: str, root: Path) -> set[Path]:
    """hipdyn source files imported at module level by a module's text."""
    out = set()
    for mod, names in _HIPDYN_FROM.findall(text):
        f = _module_file(mod, root)
        if f is not None:
            out.add(f)
        # ``from hipdyn.wear import archard`` imports a submodule
        for n in re.split(r"[\s,()]+", names):
            n = n.split(" as ")[0].strip()
            if n.isidentifier():
                sub = _module_file(f"{mod}.{n}", root)
                if sub is not None:
                    out.add(sub)
    for mod in _HIPDYN_IMPORT.findall(text):
        f = _module_file(mod, root)
        if f is not None:
            out.add(f)
    return out


def kernel_sources(root: Path = PACKAGE_DIR) -> list[Path]:
    """The kernel modules and everything they import from hipdyn, sorted.

    Parameters
    ----------
    root : Path
        The ``hipdyn`` package directory.
    """
    texts = {p: p.read_text(encoding="utf-8") for p in sorted(root.rglob("*.py"))}
    todo = [p for p, t in texts.items() if _NUMBA_IMPORT.search(t)]
    seen: set[Path] = set()
    while todo:
        p = todo.pop()
        if p in seen:
            continue
        seen.add(p)
        todo.extend(_imports(texts.get(p) or p.read_text(encoding="utf-8"), root) - seen)
    return sorted(seen)


def _version(dist: str) -> str:
    try:
        return metadata.version(dist)
    except metadata.PackageNotFoundError:
        return "unknown"


def cache_key(root: Path = PACKAGE_DIR) -> str:
    """Hex digest (16 characters) of the kernel sources and the tool versions."""
    h = hashlib.sha256()
    init = (root / "__init__.py").read_text(encoding="utf-8")
    ver = re.search(r"__version__\s*=\s*['\"]([^'\"]+)", init)
    # rocket-fft's FFT calls are compiled into the half-space kernel by symbol name
    for part in ("hipdyn", ver.group(1) if ver else "?", "numba", _version("numba"),
                 "rocket-fft", _version("rocket-fft"), "python", sys.version.split()[0]):
        h.update(part.encode() + b"\0")
    for path in kernel_sources(root):
        h.update(path.relative_to(root).as_posix().encode() + b"\0")
        h.update(path.read_bytes() + b"\0")
    return h.hexdigest()[:16]


def cache_root() -> Path:
    """``$HIPDYN_CACHE_DIR``, else ``$XDG_CACHE_HOME/hipdyn``, else ``~/.cache/hipdyn``."""
    env = os.environ.get("HIPDYN_CACHE_DIR")
    if env:
        return Path(env).expanduser()
    xdg = os.environ.get("XDG_CACHE_HOME")
    return (Path(xdg).expanduser() if xdg else Path.home() / ".cache") / "hipdyn"


def prune(root: Path, keep: Path, now: float | None = None) -> list[Path]:
    """Remove key folders other than ``keep`` that are old or beyond the newest ones.

    A folder used within :data:`IN_USE_S` seconds is always kept.  Returns the
    removed folders.
    """
    now = time.time() if now is None else now
    try:
        folders = [p for p in root.iterdir() if p.is_dir() and p.name.startswith(_PREFIX)
                   and p != keep]
    except OSError:
        return []
    folders.sort(key=lambda p: p.stat().st_mtime, reverse=True)
    removed = []
    for rank, p in enumerate(folders, start=1):
        age = now - p.stat().st_mtime
        if age < IN_USE_S:
            continue
        if age > MAX_AGE_DAYS * 86400 or rank >= MAX_FOLDERS:
            shutil.rmtree(p, ignore_errors=True)
            removed.append(p)
    return removed


def activate() -> Path:
    """Point numba's cache at the folder of the current kernel sources; return it.

    Idempotent.  Falls back to a folder in the system temporary directory when
    the cache root cannot be written.
    """
    if "dir" in _state:
        return _state["dir"]
    key = cache_key()
    try:
        root = cache_root()
        folder = root / f"{_PREFIX}{key}"
        folder.mkdir(parents=True, exist_ok=True)
        os.utime(folder)                    # mark as used, for pruning
    except (OSError, RuntimeError):         # unwritable, or no home directory at all
        import tempfile

        root = Path(tempfile.gettempdir()) / f"hipdyn-cache-{os.getuid()}"
        folder = root / f"{_PREFIX}{key}"
        folder.mkdir(parents=True, exist_ok=True)
    prune(root, folder)
    os.environ["NUMBA_CACHE_DIR"] = str(folder)
    numba = sys.modules.get("numba")
    if numba is not None:
        numba.config.CACHE_DIR = str(folder)
    _state["dir"] = folder
    return folder
