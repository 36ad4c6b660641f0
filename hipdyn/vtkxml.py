"""Wear fields for ParaView: VTK XML PolyData (``.vtp``) and a ``.pvd`` time collection.

ParaView's PLY reader keeps only the geometry, so the wear arrays of the
``.ply`` files are invisible there.  The ``.vtp`` files written here carry
them as point data (``wear_depth_um``, ``wear_rate_um_per_Mc``,
``node_area_mm2``), and a ``.pvd`` collection lists one ``.vtp`` per geometry
update with the predicted millions of cycles as its time value, so ParaView
plays the running-in as an animation.

The ``.vtp`` files are written by VTK's own ``vtkXMLPolyDataWriter`` (binary,
base64-free "appended" layout), to a temporary file that is then renamed, like every
hipdyn result file.  The final fields are in double precision, zlib-compressed at
level 1; the per-update series in single precision, LZ4-compressed (VTK ≥ 8.1,
ParaView ≥ 5.5 read it): on the level-6 cup a frame takes 2.9 ms of CPU instead of
15 ms with zlib, for twice the bytes (0.87 MB against 0.44 MB).  The ``.pvd`` is a tiny XML index
ParaView defines and VTK has no writer for; it is built with
:mod:`xml.etree.ElementTree`.
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from hipdyn.atomic import atomic_target, make_folder, write_bytes_atomic
from hipdyn.errors import HipdynError, ResultsError


def _polydata(points: np.ndarray, faces: np.ndarray, point_arrays: dict[str, np.ndarray],
              dtype=np.float64):
    from vtkmodules.util.numpy_support import numpy_to_vtk, numpy_to_vtkIdTypeArray
    from vtkmodules.vtkCommonCore import vtkPoints
    from vtkmodules.vtkCommonDataModel import vtkCellArray, vtkPolyData

    points = np.ascontiguousarray(points, dtype=dtype)
    faces = np.asarray(faces, dtype=np.int64)
    n = len(points)
    if points.ndim != 2 or points.shape[1] != 3:
        raise ValueError(f"points must have shape (n, 3), got {points.shape}")
    if faces.ndim != 2 or faces.shape[1] != 3 or (faces.size and faces.max() >= n):
        raise ValueError(f"faces must have shape (m, 3) with indices below {n}")
    poly = vtkPolyData()
    vpts = vtkPoints()
    vpts.SetData(numpy_to_vtk(points, deep=True))
    poly.SetPoints(vpts)
    offsets = np.arange(0, 3 * len(faces) + 1, 3, dtype=np.int64)
    cells = vtkCellArray()
    cells.SetData(numpy_to_vtkIdTypeArray(offsets, deep=True),
                  numpy_to_vtkIdTypeArray(np.ascontiguousarray(faces.ravel()), deep=True))
    poly.SetPolys(cells)
    for name, values in point_arrays.items():
        values = np.ascontiguousarray(values, dtype=dtype)
        if values.shape != (n,):
            raise ValueError(f"point array {name} must have shape ({n},), got {values.shape}")
        arr = numpy_to_vtk(values, deep=True)
        arr.SetName(name)
        poly.GetPointData().AddArray(arr)
    return poly


def write_vtp(path: str | os.PathLike, points: np.ndarray, faces: np.ndarray,
              point_arrays: dict[str, np.ndarray],
              error: type[HipdynError] = ResultsError, single: bool = False) -> Path:
    """Write a triangle surface with per-point arrays as VTK XML PolyData, atomically.

    Parameters
    ----------
    path : path-like
        Target ``.vtp`` file.
    points : numpy.ndarray, shape (n, 3)
        Vertex coordinates (hipdyn writes millimetres, ParaView's usual unit for implants).
    faces : numpy.ndarray, shape (m, 3), int
        Triangles as vertex indices.
    point_arrays : dict of str -> numpy.ndarray, shape (n,)
        Point data, units in the names.
    single : bool
        Points and arrays in single precision, 32-bit triangle indices and LZ4
        compression (the per-update series: ~7 significant digits, 1.4 nm on a 14 mm
        cup, for a fifth of the writer's time; the final fields stay double, zlib).

    Returns
    -------
    Path
    """
    from vtkmodules.vtkCommonCore import vtkObject
    from vtkmodules.vtkCommonMisc import vtkErrorCode
    from vtkmodules.vtkIOXML import vtkXMLPolyDataWriter

    poly = _polydata(points, faces, point_arrays, np.float32 if single else np.float64)
    path = Path(path)
    make_folder(path.parent, error)
    with atomic_target(path, error) as tmp:
        writer = vtkXMLPolyDataWriter()
        writer.SetFileName(str(tmp))
        writer.SetInputData(poly)
        writer.SetDataModeToAppended()
        writer.EncodeAppendedDataOff()
        if single:
            # the series: a run writes one frame per surface and update, so the writer's
            # time counts (LZ4 a fifth of zlib's, benchmarks/bench_run_profile.py)
            writer.SetCompressorTypeToLZ4()
            writer.SetIdTypeToInt32()
        else:
            writer.SetCompressorTypeToZLib()
            # level 1: half the time of the default level for 4 % more bytes (level 6)
            writer.SetCompressionLevel(1)
        # VTK prints its own multi-line C++ report of a failed write; hipdyn says it in one
        # line instead, with the file and the reason
        shown = vtkObject.GetGlobalWarningDisplay()
        vtkObject.GlobalWarningDisplayOff()
        try:
            ok = writer.Write() == 1
        finally:
            vtkObject.SetGlobalWarningDisplay(shown)
        if not ok:
            code = writer.GetErrorCode()
            full = code == vtkErrorCode.OutOfDiskSpaceError or _disk_full(path.parent)
            reason = ("the disk is full" if full else
                      vtkErrorCode.GetStringFromErrorCode(code) or "VTK's writer failed")
            raise error(f"{path}: cannot write the ParaView file ({reason}); free disk space "
                        "or choose another --out, then resume with 'hipdyn run --resume DIR'")
    return path


def _disk_full(folder: Path, margin_bytes: int = 1 << 20) -> bool:
    """True when less than ``margin_bytes`` are free where ``folder`` lives."""
    import shutil

    try:
        return shutil.disk_usage(folder).free < margin_bytes
    except OSError:
        return False


def write_pvd(path: str | os.PathLike, entries: list[tuple[float, str]],
              error: type[HipdynError] = ResultsError) -> Path:
    """Write a ParaView collection: one ``(time, relative file)`` entry per step.

    Parameters
    ----------
    path : path-like
        Target ``.pvd`` file.
    entries : list of (float, str)
        Time value (hipdyn: Mc predicted) and the ``.vtp`` file relative to
        the ``.pvd``'s folder, in time order.
    """
    root = ET.Element("VTKFile", type="Collection", version="0.1", byte_order="LittleEndian")
    coll = ET.SubElement(root, "Collection")
    for time, file in entries:
        ET.SubElement(coll, "DataSet", timestep=repr(float(time)), group="", part="0",
                      file=str(file))
    ET.indent(root)
    data = b'<?xml version="1.0"?>\n' + ET.tostring(root, encoding="utf-8") + b"\n"
    return write_bytes_atomic(path, data, error)


def read_pvd(path: str | os.PathLike) -> list[tuple[float, str]]:
    """The ``(time, file)`` entries of a ``.pvd`` written by :func:`write_pvd`."""
    tree = ET.parse(path)
    return [(float(d.get("timestep")), d.get("file")) for d in tree.iter("DataSet")]


def read_vtp(path: str | os.PathLike) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray]]:
    """Read a ``.vtp`` back with VTK's reader: points, triangles and point arrays."""
    from vtkmodules.util.numpy_support import vtk_to_numpy
    from vtkmodules.vtkIOXML import vtkXMLPolyDataReader

    reader = vtkXMLPolyDataReader()
    reader.SetFileName(str(path))
    reader.Update()
    poly = reader.GetOutput()
    if poly is None or poly.GetNumberOfPoints() == 0:
        raise ResultsError(f"{path}: VTK read no points")
    points = vtk_to_numpy(poly.GetPoints().GetData())
    conn = vtk_to_numpy(poly.GetPolys().GetConnectivityArray())
    pd = poly.GetPointData()
    arrays = {pd.GetArrayName(k): vtk_to_numpy(pd.GetArray(k))
              for k in range(pd.GetNumberOfArrays())}
    return points, conn.reshape(-1, 3), arrays
