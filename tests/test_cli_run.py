"""The main job's command line: a library run writes its figures and summary; bad input is a clear error."""
import json

from hgrbs_tools.cli import main


def test_run_library_writes_figures_and_summary(tmp_path):
    assert main(["run", "--library", "--stop", "0.6", "--skip", "0.1", "--out", str(tmp_path)]) == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["static_residual_N"] < 1e-6
    assert abs(summary["natural_frequencies_Hz"][1] - 86.66) < 0.1
    found = {ln["label"] for ln in summary["lines"]["gear1.theta"] if ln["present"]}
    assert {"f1", "f_t"} <= found
    # at this short record's 2 Hz resolution |f_t - f4| (35.8 Hz) lies within 2 bins of f2 (33.3 Hz): the
    # presence rule does not count a reading it cannot separate
    f2 = next(ln for ln in summary["lines"]["gear1.theta"] if ln["label"] == "f2")
    assert f2["present"] or f2["crossed"] == "|f_t-f4|"
    pngs = sorted(p.name for p in tmp_path.glob("*.png"))
    assert len(pngs) == 10 and all((tmp_path / p).stat().st_size > 10_000 for p in pngs)
    md = (tmp_path / "summary.md").read_text()
    assert md.startswith("# Reference case")
    # the one presence rule (the report's and the figures'), not "5 x the local floor"
    from hgrbs.analysis import PRESENCE_RULE
    assert PRESENCE_RULE in md and "5 x the local floor" not in md
    assert all(ln["present"] == (ln["ratio"] >= 10 and ln["level_db"] >= -40 and not ln["crossed"])
               or not ln["present"] for sig in summary["lines"].values() for ln in sig)


def test_bad_input_is_a_named_error_not_a_traceback(tmp_path, capsys):
    assert main(["run", "--library", "--set", "gear1.m=-3", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "gear1.m" in err and "-3.0" in err and "(0, inf)" in err and "Traceback" not in err


def test_input_series_columns_are_converted_to_the_fmu_units(tmp_path):
    """``hgrbs simulate --input``: a time column and a column per input, units in the header converted."""
    from types import SimpleNamespace as V

    import pytest
    from hgrbs.params import ParameterError
    from hgrbs_tools.hosts.fmpy_host import _plain, read_input_series
    fv = {"T_in": V(causality="input", unit="N.m"), "n_in": V(causality="input", unit="rpm"),
          "rho_1": V(causality="input", unit="m"), "mesh.F": V(causality="output", unit="N")}
    p = tmp_path / "series.csv"
    p.write_text("time,T_in [kN.m],n_in,rho_1 [mm]\n0,28.6,500,0\n0.5,30,600,0.1\n")
    s = read_input_series(p, fv)
    assert list(s.dtype.names) == ["time", "T_in", "n_in", "rho_1"]
    assert s["T_in"][1] == 30000.0 and s["n_in"][1] == 600.0 and abs(s["rho_1"][1] - 1e-4) < 1e-18
    p.write_text("time,mesh.F\n0,1\n")
    with pytest.raises(ParameterError, match="not an input") as ei:
        read_input_series(p, fv)
    assert "np.str_" not in _plain(ei.value)
    p.write_text("time,T_in [kg]\n0,1\n")
    with pytest.raises(ParameterError, match="convertible"):
        read_input_series(p, fv)
    assert _plain("x np.str_('bearing1.Q_max') y np.float64(2.5)") == "x bearing1.Q_max y 2.5"
