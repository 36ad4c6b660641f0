"""The vacuous-tolerance guard: no test may rely on a default absolute tolerance."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from helpers import approx_rel, implicit_tolerances

TESTS = Path(__file__).resolve().parent


def test_no_test_relies_on_a_default_absolute_tolerance():
    found = [msg for p in sorted(TESTS.rglob("*.py")) for msg in implicit_tolerances(p)]
    assert not found, "\n".join(found)


def test_the_guard_finds_each_vacuous_form(tmp_path):
    src = tmp_path / "test_x.py"
    src.write_text(
        "import pytest, numpy as np\nfrom pytest import approx\n"
        "assert 1e-17 == pytest.approx(2e-17, rel=0.01)\n"      # 3: flagged
        "assert 1e-17 == approx(2e-17)\n"                       # 4: flagged
        "assert np.allclose([1e-17], [2e-17], rtol=1e-3)\n"     # 5: flagged
        "assert np.isclose(1.0, 1.0)\n"                         # 6: flagged
        "assert 1.0 == pytest.approx(1.0, rel=1e-9, abs=0)\n"   # fine
        "assert np.allclose([1.0], [1.0], atol=0)\n"            # fine
        "import math\nassert math.isclose(1.0, 1.0)\n")         # fine: abs_tol=0
    lines = [int(m.split(":")[1]) for m in implicit_tolerances(src)]
    assert sorted(lines) == [3, 4, 5, 6]
    assert all(m.startswith(f"{src}:") for m in implicit_tolerances(src))


def test_approx_rel_is_relative_at_si_wear_magnitudes():
    volume_m3 = 5.6e-17
    assert volume_m3 == approx_rel(5.6e-17, 1e-9)
    assert volume_m3 != approx_rel(0.0, 0.01), "0× the right value fails"
    assert volume_m3 != approx_rel(5.6e-14, 0.01), "1000× the right value fails"
    # what the guard exists for: the default absolute tolerances make these pass
    assert volume_m3 == pytest.approx(0.0, rel=0.01)  # tolerance: default on purpose
    assert np.allclose(volume_m3, 5.6e-14)  # tolerance: default on purpose
