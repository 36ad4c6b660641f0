"""Activity protocols (hipdyn.protocol): wear per year of several activities on one implant."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from hipdyn.errors import CaseError, GaitError
from hipdyn.gait import load_gait
from hipdyn.protocol import load_protocol, penetration_keys, protocol_from_dict, run_protocol
from hipdyn.runner import run_case

ROOT = Path(__file__).resolve().parents[1]
SUBJECT = str(ROOT / "gait_data" / "opensim_subject01_walk_r.csv")
#: a small mesh and one measured cycle: the protocol logic, not the physics, is tested here
BASE = {"wear": {"mesh_level": 3}}


def _proto(activities, **head):
    return protocol_from_dict({**BASE, "protocol": head, "activities": activities}, "p.toml")


@pytest.mark.slow
def test_one_activity_equals_run_case(tmp_path):
    proto = _proto([{"name": "walking", "gait": "iso14242-1", "cycles_per_year": 0.4e6}],
                   years=1)
    summary = run_protocol(proto, tmp_path / "p")
    case = proto.case.replace(wear={"horizon_Mc": 0.4, "update_interval_Mc": 0.4})
    alone = run_case(case, load_gait("iso14242-1"), tmp_path / "alone")
    walking = summary["activities"]["walking"]
    assert walking["volumetric_wear_total_mm3_per_year"] == pytest.approx(
        alone["volumetric_wear_total_mm3"], rel=1e-9, abs=0)
    assert summary["volumetric_wear_total_mm3_per_Mc"] == pytest.approx(
        alone["volumetric_wear_total_mm3_per_Mc"], rel=1e-9, abs=0)
    assert summary["linear_wear_cup_um_per_year"] == pytest.approx(
        alone["linear_wear_cup_um"], rel=1e-9, abs=0)
    assert walking["share_of_wear"] == 1.0
    # a hard couple's penetration is the two surfaces' linear wear
    assert summary["penetration_mm"] == pytest.approx(
        (alone["linear_wear_cup_um"] + alone["linear_wear_head_um"]) * 1e-3, rel=1e-9, abs=0)
    assert summary["penetration_creep_mm"] == 0.0
    assert (tmp_path / "p" / "walking" / "summary.json").is_file()
    assert (tmp_path / "p" / "wear_cup.npz").is_file()


@pytest.mark.slow
def test_two_activities_add_up_and_share_the_surfaces(tmp_path):
    proto = _proto([{"name": "iso", "gait": "iso14242-1", "cycles_per_year": 0.3e6},
                    {"name": "subject01", "file": SUBJECT, "fraction": 0.5}],
                   years=2, updates_per_year=1, cycles_per_year=0.6e6)
    assert [a.cycles_per_year for a in proto.activities] == [0.3e6, 0.3e6]
    s = run_protocol(proto, tmp_path / "p")
    acts = s["activities"]
    total = sum(a["volumetric_wear_total_mm3_per_year"] for a in acts.values())
    assert s["volumetric_wear_total_mm3_per_year"] == pytest.approx(total, rel=1e-12, abs=0)
    assert sum(a["share_of_wear"] for a in acts.values()) == pytest.approx(1.0, rel=1e-12, abs=0)
    assert s["geometry_updates"] == 2 and s["cycles_per_year"] == 0.6e6
    # per-Mc rate of each activity near its rate alone (geometry feedback is small)
    for name, gait in (("iso", "iso14242-1"), ("subject01", SUBJECT)):
        case = proto.case.replace(wear={"horizon_Mc": 0.3, "update_interval_Mc": 0.3})
        alone = run_case(case, load_gait(gait), tmp_path / name)
        assert acts[name]["volumetric_wear_total_mm3_per_Mc"] == pytest.approx(
            alone["volumetric_wear_total_mm3_per_Mc"], rel=0.05, abs=0)


@pytest.mark.slow
def test_protocol_reports_the_penetration_of_a_creeping_liner(tmp_path):
    """Two activities on a creeping polyethylene liner: the penetration (creep + wear)
    after every activity run, its parts summing and never falling, the end value the
    surfaces' own (cup wear + creep at the deepest node, plus the head's wear), and the
    report year inside the horizon interpolated between the protocol's points."""
    import numpy as np
    import pandas as pd

    from hipdyn.wear.schedule import penetration_fields

    proto = protocol_from_dict({
        "wear": {"mesh_level": 3}, "material": {"couple": "mop-uhmwpe"},
        "protocol": {"years": 0.3, "updates_per_year": 4, "cycles_per_year": 1e5},
        "activities": [{"name": "iso", "gait": "iso14242-1", "fraction": 0.7},
                       {"name": "subject01", "file": SUBJECT, "fraction": 0.3}]}, "p.toml")
    s = run_protocol(proto, tmp_path / "p")
    track = pd.read_csv(tmp_path / "p" / "penetration.csv")
    assert len(track) == 1 + 2 * 2                  # the start, then 2 updates × 2 runs
    assert list(track["activity"].fillna(""))[1:3] == ["iso", "subject01"]
    assert np.allclose(track["years"].iloc[1:], [0.105, 0.15, 0.255, 0.3], rtol=1e-12, atol=0)
    for col in ("penetration_mm", "penetration_creep_mm", "penetration_wear_mm"):
        assert np.all(np.diff(track[col]) >= 0.0), col
    assert np.allclose(track["penetration_wear_mm"] + track["penetration_creep_mm"],
                       track["penetration_mm"], rtol=1e-8, atol=0)   # 9 digits in the CSV
    assert s["penetration_creep_mm"] > 0.5 * s["penetration_mm"] > 0   # creep leads early
    # the end value is the shared surfaces' own penetration
    from hipdyn.wear.surface import surfaces_for

    head, cup = surfaces_for(proto.case)
    with np.load(tmp_path / "p" / "wear_cup.npz") as z:
        cup.add_depth(z["depth_m"])
    with np.load(tmp_path / "p" / "wear_head.npz") as z:
        head.add_depth(z["depth_m"])
    cup.add_creep(np.load(tmp_path / "p" / "wear_cup.npz")["creep_depth_m"])
    assert s["penetration_mm"] == pytest.approx(
        penetration_fields(head, cup)["penetration_um"] * 1e-3, rel=1e-9, abs=0)
    # 0.25 years lies between the end of the first update (0.15) and the second's first run
    assert s["penetration_mm_0.25yr"] == pytest.approx(
        np.interp(0.25, track["years"], track["penetration_mm"]), rel=1e-8, abs=0)
    assert "penetration_mm_1yr" not in s


@pytest.mark.parametrize(("activities", "head", "message"), [
    ([], {}, "no activities"),
    ([{"name": "w", "gait": "iso14242-1", "cycles_per_year": -1}], {},
     "activity 1 'w': cycles_per_year = -1: expected a positive number"),
    ([{"name": "w", "gait": "iso14242-1", "cycles_per_year": 1, "fraction": 0.5}], {},
     "give exactly one of cycles_per_year and fraction"),
    ([{"name": "w", "gait": "iso14242-1", "fraction": 0.5}], {},
     "fraction needs [protocol] cycles_per_year"),
    ([{"name": "w", "cycles_per_year": 1e6}], {}, "activity 1 'w': no gait input"),
    ([{"name": "w", "gait": "iso14242-1", "cycles_per_year": 1e6, "speed": 1}], {},
     "unknown key 'speed'"),
    ([{"name": "w", "gait": "iso14242-1", "cycles_per_year": 1e6}] * 2, {}, "used twice"),
    ([{"name": "w", "gait": "iso14242-1", "cycles_per_year": 1e6}], {"years": 0},
     "protocol.years = 0"),
])
def test_bad_protocol_is_one_line(activities, head, message):
    with pytest.raises(CaseError) as exc:
        _proto(activities, **head)
    assert message in str(exc.value) and str(exc.value).startswith("p.toml")


def test_activity_whose_file_fails_names_it_and_writes_nothing(tmp_path):
    proto = _proto([{"name": "walking", "gait": "iso14242-1", "cycles_per_year": 1e6},
                    {"name": "stairs", "file": str(tmp_path / "missing.csv"),
                     "cycles_per_year": 5e4}])
    out = tmp_path / "out"
    with pytest.raises(GaitError, match=r"^activity 2 'stairs': .*missing\.csv: no such gait CSV"):
        run_protocol(proto, out)
    assert not out.exists()


def test_load_protocol_file_and_relative_paths(tmp_path):
    (tmp_path / "cycle.csv").write_text(Path(SUBJECT).read_text())
    path = tmp_path / "p.toml"
    path.write_text('[protocol]\nyears = 1\n[[activities]]\nname = "walk"\nfile = "cycle.csv"\n'
                    "cycles_per_year = 1e6\n")
    proto = load_protocol(path)
    assert proto.root == tmp_path and proto.activities[0].gait.file == "cycle.csv"
    with pytest.raises(CaseError, match="move \\[gait\\] into the \\[\\[activities\\]\\]"):
        protocol_from_dict({"gait": {"name": "iso14242-1"},
                            "activities": [{"name": "a", "gait": "iso14242-1",
                                            "cycles_per_year": 1}]})


@pytest.mark.slow
def test_hipdyn_run_takes_a_protocol_file(tmp_path):
    """`hipdyn run PROTOCOL.toml` runs the activities; gait options beside it are refused."""
    import json
    import subprocess
    import sys

    path = tmp_path / "p.toml"
    path.write_text('[wear]\nmesh_level = 3\n[protocol]\nyears = 1\n'
                    '[[activities]]\nname = "walk"\ngait = "iso14242-1"\n'
                    "cycles_per_year = 2e5\n")
    run = [sys.executable, "-m", "hipdyn.cli", "run", str(path)]
    ok = subprocess.run([*run, "--out", str(tmp_path / "out"), "--quiet"],
                        capture_output=True, text=True, cwd=ROOT)
    assert ok.returncode == 0, ok.stderr
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert set(summary["activities"]) == {"walk"}
    assert summary["volumetric_wear_total_mm3_per_year"] > 0
    bad = subprocess.run([*run, "--gait", "iso14242-1", "--out", str(tmp_path / "o2")],
                         capture_output=True, text=True, cwd=ROOT)
    assert bad.returncode == 2 and "Traceback" not in bad.stderr
    assert bad.stderr.strip().count("\n") == 0 and "drop --gait" in bad.stderr
    # the protocol folder is not one run: the viewer says where the runs are
    view = subprocess.run([sys.executable, "-m", "hipdyn.cli", "view", str(tmp_path / "out"),
                           "--png", str(tmp_path / "m.png")], capture_output=True, text=True,
                          cwd=ROOT)
    assert view.returncode == 2 and "activity protocol" in view.stderr
    assert str(tmp_path / "out" / "walk") in view.stderr


# ---- surviving mutants of 2026-12-24 ----------------------------------------------------

# proposed additions to tests/test_protocol.py (uses its imports and helpers: Path, pytest,
# _proto, run_protocol)


def test_penetration_keys_report_years_and_last_year_rate():
    """Two years of use: the report years 0.25, 1 and 2 (the horizon itself) are given,
    linear between the protocol's points; the rate is that of the last year."""
    years = [0.0, 0.5, 1.0, 1.5, 2.0]
    pen = [0.0, 0.2, 0.3, 0.35, 0.4]
    track = [{"years": y, "penetration_mm": p, "penetration_wear_mm": 0.25 * p,
              "penetration_creep_mm": 0.75 * p} for y, p in zip(years, pen, strict=True)]
    out = penetration_keys(track, 2.0)
    assert out["penetration_mm"] == pytest.approx(0.4, rel=1e-12, abs=0)
    assert out["penetration_mm_0.25yr"] == pytest.approx(0.1, rel=1e-12, abs=0)
    assert out["penetration_mm_1yr"] == pytest.approx(0.3, rel=1e-12, abs=0)
    assert out["penetration_mm_2yr"] == pytest.approx(0.4, rel=1e-12, abs=0)
    assert out["penetration_creep_mm_2yr"] == pytest.approx(0.3, rel=1e-12, abs=0)
    assert "penetration_mm_5yr" not in out
    # (0.4 − 0.3) mm over the last year, not over the whole horizon
    assert out["penetration_rate_mm_per_year"] == pytest.approx(0.1, rel=1e-12, abs=0)


@pytest.mark.slow
def test_two_year_totals_are_per_year_and_per_surface(tmp_path):
    """Over two years: per-year linear wear is the surfaces' largest depth over the years,
    the per-Mc rate counts the cycles of all years, and each activity's head and cup
    shares add up to the surfaces' totals."""
    proto = _proto([{"name": "iso", "gait": "iso14242-1", "cycles_per_year": 0.2e6}],
                   years=2, updates_per_year=1)
    s = run_protocol(proto, tmp_path / "p")
    depth = {}
    for surf in ("head", "cup"):
        with np.load(tmp_path / "p" / f"wear_{surf}.npz") as z:
            depth[surf] = float(z["depth_m"].max(initial=0.0))
    assert depth["cup"] > 0
    for surf in ("head", "cup"):
        assert s[f"linear_wear_{surf}_um_per_year"] == pytest.approx(
            depth[surf] * 1e6 / 2, rel=1e-9, abs=1e-15)
    total_mm3 = s["volumetric_wear_total_mm3"]
    assert total_mm3 > 0
    assert s["volumetric_wear_total_mm3_per_Mc"] == pytest.approx(
        total_mm3 / (0.2 * 2), rel=1e-9, abs=0)
    iso = s["activities"]["iso"]
    assert iso["volumetric_wear_total_mm3_per_Mc"] == pytest.approx(
        total_mm3 / (0.2 * 2), rel=1e-9, abs=0)
    for part in ("head", "cup"):
        assert iso[f"volumetric_wear_{part}_mm3_per_year"] == pytest.approx(
            s[f"volumetric_wear_{part}_mm3_per_year"], rel=1e-9, abs=1e-15)
    # the parts differ (here by ~0.05 %), so a swap of head and cup shows above
    head, cup = s["volumetric_wear_head_mm3_per_year"], s["volumetric_wear_cup_mm3_per_year"]
    assert abs(head - cup) > 1e-6 * cup
