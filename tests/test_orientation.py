"""Cup orientation: Murray's conventions, the cup axis, and bad input."""

from __future__ import annotations

import itertools
import subprocess
import sys

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from hipdyn.errors import CaseError
from hipdyn.mesh import cup_axis
from hipdyn.orientation import (
    CONVENTIONS,
    angles_from_axis,
    convert,
    cup_pole_axis,
    describe,
    geometry_pole_axis,
    murray_from_radiographic,
    opening_axis,
)
from hipdyn.params import Case, case_from_dict

X, Y, Z = np.eye(3)
GRID = list(itertools.product([5.0, 20.0, 37.5, 45.0, 60.0, 85.0], [-20.0, 0.0, 10.0, 15.0, 40.0]))


def _angle_deg(u, v):
    u, v = np.asarray(u, float), np.asarray(v, float)
    return np.degrees(np.arccos(np.clip(u @ v / np.linalg.norm(u) / np.linalg.norm(v), -1, 1)))


def _plane_angle_deg(u, normal):
    """Angle between a vector and a plane (given by its normal)."""
    return 90.0 - _angle_deg(u, normal)


def _project(u, normal):
    return u - (u @ normal) * normal


def _radiographic_by_construction(ri, ra):
    """Build the opening axis with rotations, without Murray's component formulas.

    Start from the inferior axis, swing it laterally by RI within the coronal plane
    (about the anterior axis), then tilt it out of the coronal plane anteriorly by RA
    (about the in-plane axis perpendicular to it).
    """
    in_plane = Rotation.from_rotvec(-np.radians(ri) * X).apply(-Y)
    tilt_axis = np.cross(in_plane, X)
    tilt_axis /= np.linalg.norm(tilt_axis)
    return Rotation.from_rotvec(np.radians(ra) * tilt_axis).apply(in_plane)


def test_murray_worked_example():
    """RI/RA 45°/15° → OI/OA 43.1°/20.8°, AI/AA 46.9°/20.8° (Murray 1993)."""
    oi, oa = convert(45, 15, "radiographic", "operative")
    ai, aa = convert(45, 15, "radiographic", "anatomical")
    assert (round(oi, 1), round(oa, 1)) == (43.1, 20.8)
    assert (round(ai, 1), round(aa, 1)) == (46.9, 20.8)


def test_old_reading_was_anatomical():
    """The former cup_axis used 45°/15° as anatomical angles: radiographically 44.0°/10.5°."""
    ri, ra = convert(45, 15, "anatomical", "radiographic")
    assert (round(ri, 1), round(ra, 1)) == (44.0, 10.5)


@pytest.mark.parametrize(("ri", "ra"), GRID)
def test_conversions_equal_murrays_formulas(ri, ra):
    ref = murray_from_radiographic(ri, ra)
    oi, oa = convert(ri, ra, "radiographic", "operative")
    ai, aa = convert(ri, ra, "radiographic", "anatomical")
    assert oi == pytest.approx(ref["operative_inclination_deg"], abs=1e-9)
    assert oa == pytest.approx(ref["operative_anteversion_deg"], abs=1e-9)
    assert ai == pytest.approx(ref["anatomical_inclination_deg"], abs=1e-9)
    assert aa == pytest.approx(ref["anatomical_anteversion_deg"], abs=1e-9)


@pytest.mark.parametrize(("ri", "ra"), GRID)
def test_axis_measured_geometrically(ri, ra):
    """Project the axis on the anatomical planes and measure each convention's angles."""
    a = opening_axis(ri, ra, "radiographic")
    assert np.allclose(a, _radiographic_by_construction(ri, ra), atol=1e-12)
    assert np.linalg.norm(a) == pytest.approx(1.0, abs=1e-14)
    # radiographic: coronal projection against the longitudinal axis; angle to the coronal plane
    assert _angle_deg(_project(a, X), -Y) == pytest.approx(ri, abs=1e-9)
    assert _plane_angle_deg(a, X) == pytest.approx(ra, abs=1e-9)
    # operative: angle to the sagittal plane; sagittal projection against the longitudinal axis
    oi, oa = convert(ri, ra, "radiographic", "operative")
    assert _plane_angle_deg(a, Z) == pytest.approx(oi, abs=1e-9)
    assert _angle_deg(_project(a, Z), -Y) * np.sign(a[0]) == pytest.approx(oa, abs=1e-9)
    # anatomical: angle to the longitudinal axis; transverse projection against lateral
    ai, aa = convert(ri, ra, "radiographic", "anatomical")
    assert _angle_deg(a, -Y) == pytest.approx(ai, abs=1e-9)
    assert _angle_deg(_project(a, Y), Z) * np.sign(a[0]) == pytest.approx(aa, abs=1e-9)
    # a right cup opens laterally and inferiorly, anteriorly when anteverted
    assert a[2] > 0 and a[1] < 0 and np.sign(a[0]) == np.sign(ra)


@pytest.mark.parametrize(("source", "target"), itertools.permutations(CONVENTIONS, 2))
@pytest.mark.parametrize(("inc", "av"), GRID)
def test_round_trips(source, target, inc, av):
    there = convert(inc, av, source, target)
    back = convert(*there, target, source)
    assert back == pytest.approx((inc, av), abs=1e-9)
    assert np.allclose(opening_axis(*there, target), opening_axis(inc, av, source), atol=1e-12)


@pytest.mark.parametrize("inc", [0.0, 30.0, 45.0, 90.0])
def test_conventions_coincide_without_anteversion(inc):
    for conv in CONVENTIONS:
        assert angles_from_axis(opening_axis(inc, 0.0, "radiographic"), conv) == pytest.approx(
            (inc, 0.0), abs=1e-9)


def test_pole_axis_and_mesh_cup_axis():
    a = opening_axis(45, 15)
    assert np.allclose(cup_pole_axis(45, 15), -a, rtol=0, atol=1e-12)
    assert np.allclose(cup_axis(45, 15), -a, rtol=0, atol=1e-12), \
        "mesh.cup_axis reads radiographic angles"
    assert np.allclose(cup_axis(45, 15, "anatomical"),
                       -np.array([np.sin(np.radians(45)) * np.sin(np.radians(15)),
                                  -np.cos(np.radians(45)),
                                  np.sin(np.radians(45)) * np.cos(np.radians(15))]),
                       rtol=0, atol=1e-12)
    case = Case().replace(geometry={"cup_angle_convention": "operative"})
    assert np.allclose(geometry_pole_axis(case.geometry), cup_pole_axis(45, 15, "operative"),
                       rtol=0, atol=1e-12)
    assert "operative 43.1°/20.8°" in describe(45, 15)


def test_default_convention_is_radiographic():
    assert Case().geometry.cup_angle_convention == "radiographic"
    text = Case().to_toml()
    assert 'cup_angle_convention = "radiographic"' in text


@pytest.mark.parametrize(("geometry", "needle"), [
    ({"cup_angle_convention": "radiological"}, "geometry.cup_angle_convention"),
    ({"cup_inclination_deg": 95.0}, "geometry.cup_inclination_deg = 95.0: must be in [0, 90]"),
    ({"cup_inclination_deg": -5.0}, "geometry.cup_inclination_deg"),
    ({"cup_anteversion_deg": 90.0}, "geometry.cup_anteversion_deg = 90.0: must be in (-90, 90)"),
])
def test_bad_orientation_names_the_key(geometry, needle):
    with pytest.raises(CaseError) as err:
        case_from_dict({"geometry": geometry}, "case.toml")
    msg = str(err.value)
    assert needle in msg and "\n" not in msg and msg.startswith("case.toml")


@pytest.mark.slow
def test_bad_convention_on_the_command_line(tmp_path):
    path = tmp_path / "case.toml"
    path.write_text('[geometry]\ncup_angle_convention = "sagittal"\n')
    proc = subprocess.run([sys.executable, "-m", "hipdyn.cli", "run", str(path), "--out",
                           str(tmp_path / "out")], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "geometry.cup_angle_convention" in lines[0]
