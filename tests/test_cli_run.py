"""The main job's command line: a library run writes its figures and summary; bad input is a clear error."""
import json

from hgrbs_tools.cli import main


def test_run_library_writes_figures_and_summary(tmp_path):
    assert main(["run", "--library", "--stop", "0.6", "--skip", "0.1", "--out", str(tmp_path)]) == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["static_residual_N"] < 1e-6
    assert abs(summary["natural_frequencies_Hz"][1] - 86.66) < 0.1
    found = {ln["label"] for ln in summary["lines"]["gear1.theta"] if ln["present"]}
    assert {"f1", "f2", "f_t"} <= found
    pngs = sorted(p.name for p in tmp_path.glob("*.png"))
    assert len(pngs) == 10 and all((tmp_path / p).stat().st_size > 10_000 for p in pngs)
    assert (tmp_path / "summary.md").read_text().startswith("# Reference case")


def test_bad_input_is_a_named_error_not_a_traceback(tmp_path, capsys):
    assert main(["run", "--library", "--set", "gear1.m=-3", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "gear1.m" in err and "-3.0" in err and "(0, inf)" in err and "Traceback" not in err
