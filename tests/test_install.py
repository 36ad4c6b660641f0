"""The newcomer's path: a non-editable install (a built wheel) runs a case.

The wheel is built from a copy of the repository's package files (so the
worktree gets no build/ or egg-info), installed into a fresh virtual
environment that sees the site-packages of the interpreter running the suite
for the dependencies (nothing is downloaded but the build backend), and
``hipdyn run`` runs from a folder outside the repository, where only the
installed package data can provide the URDF.

The running interpreter may itself be a virtual environment (a contributor's
``pip install -e '.[test]'`` in a venv).  ``venv`` builds every environment on
the *base* interpreter, so ``system_site_packages=True`` would show the base
interpreter's packages, not the venv's that hold pinocchio & co.  Instead the new
environment gets a ``.pth`` file that adds this interpreter's site directories
with ``site.addsitedir`` (so their own ``.pth`` files run too: the ``pin`` wheels
put pinocchio on the path through ``cmeel.pth``), after its own site-packages, so
the installed wheel still wins over an editable checkout.
"""

from __future__ import annotations

import json
import os
import shutil
import site
import subprocess
import sys
import sysconfig
import venv
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = ("pyproject.toml", "setup.py", "README.md", "hipdyn", "urdf", "gait_data")


def _copy_sources(dest: Path) -> None:
    ignore = shutil.ignore_patterns("__pycache__", "*.nbi", "*.nbc", "*.pyc", "*.egg-info")
    for name in SHIPPED:
        src = ROOT / name
        if src.is_dir():
            shutil.copytree(src, dest / name, ignore=ignore)
        else:
            shutil.copy2(src, dest / name)


def running_site_dirs() -> list[str]:
    """The site directories of the interpreter running the tests (a venv's own, when in one)."""
    dirs = [*site.getsitepackages(), sysconfig.get_path("purelib"),
            sysconfig.get_path("platlib")]
    if site.ENABLE_USER_SITE:
        dirs.append(site.getusersitepackages())
    out: list[str] = []
    for d in dirs:
        if d and os.path.isdir(d) and d not in out:
            out.append(d)
    return out


def make_venv_seeing_this_interpreter(prefix: Path) -> Path:
    """A virtual environment at ``prefix`` whose imports fall back on this interpreter's
    packages (module docstring); returns its python."""
    venv.create(prefix, system_site_packages=False, with_pip=False)
    python = prefix / ("Scripts/python.exe" if os.name == "nt" else "bin/python")
    purelib = subprocess.run([str(python), "-c", "import sysconfig; "
                              "print(sysconfig.get_path('purelib'))"], capture_output=True,
                             text=True, check=True, timeout=120).stdout.strip()
    lines = [f"import site; site.addsitedir({d!r})" for d in running_site_dirs()]
    # 'zz': after any .pth the wheel installs in the venv's own site-packages
    (Path(purelib) / "zz_hipdyn_test_parent_site.pth").write_text("\n".join(lines) + "\n")
    return python


@pytest.mark.slow
def test_venv_sees_the_running_interpreters_dependencies(tmp_path):
    """The helper's venv imports what this interpreter imports, from this interpreter's
    site-packages, yet keeps its own prefix (a plain system-site venv fails this inside a
    venv: ModuleNotFoundError: No module named 'pinocchio')."""
    python = make_venv_seeing_this_interpreter(tmp_path / "venv")
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    probe = subprocess.run([str(python), "-c", "import sys, pinocchio, coal, numba; "
                            "print(sys.prefix); print(pinocchio.__file__)"],
                           cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
    assert probe.returncode == 0, probe.stderr[-3000:]
    prefix, pin = probe.stdout.split()
    assert Path(prefix).resolve() == (tmp_path / "venv").resolve()
    here = subprocess.run([sys.executable, "-c", "import pinocchio; print(pinocchio.__file__)"],
                          cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
    assert Path(pin) == Path(here.stdout.strip())


@pytest.mark.slow
def test_installed_wheel_runs_a_case_outside_the_repository(tmp_path):
    src = tmp_path / "src"
    src.mkdir()
    _copy_sources(src)
    wheels = tmp_path / "wheels"
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    build = subprocess.run([sys.executable, "-m", "pip", "wheel", ".", "--no-deps", "-q",
                            "-w", str(wheels)], cwd=src, env=env, capture_output=True,
                           text=True, timeout=300)
    assert build.returncode == 0, build.stderr[-3000:]
    wheel = next(wheels.glob("hipdyn-*.whl"))

    prefix = tmp_path / "venv"
    python = make_venv_seeing_this_interpreter(prefix)
    install = subprocess.run([sys.executable, "-m", "pip", "--python", str(python), "install",
                              "--no-deps", "-q", str(wheel)], env=env, capture_output=True,
                             text=True, timeout=300)
    if install.returncode != 0 and "no such option: --python" in install.stderr:
        # pip < 22.3 cannot install into another interpreter: bootstrap its own pip
        subprocess.run([str(python), "-m", "ensurepip", "-q"], env=env, check=True,
                       timeout=300)
        install = subprocess.run([str(python), "-m", "pip", "install", "--no-deps", "-q",
                                  str(wheel)], env=env, capture_output=True, text=True,
                                 timeout=300)
    assert install.returncode == 0, install.stderr[-3000:]

    work = tmp_path / "elsewhere"
    work.mkdir()
    where = subprocess.run([str(python), "-c", "import hipdyn, hipdyn.model as m; "
                            "print(hipdyn.__file__); print(m.DEFAULT_URDF)"],
                           cwd=work, env=env, capture_output=True, text=True, timeout=120)
    assert where.returncode == 0, where.stderr
    module, urdf = where.stdout.split()
    assert Path(module).is_relative_to(prefix), "the venv's hipdyn, not the checkout's"
    assert Path(urdf).is_relative_to(prefix) and Path(urdf).is_file()

    out = work / "run"
    run = subprocess.run([str(prefix / "bin" / "hipdyn"), "run", "--no-wear", "--mc", "0.01",
                          "--friction", "none", "--out", str(out)], cwd=work, env=env,
                         capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr
    assert "Traceback" not in run.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["peak_contact_force_N"] == pytest.approx(3000.0, rel=0.02, abs=0)
    assert json.loads((out / "status.json").read_text())["state"] == "complete"
    # the gait data ship as well
    data = subprocess.run([str(python), "-c", "from hipdyn.resources import data_dir; "
                           "print(data_dir('gait_data'))"], cwd=work, env=env,
                          capture_output=True, text=True, timeout=120)
    assert Path(data.stdout.strip()).is_relative_to(prefix)
    assert (Path(data.stdout.strip()) / "iso14242-1.csv").is_file()
