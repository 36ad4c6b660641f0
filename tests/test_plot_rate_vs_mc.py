"""examples/plot_rate_vs_mc.py: the long-horizon rate plot of the docs."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pandas as pd

ROOT = Path(__file__).resolve().parents[1]


def _script():
    spec = importlib.util.spec_from_file_location("plot_rate_vs_mc",
                                                  ROOT / "examples" / "plot_rate_vs_mc.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _history(folder: Path, rates) -> None:
    folder.mkdir()
    n = len(rates)
    pd.DataFrame({"Mc": [0.5 * (k + 1) for k in range(n)], "interval_Mc": [0.5] * n,
                  "dynamics_rerun": [1] + [0] * (n - 1),
                  "linear_rate_cup_um_per_Mc": rates, "linear_rate_head_um_per_Mc": rates,
                  "volumetric_rate_cup_mm3_per_Mc": [0.06] * n,
                  "volumetric_rate_head_mm3_per_Mc": [0.06] * n}).to_csv(
        folder / "wear_history.csv", index=False)


def test_plot_reads_histories_and_sums_the_volumetric_rate(tmp_path):
    mod = _script()
    _history(tmp_path / "a", [3.0, 2.0, 1.5])
    h = mod.read_history(tmp_path / "a")
    assert list(h["volumetric_rate_total_mm3_per_Mc"]) == [0.12, 0.12, 0.12]
    _history(tmp_path / "b", [2.5, 2.0, 1.8])
    out = tmp_path / "rate.png"
    assert mod.main([str(tmp_path / "a"), str(tmp_path / "b"), "--out", str(out)]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_a_run_without_history_is_one_line_and_exit_2(tmp_path, capsys):
    mod = _script()
    (tmp_path / "empty").mkdir()
    assert mod.main([str(tmp_path / "empty"), "--out", str(tmp_path / "x.png")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "wear_history.csv" in err
    assert not (tmp_path / "x.png").exists()
    assert mod.main([str(tmp_path / "empty"), "--labels", "a", "b"]) == 2
