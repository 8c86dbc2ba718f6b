"""Parameters: defaults are Table 1 (parameters.csv), validation names the bad value, SSV round trips."""
import csv
import math
from pathlib import Path

import pytest

from hgrbs.params import NAMES, SPEC, Parameters, ParameterError
from hgrbs.ssv import SSVError, read_ssv, write_ssv

SHARED = Path(__file__).resolve().parents[1].parent / "shared" / "spec" / "parameters.csv"


def test_shipped_table_is_the_shared_spec():
    shipped = (Path(__file__).resolve().parents[1] / "fmu_src" / "hgrbs" / "parameters.csv").read_text()
    if not SHARED.exists():
        pytest.skip(f"shared spec not found at {SHARED}")
    assert shipped == SHARED.read_text()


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
