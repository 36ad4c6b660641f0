"""Bad input for the cup rim's geometry keys: one line naming the key, exit 2, no traceback."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from hipdyn.errors import CaseError
from hipdyn.params import Case, case_from_dict

BAD_RIM = [
    ("bearing arc of a full hemisphere", "bearing_arc_deg = 180", "bearing_arc_deg = 180"),
    ("bearing arc beyond a hemisphere", "bearing_arc_deg = 200", "must be in (90, 180)"),
    ("bearing arc of a right angle", "bearing_arc_deg = 90", "must be in (90, 180)"),
    ("negative bearing arc", "bearing_arc_deg = -168", "bearing_arc_deg"),
    ("sharp rim edge", "rim_edge_radius_mm = 0", "rim_edge_radius_m = 0.0 m: must be > 0"),
    ("negative rim edge", "rim_edge_radius_m = -1e-3", "must be > 0"),
    ("edge radius in mm under an m key", "rim_edge_radius_m = 1", "use rim_edge_radius_mm"),
    ("the old half-angle key", "cup_half_angle_deg = 84",
     "is now geometry.bearing_arc_deg, the whole subtended angle (twice the half angle): "
     "write bearing_arc_deg = 168"),
]


def _run(*args, cwd):
    env = {**os.environ, "COLUMNS": "250"}
    return subprocess.run([sys.executable, "-m", "hipdyn.cli", *map(str, args)], cwd=cwd,
                          capture_output=True, text=True, timeout=300, env=env)


@pytest.mark.slow
@pytest.mark.parametrize(("label", "line", "fragment"), BAD_RIM, ids=[b[0] for b in BAD_RIM])
def test_bad_rim_key_is_one_line_from_the_cli(label, line, fragment, tmp_path):
    case = tmp_path / "case.toml"
    case.write_text(f"[geometry]\n{line}\n")
    proc = _run("run", case, "--out", tmp_path / "out", cwd=tmp_path)
    err = proc.stderr.strip()
    assert "Traceback" not in err, err
    assert proc.returncode == 2, (proc.returncode, err)
    assert err.count("\n") == 0, err
    assert err.startswith("hipdyn: ") and fragment in err, err
    assert str(case) in err                     # the line names the file
    assert not (tmp_path / "out").exists()


def test_the_old_key_is_explained_in_the_api_and_sweeps_too(tmp_path):
    with pytest.raises(CaseError, match="write bearing_arc_deg = 170"):
        case_from_dict({"geometry": {"cup_half_angle_deg": 85.0}})
    with pytest.raises(CaseError, match="bearing_arc_deg"):
        Case().replace(geometry={"cup_half_angle_deg": 80})
    from hipdyn.sweep.spec import resolve_parameter

    with pytest.raises(CaseError, match=r"is now geometry\.bearing_arc_deg"):
        resolve_parameter("geometry.cup_half_angle_deg", "SWEEP.toml")


def test_valid_rim_keys_pass():
    g = Case().replace(geometry={"bearing_arc_deg": 160, "rim_edge_radius_mm": 0.5}).geometry
    assert g.cup_half_angle_deg == 80.0
    assert g.rim_edge_radius_m == pytest.approx(0.5e-3, rel=1e-12, abs=0)
