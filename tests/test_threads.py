"""How many threads the force tables use: HIPDYN_THREADS, the CPUs, the tasks."""

import subprocess
import sys

import pytest

from hipdyn.errors import CaseError
from hipdyn.threads import MAX_THREADS, THREADS_ENV, available_cpus, solve_threads


def test_the_count_is_the_cpus_capped_by_the_tasks(monkeypatch):
    monkeypatch.delenv(THREADS_ENV, raising=False)
    assert solve_threads(1000) == min(available_cpus(), MAX_THREADS)
    assert solve_threads(1) == 1


def test_the_environment_sets_the_count(monkeypatch):
    monkeypatch.setenv(THREADS_ENV, " 3 ")
    assert solve_threads(25) == 3
    assert solve_threads(2) == 2
    monkeypatch.setenv(THREADS_ENV, "1")
    assert solve_threads(25) == 1


@pytest.mark.parametrize("text", ["0", "-2", "two", "1.5"])
def test_a_bad_count_is_refused_with_its_name(monkeypatch, text):
    monkeypatch.setenv(THREADS_ENV, text)
    with pytest.raises(CaseError, match=f"{THREADS_ENV}={text!r}"):
        solve_threads(4)


def test_the_cli_refuses_a_bad_count_before_any_work(tmp_path):
    env = {"HIPDYN_THREADS": "zero", "PATH": "/usr/bin:/bin"}
    out = tmp_path / "run"
    res = subprocess.run([sys.executable, "-c", "import sys; from hipdyn.cli import main; "
                          "sys.exit(main())", "run", "--out", str(out)], env=env,
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and "HIPDYN_THREADS='zero'" in lines[0], res.stderr
    assert "Traceback" not in res.stderr
    assert not out.exists()
