"""A result directory as one run writes it: every file name, its writer, and the rules.

Layout of ``DIR`` (one run of ``hipdyn run``; docs/architecture.md)::

    DIR/case.toml            fully resolved inputs (SI keys); `hipdyn run DIR/case.toml` reruns it
    DIR/gait.npz             the exact gait samples (float64) the run used
    DIR/gait.csv             the same as a hipdyn gait CSV when the gait came from files
    DIR/status.json          {"state": "running" | "complete" | "failed", "update", ...}
    DIR/summary.json         scalar results, units in the key names
    DIR/timeseries.parquet   one row per output time of the first and last measured cycles
    DIR/wear_history.csv     cumulative wear after each geometry update
    DIR/wear_<s>.npz|.vtp|.ply|.pvd   the wear fields of head and cup (wear runs)
    DIR/vtk/wear_<s>_uNNNN.vtp        the field after update NNNN (listed by the .pvd)
    DIR/checkpoint.npz       state to resume a wear run (removed when complete)
    DIR/.hipdyn-manifest.json  every file above that this run wrote, with its SHA-256
    DIR/.hipdyn.lock         held by the process writing DIR (its pid inside)

The rules:

* a user's files are never deleted or overwritten.  hipdyn deletes or replaces only a
  file it can *prove* it wrote: one listed in the directory's manifest whose content
  still hashes to what hipdyn recorded (a user who edits ``case.toml`` makes it theirs
  again).  A new run into a folder that holds, under a name the run would write, a file
  hipdyn cannot prove is refused with one line naming it, ``--force`` or not; the
  clean-up of temporaries removes only names with hipdyn's own mark
  (:data:`hipdyn.atomic.TEMPORARY_MARK`);
* every file is written atomically (:mod:`hipdyn.atomic`) and then entered in the
  manifest, so a killed run never leaves a truncated file;
* one writer at a time (:class:`DirectoryLock`);
* a folder holding a run is refused unless ``force``, which deletes that run's proven
  files first, so a directory never mixes two runs.
"""

from __future__ import annotations

import contextlib
import io
import json
import logging
import os
import stat
from pathlib import Path

import numpy as np

from hipdyn.atomic import (
    file_sha256,
    make_folder,
    remove_stale_temporaries,
    write_bytes_atomic,
    write_text_atomic,
)
from hipdyn.dirlock import DirectoryLock
from hipdyn.errors import HipdynError, ResultsError
from hipdyn.results import (
    CASE_FILE,
    CHECKPOINT_FILE,
    COLLECTION_MARKS,
    GAIT_CSV_FILE,
    GAIT_NPZ_FILE,
    HISTORY_FILE,
    MANIFEST_FILE,
    STATE_FAILED,
    STATUS_FILE,
    SUMMARY_FILE,
    TIMESERIES_FILE,
    VTK_DIR,
    jsonable,
    manifest_files,
    read_state,
)
from hipdyn.units import M_TO_UM

__all__ = ["Manifest", "ResultDir", "check_out_path", "write_json_atomic", "write_npz_atomic",
           "write_parquet_atomic"]

log = logging.getLogger("hipdyn")

#: files whose presence means the directory holds (or held) a run
_RUN_MARKERS = (CASE_FILE, STATUS_FILE, SUMMARY_FILE, CHECKPOINT_FILE, MANIFEST_FILE)
#: the names a run writes at the top of its directory (the wear fields' below)
_TOP_FILES = (CASE_FILE, GAIT_NPZ_FILE, GAIT_CSV_FILE, STATUS_FILE, SUMMARY_FILE,
              TIMESERIES_FILE, HISTORY_FILE, CHECKPOINT_FILE,
              *(f"wear_{s}.{ext}" for s in ("head", "cup") for ext in ("npz", "ply", "vtp", "pvd")))


# ---- plain atomic writers -----------------------------------------------------------

def write_json_atomic(path: str | Path, data: dict) -> Path:
    return write_text_atomic(path, json.dumps(jsonable(data), indent=2) + "\n")


def write_parquet_atomic(path: str | Path, frame) -> Path:
    buf = io.BytesIO()
    frame.to_parquet(buf, index=False)
    return write_bytes_atomic(path, buf.getvalue())


def write_npz_atomic(path: str | Path, *, compress: bool = True, **arrays) -> Path:
    buf = io.BytesIO()
    (np.savez_compressed if compress else np.savez)(buf, **arrays)
    return write_bytes_atomic(path, buf.getvalue())


def check_out_path(out: str | Path, option: str = "--out") -> Path:
    """The result directory ``out`` as a Path, refusing an empty name or a file."""
    if not str(out).strip():
        raise ResultsError(f"{option} '': empty directory name; name the result directory, "
                           "e.g. --out hipdyn-results")
    path = Path(out)
    if path.exists() and not path.is_dir():
        raise ResultsError(f"{option} {path}: a file of that name exists; a result directory "
                           "is a folder: choose another name")
    return path


# ---- what hipdyn wrote -------------------------------------------------------------------

#: the manifest's hash of a file (a module name of its own: the tests swap it)
_sha256 = file_sha256


def _identity(path: Path) -> tuple | None:
    """(device, inode, size, mtime ns, ctime ns) of a regular file (not a link), else None."""
    try:
        st = os.lstat(path)
    except OSError:
        return None
    if not stat.S_ISREG(st.st_mode):
        return None
    return (st.st_dev, st.st_ino, st.st_size, st.st_mtime_ns, st.st_ctime_ns)


class Manifest:
    """The files hipdyn wrote in one folder (``.hipdyn-manifest.json``), each with its SHA-256.

    A file is hipdyn's (:meth:`proves`) only while it is listed and its content is what
    hipdyn wrote; a damaged or missing manifest proves nothing, so nothing is deleted.
    """

    def __init__(self, folder: Path):
        self.folder = Path(folder)
        self.path = self.folder / MANIFEST_FILE
        self.files: dict[str, str] = {}
        #: rel -> (file identity, SHA-256) of the files this process has hashed
        self._hashed: dict[str, tuple[tuple, str]] = {}
        files = manifest_files(self.folder)
        if files is None:
            log.warning("%s: damaged (not the JSON object hipdyn writes); hipdyn will delete "
                        "none of the files it lists", self.path)
        self.files = files or {}

    def record(self, *paths: Path) -> None:
        """Enter files just written (paths inside the folder) and save the manifest."""
        for path in paths:
            before = _identity(path)
            digest = _sha256(path)
            if digest is not None:
                rel = path.relative_to(self.folder).as_posix()
                self.files[rel] = digest
                # remembered only when nothing touched the file while it was read
                if before is not None and _identity(path) == before:
                    self._hashed[rel] = (before, digest)
                else:
                    self._hashed.pop(rel, None)
        self._save()

    def forget(self, rel: str) -> None:
        self.files.pop(rel, None)
        self._hashed.pop(rel, None)

    def proves(self, rel: str, *, hashed: bool = False) -> bool:
        """True when ``folder/rel`` is a file hipdyn wrote and nobody changed since.

        Always read and hashed afresh, except with ``hashed=True``, which callers use only
        where the answer deletes and overwrites nothing (which earlier series files the
        ``.pvd`` index lists): there a file this process hashed is not read again while
        its identity (device, inode, size, modification and status-change times in ns)
        is the one it had while it was read.  On a file system with coarse or cached
        timestamps a same-size rewrite in place could keep that identity, so no deletion
        rests on it.  (The default run's series files were re-hashed at every update:
        0.3 s of its CPU.)
        """
        digest = self.files.get(rel)
        if digest is None:
            return False
        path = self.folder / rel
        identity = _identity(path)
        if identity is None:
            return False
        seen = self._hashed.get(rel)
        if hashed and seen is not None and seen[0] == identity:
            return seen[1] == digest
        current = _sha256(path)
        if current is not None and _identity(path) == identity:
            self._hashed[rel] = (identity, current)
        return current == digest

    def refuse_unproven(self, rels, where: str) -> None:
        """Refuse when a file of ``rels`` exists (or is a link) and is not provably hipdyn's.

        ``where``: what would write there, for the message ("this run would write its
        own").

        Raises
        ------
        ResultsError
            One line naming the file and what to do.
        """
        for rel in rels:
            path = self.folder / rel
            if (path.exists() or path.is_symlink()) and not self.proves(rel):
                raise ResultsError(
                    f"{path}: a file hipdyn did not write (or that was changed since) is "
                    f"where {where}; hipdyn never overwrites a user's file: move it away or "
                    "choose another --out")

    def delete_own(self, prefix: str = "") -> list[str]:
        """Delete every listed file (under ``prefix``) that hipdyn can prove; return the rest.

        Returns
        -------
        list of str
            Listed files that exist but changed since hipdyn wrote them (left in place).
        """
        kept = []
        for rel in sorted(self.files):
            if not rel.startswith(prefix):
                continue
            path = self.folder / rel
            if self.proves(rel):
                try:
                    path.unlink()
                except OSError as exc:
                    raise ResultsError(f"{path}: cannot remove the previous run's file "
                                       f"({exc.strerror or exc})") from None
                self.forget(rel)
            elif path.exists():
                kept.append(rel)
            else:
                self.forget(rel)
        self._save()
        return kept

    def _save(self) -> None:
        write_json_atomic(self.path, {"written_by": "hipdyn", "files": self.files})


def refuse_run_folder(folder: Path, what: str) -> None:
    """Refuse a folder that holds a hipdyn run (its case.toml or status.json) as the folder
    of ``what`` ("a study", "a validation"), which would then mix with the run."""
    for rel in (CASE_FILE, STATUS_FILE):
        if (Path(folder) / rel).exists():
            raise ResultsError(f"{folder}: holds a hipdyn run ({rel}), not {what}; choose "
                               "another --out")


def refuse_collection(path: Path, option: str = "--out") -> None:
    """Refuse a new run's folder inside a sweep's, a study's or validate's folder (a study's
    or validate's: hipdyn's manifest and its table; a sweep's: its sweep.toml and cases
    folder, while it runs too): its runs are that command's own, and
    one run more would sit beside them unlisted.  The commands place their own runs there
    without this check.

    Raises
    ------
    ResultsError
        One line naming both folders.
    """
    for folder in Path(path).resolve().parents:
        kind = None
        if (folder / MANIFEST_FILE).is_file():
            kind = next((what for name, what in COLLECTION_MARKS.items()
                         if (folder / name).is_file()), None)
        if kind is None and (folder / "sweep.toml").is_file() and (folder / "cases").is_dir():
            # a sweep keeps no manifest at its root: its spec and its cases' folder mark it,
            # from its start (its table comes at the end)
            kind = "a sweep's"
        if kind is not None:
            raise ResultsError(f"{option} {path}: inside {kind} folder ({folder}), whose runs "
                               f"are its own; choose an {option} outside it")


def refuse_nesting(path: Path, option: str = "--out") -> None:
    """Refuse a folder inside another run's result directory (one whose status.json holds a
    run's state): that directory would then hold two runs.  An activity protocol's folder,
    whose status says ``protocol``, holds its activities' runs and may.

    Raises
    ------
    ResultsError
        One line naming both folders.
    """
    for folder in Path(path).resolve().parents:
        if not (folder / STATUS_FILE).is_file():
            continue
        try:
            state = read_state(folder)
        except ResultsError:
            continue
        if state.get("state") != "unknown" and not state.get("protocol"):
            raise ResultsError(f"{option} {path}: inside the result directory of another run "
                               f"({folder}); a result directory holds one run: choose an "
                               f"{option} outside it")


# ---- the directory of one run ---------------------------------------------------------------

class ResultDir:
    """The result directory of one run: its files, their writers, and who may delete them.

    Parameters
    ----------
    path : path-like
        The folder (created by :meth:`open_new` / checked by :meth:`open_resume`).
    """

    def __init__(self, path: str | Path, option: str = "--out"):
        self.path = check_out_path(path, option)
        self._lock: DirectoryLock | None = None
        self.manifest: Manifest | None = None

    # -- opening ------------------------------------------------------------------------

    def open_new(self, *, force: bool = False) -> ResultDir:
        """Create and lock the folder for a new run.

        Refuses a folder holding a run unless ``force`` (which deletes that run's proven
        files), and always refuses one holding a file the run would overwrite that hipdyn
        cannot prove it wrote.

        Raises
        ------
        ResultsError
            One line naming the folder or file and what to do.
        """
        refuse_nesting(self.path)
        make_folder(self.path, ResultsError, "result directory")
        self._acquire()
        try:
            self.manifest = Manifest(self.path)
            if self.holds_run():
                if not force:
                    raise ResultsError(
                        f"{self.path}: already holds a hipdyn run (state: "
                        f"{self.state_word()}); choose another --out, continue it with "
                        "'hipdyn run --resume DIR', or add --force to replace it")
                # a file the new run would write that hipdyn cannot prove refuses the run
                # before anything is deleted: a refused --force leaves the old run whole
                self._refuse_foreign()
                self.manifest.delete_own()
                self._remove_empty_vtk()
            self._refuse_foreign()
            self._remove_temporaries()
        except BaseException:
            self.release()
            raise
        return self

    def open_resume(self) -> ResultDir:
        """Lock an existing run's folder to continue it."""
        if not self.path.is_dir():
            raise ResultsError(f"{self.path}: no such result directory to resume")
        self._acquire()
        try:
            self.manifest = Manifest(self.path)
            # what a resume reads (and checks: its own messages say what is wrong with a
            # damaged one) may be replaced; every other file a run writes must be ours
            self._refuse_foreign(skip=(CASE_FILE, GAIT_NPZ_FILE, GAIT_CSV_FILE,
                                       CHECKPOINT_FILE, STATUS_FILE))
            self._remove_temporaries()
        except BaseException:
            self.release()
            raise
        return self

    def release(self) -> None:
        if self._lock is not None:
            self._lock.release()
            self._lock = None

    def _acquire(self) -> None:
        self._lock = DirectoryLock(self.path).acquire()

    def holds_run(self) -> bool:
        """True when the folder holds (part of) a hipdyn run: its manifest lists a file
        that is there, or an older hipdyn's status.json is."""
        if self.manifest is not None and any((self.path / rel).exists()
                                             for rel in self.manifest.files):
            return True
        status = self.path / STATUS_FILE
        if not status.is_file():
            return False
        try:
            return read_state(self.path).get("state") != "unknown"
        except ResultsError:
            return False  # not hipdyn's status file: _refuse_foreign names it

    def _refuse_foreign(self, skip: tuple[str, ...] = ()) -> None:
        """Refuse when a file the run will write exists and is not provably hipdyn's."""
        names = [n for n in _TOP_FILES if n not in skip]
        vtk = self.path / VTK_DIR
        if vtk.is_dir():
            names += [f"{VTK_DIR}/{p.name}" for p in sorted(vtk.glob("wear_*_u*.vtp"))]
        self.manifest.refuse_unproven(names, "this run would write its own")
        if vtk.exists() and not vtk.is_dir():
            raise ResultsError(f"{vtk}: a file where the run writes its folder of ParaView "
                               "snapshots; move it away or choose another --out")

    def _remove_temporaries(self) -> None:
        # only names with hipdyn's mark: a user's own "*.tmp" files stay
        remove_stale_temporaries(self.path)
        if (self.path / VTK_DIR).is_dir():
            remove_stale_temporaries(self.path / VTK_DIR)

    def _remove_empty_vtk(self) -> None:
        with contextlib.suppress(OSError):
            (self.path / VTK_DIR).rmdir()  # only if nothing else is in it

    def clean_snapshots(self, after_update: int = 0) -> None:
        """Delete hipdyn's own per-update snapshots of updates after ``after_update``
        (a resumed run writes them again); any other file in ``vtk/`` stays."""
        for rel in list(self.manifest.files):
            if not rel.startswith(f"{VTK_DIR}/"):
                continue
            try:
                update = int(Path(rel).stem.rsplit("_u", 1)[1])
            except (IndexError, ValueError):
                continue
            if update > after_update and self.manifest.proves(rel):
                (self.path / rel).unlink()
                self.manifest.forget(rel)
        self.manifest.record()

    # -- writing ------------------------------------------------------------------------

    def _written(self, path: Path) -> Path:
        if self.manifest is None:
            self.manifest = Manifest(self.path)
        self.manifest.record(path)
        return path

    def write_text(self, name: str, /, text: str) -> Path:
        return self._written(write_text_atomic(self.path / name, text))

    def write_json(self, name: str, /, data: dict) -> Path:
        return self._written(write_json_atomic(self.path / name, data))

    def write_parquet(self, name: str, /, frame) -> Path:
        return self._written(write_parquet_atomic(self.path / name, frame))

    def write_npz(self, name: str, /, *, compress: bool = True, **arrays) -> Path:
        return self._written(write_npz_atomic(self.path / name, compress=compress, **arrays))

    def set_state(self, state: str, **info) -> None:
        """Mark the run's state (``running``, ``complete`` or ``failed``) in status.json."""
        self.write_json(STATUS_FILE, {"state": state, "pid": os.getpid(), **info})

    def state_word(self) -> str:
        """The state word of status.json; "damaged" or "unknown" instead of raising."""
        try:
            return str(read_state(self.path).get("state"))
        except ResultsError:
            return "damaged status.json"

    def mark_failed(self, error: str, **info) -> None:
        """Record a failure; on a full disk overwrite status.json in place rather than lose it.

        An atomic rewrite needs free blocks for its temporary; the status file itself is
        small and already allocated, so a shorter text written over it still fits.
        """
        try:
            self.set_state(STATE_FAILED, error=error, **info)
            return
        except HipdynError as exc:
            log.warning("%s: could not record the failure atomically (%s)", self.path, exc)
        text = json.dumps({"state": STATE_FAILED, "error": error[:120]}).encode()
        try:
            with open(self.path / STATUS_FILE, "r+b") as fh:
                fh.write(text)
                fh.truncate(len(text))
        except OSError as exc:
            log.warning("%s: could not record the failure (%s)", self.path, exc)
        else:
            self.manifest.forget(STATUS_FILE)  # its digest is gone; a user cannot tell

    def remove_checkpoint(self) -> None:
        if self.manifest.proves(CHECKPOINT_FILE):
            (self.path / CHECKPOINT_FILE).unlink()
            self.manifest.forget(CHECKPOINT_FILE)
            self.manifest.record()

    def write_wear_field(self, surf, mc: float, *, update: int | None = None) -> None:
        """Write one surface's wear field: ``.npz``, ``.ply``, ``.vtp`` and the ``.pvd`` entry.

        Parameters
        ----------
        surf : WornSurface
            Its ``depth_m`` is the accumulated depth after ``mc`` Mc.
        mc : float
            Millions of cycles predicted so far (> 0).
        update : int, optional
            Geometry update number (1-based): write ``vtk/wear_<name>_u<update>.vtp``
            and add it to ``wear_<name>.pvd``.  None: the final field only.
        """
        from hipdyn.mesh import write_ply
        from hipdyn.vtkxml import write_pvd, write_vtp

        out = self.path
        verts = surf.unworn_vertices_m()
        rate = surf.depth_m / mc
        arrays = {"wear_depth_um": surf.depth_m * M_TO_UM, "wear_rate_um_per_Mc": rate * M_TO_UM,
                  "node_area_mm2": surf.areas_m2 * 1e6}
        if np.any(surf.creep_depth_m):   # a creeping liner: its creep beside its wear
            arrays["creep_depth_um"] = surf.creep_depth_m * M_TO_UM
        if update is not None:
            rel = f"{VTK_DIR}/wear_{surf.name}_u{update:04d}.vtp"
            write_vtp(out / rel, verts * 1e3, surf.faces, arrays, single=True)
            pvd = out / f"wear_{surf.name}.pvd"
            entries = [(t, f) for t, f in _pvd_entries(pvd)
                       if f != rel and self.manifest.proves(f, hashed=True)]
            write_pvd(pvd, [*entries, (mc, rel)])
            self.manifest.record(out / rel, pvd)
            return
        self.write_npz(f"wear_{surf.name}.npz", directions=surf.directions,
                       vertices_m=verts, faces=surf.faces, areas_m2=surf.areas_m2,
                       depth_m=surf.depth_m, rate_m_per_Mc=rate,
                       creep_depth_m=surf.creep_depth_m,
                       radius_m=np.array(surf.radius_m), frame=np.array(surf.frame),
                       stripe_moments=surf.stripe_moments,
                       stripe_frame=(np.zeros((3, 3)) if surf.stripe_frame is None
                                     else surf.stripe_frame))
        ply = write_ply(out / f"wear_{surf.name}.ply", verts * 1e3, surf.faces,
                        {k: v for k, v in arrays.items() if k != "node_area_mm2"})
        vtp = write_vtp(out / f"wear_{surf.name}.vtp", verts * 1e3, surf.faces, arrays)
        self.manifest.record(Path(ply or out / f"wear_{surf.name}.ply"), Path(vtp))

    def write_wear_results(self, surfaces, mc: float, update: int, history: list) -> None:
        """A finished wear run's fields (the .pvd's last step and the final files) and
        wear_history.csv."""
        import pandas as pd

        for surf in surfaces:
            self.write_wear_field(surf, mc, update=update)
            self.write_wear_field(surf, mc)
        self.write_text(HISTORY_FILE, pd.DataFrame(history).to_csv(index=False))

    # -- the gait and the checkpoint -------------------------------------------------------

    def write_inputs(self, case, gait) -> None:
        """A new run's inputs: case.toml, gait.npz, and gait.csv when case.toml names it."""
        self.write_text(CASE_FILE, case.to_toml())
        self.save_gait(gait)
        if case.gait.file == GAIT_CSV_FILE:
            self.write_gait_csv(gait)

    def save_gait(self, gait) -> None:
        """The exact gait samples of a run (float64), so a resumed run uses the same cycle."""
        self.write_npz(GAIT_NPZ_FILE, **gait_arrays(gait))

    def write_gait_csv(self, gait) -> None:
        """gait.csv: the gait exactly (floats round-trip), for DIR/case.toml's gait.file."""
        from hipdyn.gait.csv_writer import gait_csv_text

        self.write_text(GAIT_CSV_FILE, gait_csv_text(
            gait, angle_unit="rad", exact=True, comment="saved with a hipdyn run",
            where=str(self.path / GAIT_CSV_FILE)))

    def write_checkpoint(self, arrays: dict) -> None:
        # written after every update and removed at the end: zlib would cost more time
        # (≈0.2 s for a default run's few MB) than the disk it saves is worth
        self.write_npz(CHECKPOINT_FILE, compress=False, **arrays)


def gait_arrays(gait) -> dict[str, np.ndarray]:
    """A gait's samples and metadata as the arrays of ``gait.npz``."""
    return dict(time_s=gait.time_s, angles_rad=gait.angles_rad, force_N=gait.force_N,
                period_s=np.array(gait.period_s), force_frame=np.array(gait.force_frame),
                name=np.array(gait.name), source=np.array(gait.source),
                body_mass_kg=np.array(np.nan if gait.body_mass_kg is None
                                      else gait.body_mass_kg),
                grid_points=np.array(gait.grid_points))


def _pvd_entries(path: Path) -> list[tuple[float, str]]:
    from xml.etree.ElementTree import ParseError

    from hipdyn.vtkxml import read_pvd

    if not path.is_file():
        return []
    try:
        return read_pvd(path)
    except (OSError, ParseError, TypeError, ValueError):
        return []  # rebuilt from the updates that follow
