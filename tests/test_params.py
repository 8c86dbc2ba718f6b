"""Parameters: defaults are Table 1 (parameters.csv), validation names the bad value, SSV round trips."""
import csv
import math
from pathlib import Path

import pytest

from hgrbs.params import NAMES, SPEC, Parameters, ParameterError
from hgrbs.ssv import SSVError, read_ssv, write_ssv

SHARED = Path(__file__).resolve().parents[1].parent / "shared" / "spec" / "parameters.csv"


# sha256 of the spec's reconstructed Table 1 (../shared/spec/parameters.csv) as this project adopted it
SPEC_SHA256 = "fdce435859f37f19be9d48e4fa3abb8b1c4391663ac97ada4352213f9440f574"


def test_shipped_table_is_the_shared_spec():
    """The package ships the spec's table unchanged (its hash recorded here, so a clone without ../shared
    checks it too); where ../shared is beside the clone, the spec's file must still be that table."""
    import hashlib
    shipped = (Path(__file__).resolve().parents[1] / "fmu_src" / "hgrbs" / "parameters.csv").read_bytes()
    assert hashlib.sha256(shipped).hexdigest() == SPEC_SHA256
    if SHARED.exists():
        assert hashlib.sha256(SHARED.read_bytes()).hexdigest() == SPEC_SHA256, "the shared spec changed: adopt it"


def test_defaults_equal_parameters_csv():
    p = Parameters()
    rows = list(csv.DictReader((Path(__file__).resolve().parents[1] / "fmu_src/hgrbs/parameters.csv").open()))
    assert [r["name"] for r in rows] == list(NAMES) == list(p)
    for r in rows:
        assert p[r["name"]] == pytest.approx(float(r["value"]), rel=0, abs=0)
        assert SPEC[r["name"]].unit == r["unit"]
    assert isinstance(p["gear1.teeth"], int) and isinstance(p["bearing3.N_b"], int)
    assert isinstance(p["gear1.m"], float)


@pytest.mark.parametrize("name,value,fragment", [
    ("gear1.m", -450.0, "(0, inf)"),
    ("gear2.J", 0.0, "(0, inf)"),
    ("mesh.k", float("nan"), "finite"),
    ("bearing1.K_c", float("inf"), "finite"),
    ("mesh.m_n", 0.0, "(0, inf)"),
    ("bearing2.c", -1.0, "[0, inf)"),
    ("shaft1.c_t", -0.1, "[0, inf)"),
    ("gear1.teeth", 2, "[3, 10000]"),
    ("gear2.teeth", 25.5, "integer"),
    ("bearing3.N_b", 1, "[3, 16]"),
    ("bearing1.axial_sense", 0, "{-1, 1}"),
    ("clearance_model", 2, "{0, 1}"),
    ("mesh.base_helix", -1, "{0, 1}"),
    ("bearing4.gamma_0", -1e-6, "[0, 0.001]"),
    ("rho_1", 2e-3, "[0, 0.001]"),
])
def test_bad_value_raises_named_error(name, value, fragment):
    with pytest.raises(ParameterError) as ei:
        Parameters({name: value})
    msg = str(ei.value)
    assert name in msg and repr(value) in msg and fragment in msg
    assert ei.value.name == name


def test_unknown_name_and_cross_check():
    with pytest.raises(ParameterError, match="gear3.m"):
        Parameters({"gear3.m": 1.0})
    with pytest.raises(ParameterError, match="bearing1.d_m"):
        Parameters({"bearing1.d_m": 0.03})


def test_ssv_round_trip(tmp_path):
    p = Parameters({"n_in": 700.0, "bearing2.gamma_0": 1e-4, "clearance_model": 1})
    path = p.to_ssv(tmp_path / "p.ssv")
    assert Parameters.from_ssv(path) == p


def test_ssv_units_are_converted_once_at_the_edge(tmp_path):
    # n_in given in rad/s and gamma_0 in mm (defined in the file's own Units): converted to rpm and m.
    path = write_ssv(tmp_path / "u.ssv", {"n_in": (2 * math.pi * 700 / 60, "rad/s", "Real")})
    text = path.read_text().replace('<ssv:Parameters>', '<ssv:Parameters><ssv:Parameter name="bearing1.gamma_0">'
                                    '<ssv:Real value="0.1" unit="mm"/></ssv:Parameter>')
    text = text.replace('</ssv:Units>', '<ssc:Unit name="mm"><ssc:BaseUnit m="1" factor="0.001"/></ssc:Unit>'
                        '</ssv:Units>')
    path.write_text(text)
    p = Parameters.from_ssv(path)
    assert p["n_in"] == pytest.approx(700.0, rel=1e-12)
    assert p["bearing1.gamma_0"] == pytest.approx(1e-4, rel=1e-12)


def test_ssv_wrong_dimension_is_an_error(tmp_path):
    path = write_ssv(tmp_path / "bad.ssv", {"gear1.m": (450.0, "N.m", "Real")})
    with pytest.raises(ParameterError, match=r"gear1\.m.*N\.m.*another dimension"):
        Parameters.from_ssv(path)


def test_ssv_malformed_is_an_error(tmp_path):
    bad = tmp_path / "broken.ssv"
    bad.write_text("<ssv:ParameterSet")
    with pytest.raises(SSVError, match="broken.ssv"):
        read_ssv(bad)


def test_derived_frequencies_match_the_paper():
    f = Parameters().frequencies(500.0)
    assert f["f1"] == pytest.approx(8.333, abs=1e-3)
    assert f["f2"] == pytest.approx(33.33, abs=1e-2)
    assert f["f_m"] == pytest.approx(833.3, abs=0.1)
    assert f["f_t"] == pytest.approx(159.15, abs=0.01)
    assert f["f3"] == pytest.approx(52.0, abs=0.05)
    assert f["f4"] == pytest.approx(195.0, abs=0.1)


def test_ssv_string_values_pass_through(tmp_path):
    path = write_ssv(tmp_path / "s.ssv", {"n_in": (600.0, "rpm", "Real")})
    path.write_text(path.read_text().replace(
        '<ssv:Parameters>', '<ssv:Parameters><ssv:Parameter name="solver.method"><ssv:String value="DP5"/>'
        '</ssv:Parameter>'))
    vals = read_ssv(path)
    assert vals["solver.method"] == ("DP5", "") and vals["n_in"] == (600.0, "rpm")
    with pytest.raises(ParameterError, match="solver.method"):     # not a model parameter
        Parameters.from_ssv(path)
    assert Parameters.from_ssv(path, strict=False)["n_in"] == 600.0


# ---- the rules table (rules.csv) ---------------------------------------------------------------------------
from hgrbs import params as P  # noqa: E402
from hgrbs.model import METHODS, SolverSettings, check_inputs  # noqa: E402

PKG = Path(__file__).resolve().parents[1] / "fmu_src" / "hgrbs"


def _rows(name):
    return list(csv.DictReader((PKG / name).open(encoding="utf-8")))


def test_every_parameter_has_exactly_one_rule_row_and_vice_versa():
    params = [r["name"] for r in _rows("parameters.csv")]
    model_rules = [r["name"] for r in _rows("rules.csv") if r["group"] == "model"]
    assert sorted(params) == sorted(model_rules)
    assert len(set(model_rules)) == len(model_rules)
    for r in _rows("rules.csv"):
        assert r["type"] in ("Real", "Integer", "String") and r["range"].strip(), r["name"]
        if r["group"] == "model":          # parameters.csv owns default, unit and description
            assert not (r["default"] or r["unit"] or r["description"]), r["name"]
        else:
            assert r["group"] == "setting" and r["description"], r["name"]


def test_settings_rows_and_derived_constants():
    assert [s.name for s in P.SETTINGS] == ["n_max", "solver.method", "solver.h", "solver.rtol", "solver.atol",
                                            "solver.hmax", "solver.ramp", "life.online"]
    assert P.N_MAX == 3000.0 and P.SETTING["n_max"].unit == "rpm" and P.SETTING["n_max"].rule.text == "(0, inf)"
    assert P.SOLVER_METHODS == METHODS == ("RK4", "DP5") and P.SETTING["solver.method"].default == "RK4"
    assert P.DEFAULT_H == 0.0 and P.SETTING["solver.h"].unit == "s"        # 0: the automatic step
    assert P.SETTING["solver.h"].rule.text == "[0, 0.001]"
    assert P.SETTING["solver.ramp"].default == 0.2 and P.SETTING["solver.ramp"].rule.text == "[0, inf)"   # clean start on
    s = SolverSettings()
    assert (s.method, s.h, s.rtol, s.atol, s.hmax, s.ramp) == tuple(
        P.SETTING[f"solver.{k}"].default for k in ("method", "h", "rtol", "atol", "hmax", "ramp"))
    assert SolverSettings.RULES["h"] is P.SETTING["solver.h"].rule
    # the settings are not model parameters
    assert not set(P.SETTING) & set(NAMES)
    with pytest.raises(ParameterError, match="n_max.*setting"):
        Parameters({"n_max": 4000.0})


@pytest.mark.parametrize("name,kind,text", [
    ("mesh.k", "Real", "(0, inf)"), ("mesh.c", "Real", "[0, inf)"), ("T_in", "Real", "(-inf, inf)"),
    ("n_in", "Real", "[0, n_max]"), ("rho_1", "Real", "[0, 0.001]"), ("gear1.teeth", "Integer", "[3, 10000]"),
    ("bearing2.N_b", "Integer", "[3, 16]"), ("bearing1.axial_sense", "Integer", "{-1, 1}"),
    ("clearance_model", "Integer", "{0, 1}"), ("mesh.alpha_n", "Real", "(0, pi/2)"),
    ("mesh.beta", "Real", "[0, pi/3]"), ("bearing3.f_i", "Real", "(0.5, 1]"), ("bearing4.d_m", "Real", "(0, inf)")])
def test_known_ranges_come_from_the_table(name, kind, text):
    s = SPEC[name]
    assert s.kind == kind and s.rule.text == text


def test_rule_is_read_from_the_table_not_the_name(tmp_path):
    rules = (PKG / "rules.csv").read_text(encoding="utf-8")
    edited = rules.replace('mesh.k,model,Real,"(0, inf)"', 'mesh.k,model,Real,"[1e9, 1e10]"')
    edited = edited.replace('gear1.m,model,Real,"(0, inf)"', 'gear1.m,model,Integer,"{450, 500}"')
    assert edited != rules
    path = tmp_path / "rules.csv"
    path.write_text(edited, encoding="utf-8")
    specs, settings = P.load_specs(PKG / "parameters.csv", path)
    by = {s.name: s for s in specs}
    assert (by["mesh.k"].rule.lo, by["mesh.k"].rule.hi, by["mesh.k"].rule.lo_open) == (1e9, 1e10, False)
    assert by["gear1.m"].kind == "Integer" and by["gear1.m"].rule.allowed == (450, 500)
    assert by["gear1.m"].default == 450 and isinstance(by["gear1.m"].default, int)
    with pytest.raises(ParameterError, match=r"mesh\.k' = 100000000\.0 N/m .*\[1000000000, 10000000000\]"):
        P.check_spec(by["mesh.k"], 1e8)
    assert [s.name for s in settings] == [s.name for s in P.SETTINGS]


def test_a_missing_or_extra_rule_row_is_an_error(tmp_path):
    lines = (PKG / "rules.csv").read_text(encoding="utf-8").splitlines(keepends=True)
    missing = tmp_path / "missing.csv"
    missing.write_text("".join(l for l in lines if not l.startswith("mesh.c,")), encoding="utf-8")
    with pytest.raises(ValueError, match="mesh.c"):
        P.load_specs(PKG / "parameters.csv", missing)
    extra = tmp_path / "extra.csv"
    extra.write_text("".join(lines) + 'gear3.m,model,Real,"(0, inf)",,,\n', encoding="utf-8")
    with pytest.raises(ValueError, match="gear3.m"):
        P.load_specs(PKG / "parameters.csv", extra)
    bad = tmp_path / "bad.csv"
    bad.write_text("".join(lines).replace('"(0, inf)"', '"0 .. inf"', 1), encoding="utf-8")
    with pytest.raises(ValueError, match="interval"):
        P.load_specs(PKG / "parameters.csv", bad)
    dangling = tmp_path / "dangling.csv"
    dangling.write_text("".join(lines).replace("[0, n_max]", "[0, n_top]"), encoding="utf-8")
    with pytest.raises(ValueError, match="n_top"):
        P.load_specs(PKG / "parameters.csv", dangling)


@pytest.mark.parametrize("text,kind,value,ok", [
    ("(0, pi/2)", "Real", 1.5, True), ("(0, pi/2)", "Real", math.pi / 2, False), ("[0, 1e-3]", "Real", 1e-3, True),
    ("(0, 1]", "Real", 0.0, False), ("(-inf, inf)", "Real", math.inf, False), ("{-1, 1}", "Integer", 0, False),
    ("{RK4, DP5}", "String", "DP5", True), ("{RK4, DP5}", "String", "rk4", False)])
def test_range_notation(text, kind, value, ok):
    assert P.parse_range(text, kind).ok(value) is ok


def test_messages_name_variable_value_unit_and_range():
    with pytest.raises(ParameterError) as ei:
        P.check_value("mesh.k", -1.0)
    assert str(ei.value) == "parameter 'mesh.k' = -1.0 N/m is out of range; allowed: finite, in (0, inf)"
    with pytest.raises(ParameterError) as ei:
        P.check_value("n_in", 3500.0)
    assert str(ei.value) == ("input 'n_in' = 3500.0 rpm is out of range; allowed: finite, in [0, 3000] "
                             "(n_max = 3000 rpm)")
    assert (ei.value.name, ei.value.value, ei.value.unit, ei.value.causality) == ("n_in", 3500.0, "rpm", "input")
    with pytest.raises(ParameterError, match=r"^parameter 'solver\.h' = 0\.002 s is out of range; allowed: "
                                             r"finite, in \[0, 0\.001\]$"):
        P.check_value("solver.h", 2e-3)
    with pytest.raises(ParameterError, match=r"^parameter 'solver\.method' = 'Euler' is not allowed; allowed: "
                                             r"one of \{RK4, DP5\}$"):
        SolverSettings(method="Euler")
    with pytest.raises(ParameterError, match=r"^input 'rho_2' = 0\.002 m is out of range"):
        P.check_value("rho_2", 2e-3)
    with pytest.raises(ParameterError, match=r"'bearing1\.d_m' = 0\.03 m is not larger than the ball diameter; "
                                             r"allowed: greater than bearing1\.d_b = 0\.033338 m"):
        Parameters({"bearing1.d_m": 0.03})
    assert P.check_value("bearing1.d_m", 0.03) == 0.03      # a combination rule: checked by Parameters
    with pytest.raises(ParameterError, match="not finite"):
        P.check_value("T_in", math.nan)


def test_n_in_against_a_custom_n_max():
    assert P.check_value("n_in", 3500.0, {"n_max": 4000.0}) == 3500.0
    with pytest.raises(ParameterError, match=r"\[0, 2000\] \(n_max = 2000 rpm\)"):
        P.check_value("n_in", 2500.0, {"n_max": 2000.0})
    import numpy as np
    check_inputs(np.array([1e4, 3500.0, 0.0, 0.0]), n_max=4000.0)
    with pytest.raises(ParameterError) as ei:
        check_inputs(np.array([1e4, 2500.0, 0.0, 0.0]), n_max=2000.0)
    assert str(ei.value) == ("input 'n_in' = 2500.0 rpm is out of range; allowed: finite, in [0, 2000] "
                             "(n_max = 2000 rpm)")
    with pytest.raises(ParameterError, match="n_in"):
        check_inputs([0.0, 3000.5, 0.0, 0.0])         # default n_max


def test_the_ball_and_pitch_diameters_are_checked_together():
    p = Parameters({"bearing1.d_b": 0.01, "bearing1.d_m": 0.02})      # smaller ball, smaller pitch circle
    assert p["bearing1.d_m"] == 0.02
    with pytest.raises(ParameterError, match="bearing1.d_m"):
        Parameters({"bearing1.d_b": 0.05, "bearing1.d_m": 0.05})


def test_ssv_may_set_a_setting_with_a_unit(tmp_path):
    path = write_ssv(tmp_path / "s.ssv", {"n_in": (600.0, "rpm", "Real")})
    path.write_text(path.read_text().replace(
        '<ssv:Parameters>', '<ssv:Parameters><ssv:Parameter name="solver.h"><ssv:Real value="0.01" unit="ms"/>'
        '</ssv:Parameter>').replace('</ssv:Units>', '<ssc:Unit name="ms"><ssc:BaseUnit s="1" factor="0.001"/>'
                                   '</ssc:Unit></ssv:Units>'))
    vals = read_ssv(path, P.EXPECTED_UNITS)
    assert vals["solver.h"][1] == "s" and vals["solver.h"][0] == pytest.approx(1e-5, rel=1e-12)
    assert P.check_value("solver.h", vals["solver.h"][0]) == pytest.approx(1e-5)
