"""Bearing couples: per-surface materials, the geometry a couple carries, gravimetric output."""

from __future__ import annotations

import json

import numpy as np
import pytest

from hipdyn.cli import _case_from_args, build_parser
from hipdyn.couples import (
    COUPLES,
    ISO_FORCE_SLIDING_N_M,
    calibrated_factor,
    gravimetric_wear,
    liner_warnings,
)
from hipdyn.errors import CaseError
from hipdyn.layout import DepthGrids, WearSurfaces, new_scratch
from hipdyn.params import Case, case_from_dict, load_case
from hipdyn.wear.archard import archard_step
from hipdyn.wear.surface import surfaces_for

MM3_PER_NM = 1e-9

#: per couple: cup and head modulus [Pa], densities [kg/m³], radial clearance [m], contact model
EXPECTED = {
    "coc-alumina": (375e9, 375e9, 3950, 3950, 50e-6, "hertz"),
    "coc-biolox-delta": (358e9, 358e9, 4370, 4370, 40e-6, "hertz"),
    "mom-cocrmo": (210e9, 210e9, 8300, 8300, 40e-6, "hertz"),
    "mop-uhmwpe": (1.0e9, 210e9, 935, 8300, 100e-6, "elastic-foundation"),
    "mop-xlpe": (0.8e9, 210e9, 930, 8300, 100e-6, "elastic-foundation"),
    "cop-uhmwpe": (1.0e9, 375e9, 935, 3950, 100e-6, "elastic-foundation"),
    "cop-xlpe": (0.8e9, 375e9, 930, 3950, 100e-6, "elastic-foundation"),
}


def test_every_couple_is_tested():
    assert set(EXPECTED) == set(COUPLES)


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_couple_set(name):
    """Each couple: its numbers, the geometry it carries, sources and honesty marks, and an
    Archard calibration whose ISO-cycle volume (k_h + k_c) ∫F ds lies in its published range."""
    e_cup, e_head, rho_cup, rho_head, clearance, model = EXPECTED[name]
    couple = COUPLES[name]
    case = Case().replace(material={"couple": name})
    m = case.material
    assert (m.cup_youngs_modulus_Pa, m.head_youngs_modulus_Pa) == (e_cup, e_head)
    assert (m.cup_density_kg_per_m3, m.head_density_kg_per_m3) == (rho_cup, rho_head)
    assert case.geometry.radial_clearance_m == clearance
    assert case.contact.model == model
    assert case.contact.liner_thickness_m == couple.liner_thickness_m
    # polyethylene couples set the solved pressure themselves; hard-on-hard couples leave the
    # case default ("auto"), which resolves to the solved pressure for their moduli
    assert case.wear.pressure == ("solved" if model == "elastic-foundation" else "auto")
    assert case.wear_pressure == "solved"
    assert couple.sources and couple.status and couple.published_source
    lo, hi = couple.published_range_mm3_per_Mc
    v = (m.head_wear_factor_m2_per_N + m.cup_wear_factor_m2_per_N) / MM3_PER_NM \
        * ISO_FORCE_SLIDING_N_M * 1e6
    if name == "coc-alumina":
        assert v == pytest.approx(0.12, rel=0.01, abs=0)      # the seed's factor: 0.120 mm³/Mc
    assert lo <= v <= hi
    if model == "elastic-foundation":
        # a hard head on a soft liner: its factor is orders of magnitude below the liner's
        assert m.head_wear_factor_m2_per_N <= 1e-2 * m.cup_wear_factor_m2_per_N
        assert not couple.hertz_adequate


def test_founding_case_is_unchanged():
    m = Case().material
    assert Case().replace(material={"couple": "coc-alumina"}) == Case()
    assert (m.head_youngs_modulus_Pa, m.head_poisson_ratio, m.cup_youngs_modulus_Pa,
            m.cup_poisson_ratio) == (375e9, 0.3, 375e9, 0.3)
    assert m.head_wear_factor_m2_per_N == m.cup_wear_factor_m2_per_N == 0.2e-8 * MM3_PER_NM
    assert Case().geometry.radial_clearance_m == 50e-6


def test_calibrated_factor_inverts_the_cycle_integral():
    k = calibrated_factor(35.0)
    assert k / MM3_PER_NM * ISO_FORCE_SLIDING_N_M * 1e6 == pytest.approx(35.0, rel=1e-12, abs=0)


def test_explicit_geometry_key_beats_the_couple(tmp_path):
    case = case_from_dict({"material": {"couple": "mop-uhmwpe"},
                           "geometry": {"radial_clearance_um": 150},
                           "contact": {"liner_thickness_mm": 8}})
    assert case.geometry.radial_clearance_m == pytest.approx(150e-6, rel=1e-12, abs=0)
    assert case.contact.liner_thickness_m == pytest.approx(8e-3, rel=1e-12, abs=0)
    assert case.contact.model == "elastic-foundation"   # still the couple's
    # per-surface keys in the couple's section override the couple's values
    case = case_from_dict({"material": {"couple": "mop-uhmwpe",
                                        "cup_wear_factor_mm3_per_N_m": 5e-7}})
    assert case.material.cup_wear_factor_m2_per_N == pytest.approx(5e-16, rel=1e-12, abs=0)
    assert case.material.head_youngs_modulus_Pa == 210e9


def test_command_line_couple_carries_its_clearance_unless_the_case_file_sets_one(tmp_path):
    parser = build_parser()
    case = _case_from_args(parser.parse_args(["run", "--couple", "mop-uhmwpe"]))
    assert case.geometry.radial_clearance_m == 100e-6
    assert case.contact.model == "elastic-foundation"
    f = tmp_path / "case.toml"
    f.write_text("[geometry]\nradial_clearance_um = 80\n[wear]\nmesh_level = 4\n")
    case = _case_from_args(parser.parse_args(["run", str(f), "--couple", "mop-uhmwpe"]))
    assert case.geometry.radial_clearance_m == pytest.approx(80e-6, rel=1e-12, abs=0)
    assert case.contact.model == "elastic-foundation"
    assert case.wear.pressure == "solved"
    assert case.wear.mesh_level == 4
    assert load_case(f).geometry.radial_clearance_m == pytest.approx(80e-6, rel=1e-12, abs=0)


def test_both_factor_shorthand_and_per_surface_keys():
    m = Case().replace(material={"wear_factor_mm3_per_N_m": 1e-8,
                                 "head_wear_factor_mm3_per_N_m": 1e-10}).material
    assert m.cup_wear_factor_m2_per_N == pytest.approx(1e-17, rel=1e-12, abs=0)
    assert m.head_wear_factor_m2_per_N == pytest.approx(1e-19, rel=1e-12, abs=0)
    with pytest.raises(ValueError, match="different wear factors"):
        _ = m.wear_factor_m2_per_N


@pytest.mark.parametrize("material, match", [
    ({"cup_wear_law": "crossshear"},
     r"material.cup_wear_law: unknown wear law 'crossshear'; did you mean 'cross-shear'"),
    ({"head_density_kg_per_m3": 0.9},
     r"material.head_density_kg_per_m3 = 0.9: expected 300"),
    ({"cup_wear_factor_mm3_per_N_m": 5}, r"material.cup_wear_factor_m2_per_N = 5e-09"),
    ({"cup_wear_area_coefficient": -1}, r"material.cup_wear_area_coefficient = -1"),
    ({"cup_wear_faktor_m2_per_N": 1e-15}, r"did you mean 'cup_wear_factor_m2_per_N'"),
    ({"cup_wear_law": "contact-area"}, r"cup_wear_area_coefficient must be > 0"),
])
def test_bad_material_keys_stop_with_one_line(material, match):
    with pytest.raises(CaseError, match=match) as err:
        Case().replace(material=material, wear={"pressure": "solved"})
    assert "\n" not in str(err.value)


def test_inconsistent_couple_clearance_names_the_key():
    with pytest.raises(CaseError, match=r"geometry.radial_clearance_m = 0.0: must be > 0"):
        case_from_dict({"material": {"couple": "mop-uhmwpe"},
                        "geometry": {"radial_clearance_um": 0}})


def test_liner_worn_through_warning_names_the_key():
    case = Case().replace(material={"couple": "mop-uhmwpe"}, contact={"liner_thickness_mm": 3})
    assert liner_warnings(case, 1e-3, 5.0) == []
    (w,) = liner_warnings(case, 3.2e-3, 5.0)
    assert w.startswith("contact.liner_thickness_m = 3 mm: the cup's wear depth (3.2 mm")
    assert liner_warnings(Case(), 1.0, 5.0) == []       # Hertz: no liner in the model


def test_gravimetric_wear_is_volume_times_each_density():
    m = Case().replace(material={"couple": "mop-uhmwpe"}).material
    g = gravimetric_wear(m, 2e-9, 30e-9, "_mg_per_Mc")     # 2 and 30 mm³
    assert g["gravimetric_wear_head_mg_per_Mc"] == pytest.approx(2 * 8.3, rel=1e-12, abs=0)
    assert g["gravimetric_wear_cup_mg_per_Mc"] == pytest.approx(30 * 0.935, rel=1e-12, abs=0)
    assert g["gravimetric_wear_total_mg_per_Mc"] == pytest.approx(16.6 + 28.05, rel=1e-12, abs=0)


def test_summary_and_history_carry_gravimetric_wear(small_result_dir):
    s = json.loads((small_result_dir / "summary.json").read_text())
    for side in ("cup", "head", "total"):
        assert s[f"gravimetric_wear_{side}_mg_per_Mc"] == pytest.approx(
            s[f"volumetric_wear_{side}_mm3_per_Mc"] * 3.95, rel=1e-12, abs=0)
    head = (small_result_dir / "wear_history.csv").read_text().splitlines()[0].split(",")
    assert {"gravimetric_wear_cup_mg", "gravimetric_wear_head_mg",
            "gravimetric_wear_total_mg"} <= set(head)


@pytest.mark.slow
def test_hard_head_on_a_soft_liner_in_the_compiled_kernel():
    """The compiled Archard kernel gives each surface its own factor: with the same load and
    sliding the volume ratio head/cup is k_head/k_cup (1e-3 for CoCr on UHMWPE)."""
    from hipdyn.model import HipModel
    from hipdyn.simulate import kernel_params

    case = Case().replace(material={"couple": "mop-uhmwpe"}, contact={"model": "hertz"},
                          wear={"mesh_level": 5, "pressure": "hertz"})
    head, cup = surfaces_for(case)
    wear = WearSurfaces(head.kernel_nodes(3), cup.kernel_nodes(3))
    p = kernel_params(case, HipModel(), worn=False, wear_on=True)
    s = new_scratch()
    s.omega_rad_per_s[:] = [0.0, 0.0, 2.0]
    s.normal[:] = [0.0, 1.0, 0.0]
    s.state["normal_force_N"] = 300.0
    y = np.zeros(6)
    no_depth = DepthGrids(np.zeros((2, 2)), np.zeros((2, 2)))
    steps, duration = 2000, 0.5
    dt = duration / steps
    for i in range(steps):
        angle = 2.0 * (i + 0.5) * dt - 0.5
        c, sn = np.cos(angle), np.sin(angle)
        s.rotation[:] = [[c, -sn, 0], [sn, c, 0], [0, 0, 1]]
        archard_step(y, p, s, wear, dt, None, no_depth)
    v_head = float(wear.head.depth_increment_m @ head.areas_m2)
    v_cup = float(wear.cup.depth_increment_m @ cup.areas_m2)
    m = case.material
    assert v_head / v_cup == pytest.approx(m.head_wear_factor_m2_per_N
                                           / m.cup_wear_factor_m2_per_N, rel=0.02, abs=0)
    # V = k F s on the cup (s = ω R T)
    assert v_cup == pytest.approx(m.cup_wear_factor_m2_per_N * 300.0 * 2.0 * 0.014 * 0.5,
                                  rel=0.05, abs=0)
