"""Compiled kernels can never be stale: numba's cache is keyed to every kernel source.

The end-to-end test copies the package, evaluates the compiled contact kernel in a
fresh process, doubles the Hertz force in the law's own file, and evaluates it again
in a new process: the contact kernel (another file) that inlines the law must compute
the new force, with nothing cleared by hand.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from hipdyn import jitcache

ROOT = Path(__file__).resolve().parents[1]

#: the compiled contact kernel (hipdyn/contact/kernel.py, which inlines the Hertz law of
#: contact/law_kernels.py) at 1 µm of penetration and rest: prints the normal force [N].
#: (Only that kernel is compiled: a whole simulation compiled the stepper too, twice,
#: 50 s of the suite for the same question.)
PROBE = textwrap.dedent("""
    import numpy as np
    from hipdyn.contact.kernel import contact
    from hipdyn.gait import GaitCycle
    from hipdyn.params import Case
    from hipdyn.simulate import Simulation
    t = np.linspace(0, 0.2, 8, endpoint=False)
    gait = GaitCycle(t, np.zeros((8, 3)), np.tile([0.0, -2000.0, 0.0], (8, 1)), 0.2, "pelvis")
    case = Case().replace(friction={"law": "none"}, gait={"period_s": 0.2})
    sim = Simulation(case, gait, compile_now=False)
    sim.scratch.rotation[:] = np.eye(3)
    sim.memory["in_contact"] = True
    sim.memory["impact_velocity_m_per_s"] = 1.0
    y = np.array([0.0, case.geometry.radial_clearance_m + 1e-6, 0.0, 0.0, 0.0, 0.0])
    contact(0.0, y, sim.params, sim.depths, sim.memory, sim.scratch, None, None)
    print(repr(float(sim.scratch.state[0]["normal_force_N"])))
""")

#: appended to the law module: every caller of normal_force now gets twice the force
#: (whatever its arguments)
DOUBLE_HERTZ = textwrap.dedent("""

    _single_normal_force = normal_force


    @numba.njit(cache=True)
    def normal_force(*args):
        return 2.0 * _single_normal_force(*args)
""")


def _copy_package(dest: Path) -> Path:
    shutil.copytree(ROOT / "hipdyn", dest / "hipdyn",
                    ignore=shutil.ignore_patterns("__pycache__", "*.nbi", "*.nbc"))
    shutil.copytree(ROOT / "urdf", dest / "urdf")
    return dest


def _run(pkg: Path, cache: Path, code: str) -> str:
    env = {**os.environ, "PYTHONPATH": str(pkg), "HIPDYN_CACHE_DIR": str(cache)}
    env.pop("NUMBA_CACHE_DIR", None)
    out = subprocess.run([sys.executable, "-c", code], cwd=pkg, env=env, capture_output=True,
                         text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-3000:]
    return out.stdout.strip()


@pytest.mark.slow
def test_editing_a_law_file_changes_the_kernel_that_inlines_it(tmp_path):
    pkg = _copy_package(tmp_path / "pkg")
    cache = tmp_path / "cache"
    before = float(_run(pkg, cache, PROBE).splitlines()[-1])
    assert any(cache.rglob("*.nbi")), "the first run filled the disk cache"
    laws = pkg / "hipdyn" / "contact" / "law_kernels.py"
    text = laws.read_text(encoding="utf-8")
    if "def normal_force(" not in text:
        pytest.fail("contact/law_kernels.py has no normal_force any more: point DOUBLE_HERTZ at "
                    "the Hertz law's compiled function")
    laws.write_text(text + DOUBLE_HERTZ, encoding="utf-8")
    after = float(_run(pkg, cache, PROBE).splitlines()[-1])
    # K δ^1.5 doubled at rest (no damping term): twice the force
    assert before > 0.0
    assert after / before == pytest.approx(2.0, rel=1e-12, abs=0)
    assert len(list(cache.glob("numba-*"))) == 2, "a new key folder, the old one kept"


@pytest.mark.slow
@pytest.mark.parametrize("imports", [
    "import hipdyn; import hipdyn.dynamics as m",
    "import hipdyn.dynamics as m",
    "import numba; import hipdyn.dynamics as m",
    "from hipdyn.contact import law_kernels as m",
])
def test_every_import_order_uses_the_keyed_folder(imports, tmp_path):
    """Whatever is imported first, each kernel's cache path is the keyed folder."""
    code = (f"{imports}\nimport numba, os\n"
            "f = [v for v in vars(m).values() if hasattr(v, '_cache')][0]\n"
            "print(f._cache._impl.locator._cache_path)\nprint(numba.config.CACHE_DIR)")
    env = {**os.environ, "PYTHONPATH": str(ROOT), "HIPDYN_CACHE_DIR": str(tmp_path)}
    env.pop("NUMBA_CACHE_DIR", None)
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=env, capture_output=True,
                         text=True, timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]
    kernel_path, config_dir = out.stdout.split()[-2:]
    expected = tmp_path / f"numba-{jitcache.cache_key()}"
    assert config_dir == str(expected)
    assert Path(kernel_path).is_relative_to(expected)


def test_key_follows_kernel_sources_only(tmp_path):
    pkg = _copy_package(tmp_path)
    root = pkg / "hipdyn"
    key = jitcache.cache_key(root)
    assert key == jitcache.cache_key(ROOT / "hipdyn")
    names = {p.relative_to(root).as_posix() for p in jitcache.kernel_sources(root)}
    # the kernel modules and what they inline or freeze (laws, slot constants)
    numba_modules = {p.relative_to(root).as_posix() for p in root.rglob("*.py")
                     if "\nimport numba" in p.read_text(encoding="utf-8")}
    assert numba_modules and numba_modules <= names
    assert {"contact/law_kernels.py", "contact/law_codes.py", "layout.py",
            "wear/archard.py"} <= names
    assert "report.py" not in names and "viz/scene.py" not in names
    report = root / "report.py"
    report.write_text(report.read_text(encoding="utf-8") + "\n# comment\n", encoding="utf-8")
    assert jitcache.cache_key(root) == key, "a file no kernel uses does not invalidate"
    layout = root / "layout.py"
    layout.write_text(layout.read_text(encoding="utf-8") + "\n# comment\n", encoding="utf-8")
    assert jitcache.cache_key(root) != key, "an imported constants module does"


def test_prune_keeps_recent_and_current(tmp_path):
    now = time.time()
    keep = tmp_path / "numba-current"
    keep.mkdir()
    os.utime(keep, (now - 100 * 86400,) * 2)
    ages_h = {"numba-fresh": 0.1, "numba-old": 24 * (jitcache.MAX_AGE_DAYS + 1), "numba-day": 24}
    for name, hours in ages_h.items():
        (tmp_path / name).mkdir()
        os.utime(tmp_path / name, (now - hours * 3600,) * 2)
    (tmp_path / "other").mkdir()
    removed = jitcache.prune(tmp_path, keep, now=now)
    assert [p.name for p in removed] == ["numba-old"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["numba-current", "numba-day",
                                                          "numba-fresh", "other"]


def test_unwritable_cache_root_falls_back_to_the_temporary_directory(tmp_path):
    blocked = tmp_path / "file"
    blocked.write_text("not a directory")
    env = {**os.environ, "PYTHONPATH": str(ROOT), "HIPDYN_CACHE_DIR": str(blocked / "sub")}
    out = subprocess.run([sys.executable, "-c", "import hipdyn, os; "
                          "print(os.environ['NUMBA_CACHE_DIR'])"], cwd=ROOT, env=env,
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]
    folder = Path(out.stdout.strip())
    assert folder.name == f"numba-{jitcache.cache_key()}" and folder.is_dir()
    assert not folder.is_relative_to(blocked)
