"""The drivetrain components' physics without FMI (hgrbs.turbine): Cp curve, wind, controllers, energy."""
import math

import numpy as np
from scipy.integrate import trapezoid
import pytest

from hgrbs import ParameterError
from hgrbs import turbine as tb


def test_cp_curve_optimum_and_pitch():
    lam, cpm = tb.optimal_tsr()
    # Heier / Slootweg curve: Cp_max 0.48 at lambda 8.1 (published values), below Betz
    assert lam == pytest.approx(8.1, abs=0.05)
    assert cpm == pytest.approx(0.48, abs=0.005)
    assert cpm < 16 / 27
    assert tb.cp(lam, math.radians(10)) < 0.6 * cpm   # pitching sheds power
    assert tb.cp(lam, 0.0) > tb.cp(0.7 * lam, 0.0) and tb.cp(lam, 0.0) > tb.cp(1.3 * lam, 0.0)


def test_gust_shape():
    w = tb.Wind({"v_mean": 10.0, "i_ref": 0.0, "gust_V": 4.0, "gust_t0": 2.0, "gust_T": 10.5})
    assert w.speed(1.9) == 10.0 and w.speed(12.6) == 10.0
    assert w.speed(2.0 + 10.5 / 2) == pytest.approx(10.0 + 0.74 * 4.0, rel=1e-9)   # IEC EOG peak
    ts = np.linspace(2.0, 12.5, 2001)
    v = np.array([w.speed(t) for t in ts])
    assert v.min() < 10.0 - 0.5   # the dips before and after the peak
    assert ts[np.argmax(v)] == pytest.approx(2.0 + 5.25, abs=0.01)


def test_below_rated_settles_at_optimal_tip_speed_ratio():
    lam, _ = tb.optimal_tsr()
    r = tb.simulate_plain(120.0, 2e-3, wind={"v_mean": 8.0, "i_ref": 0.0}, rotor={"n_rotor0": 14.0})
    assert r["tsr"][0] < 0.85 * lam                    # starts well off the optimum
    assert r["tsr"][-1] == pytest.approx(lam, rel=2e-3)
    assert r["pitch"].max() == 0.0
    # steady state: the shaft torque reaches the gear stage through the upstream stages,
    # and balances the generator torque through the gear stage ratio
    assert r["T_in"][-1] == pytest.approx(4.0 * r["T_gen"][-1], rel=1e-3)
    assert r["n_in"][-1] == pytest.approx(20.0 * r["n_rotor"][-1], rel=1e-3)
    # and the generator receives the aerodynamic power less the upstream loss
    assert r["P_gen"][-1] == pytest.approx(0.97 * r["P_aero"][-1], rel=1e-3)


def test_above_rated_power_and_speed_hold():
    r = tb.simulate_plain(90.0, 2e-3, wind={"v_mean": 16.0, "i_ref": 0.0}, rotor={"n_rotor0": 24.0})
    last = r["t"] > 60.0
    assert np.all(np.abs(r["P_gen"][last] / 1.5e6 - 1.0) < 1e-3)
    assert np.all(np.abs(r["n_rotor"][last] / 25.0 - 1.0) < 5e-3)
    assert r["pitch"][last].min() > math.radians(5.0)
    # the aerodynamic power is shed by pitch to the rated power plus the upstream loss
    assert np.mean(r["P_aero"][last]) == pytest.approx(1.5e6 / 0.97, rel=5e-3)


def test_energy_balance_in_turbulence():
    """The rotor's kinetic energy, the shaft's strain energy and damping, the upstream loss, the stage's
    kinetic energy (rigid, RigidStage) and the generator's power account for the aerodynamic work."""
    r = tb.simulate_plain(300.0, 2e-3, wind={"v_mean": 9.0, "i_ref": 0.15, "seed": 3}, rotor={"n_rotor0": 19.0})
    t = r["t"]
    p = tb.check_params(tb.ROTOR_PARAMS, None, "Rotor")
    wr = r["n_rotor"] * tb.RPM
    dke = 0.5 * p["J_rotor"] * (wr[-1] ** 2 - wr[0] ** 2) + (r["E_stage"][-1] - r["E_stage"][0])
    e_aero = trapezoid(r["P_aero"], t)
    e_out = (trapezoid(r["P_gen"], t) + trapezoid(r["P_loss"], t) + trapezoid(r["P_damp"], t) + dke
             + (r["E_shaft"][-1] - r["E_shaft"][0]))
    assert r["v"].std() > 0.8                       # the run is turbulent
    assert e_out == pytest.approx(e_aero, rel=2e-3)


def test_the_rotor_holds_no_gearbox_side_inertia():
    """The loop is closed through the stage: J_hs is gone (the stage's input.J and load.J hold the upstream
    stages and the generator rotor), and the rotor reads the stage's speed."""
    assert "J_hs" not in {p.name for p in tb.ROTOR_PARAMS}
    with pytest.raises(ParameterError, match=r"Rotor\.J_hs.*input\.J"):
        tb.Rotor({"J_hs": 2.4e5})
    st = tb.RigidStage()
    assert st.J == pytest.approx(73.0 + 40.0 + 16.0 * (0.31 + 30.0))      # ~ the old J_hs / ratio_up^2
    r = tb.Rotor()
    r.initialize(11.0)
    o = r.outputs(11.0, r.n_in0())
    assert o["T_in"] == pytest.approx(0.97 * o["T_shaft"] / 20.0) and o["P_damp"] == 0.0


def test_generator_torque_law_continuous_at_rated():
    g = tb.Generator()
    w = g.w_rated
    assert g.torque(w * (1 - 1e-9)) == pytest.approx(g.torque(w * (1 + 1e-9)), rel=1e-6)
    assert g.torque(0.5 * w) == pytest.approx(g.k * (0.5 * w) ** 2)
    assert g.torque(1.2 * w) * 1.2 * w == pytest.approx(1.5e6)


@pytest.mark.parametrize("cls,name,value", [
    (tb.Wind, "i_ref", -0.1), (tb.Wind, "seed", 1.5), (tb.Rotor, "R", 0.0), (tb.Rotor, "eta_up", 1.2),
    (tb.Generator, "P_rated", float("nan")), (tb.Rotor, "no_such", 1.0)])
def test_bad_parameters_named(cls, name, value):
    with pytest.raises(ParameterError, match=name):
        cls({name: value})


# ---- the component tables (turbine/parameters.csv) ------------------------------------------------------
import csv  # noqa: E402
import os  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
from pathlib import Path  # noqa: E402

from hgrbs import Parameters  # noqa: E402

DT_CSV = Path(__file__).resolve().parents[1] / "fmu_src" / "hgrbs" / "turbine" / "parameters.csv"


def test_tables_are_the_data_file():
    rows = list(csv.DictReader(DT_CSV.open(encoding="utf-8")))
    tables = {"Wind": tb.WIND_PARAMS, "Rotor": tb.ROTOR_PARAMS, "Generator": tb.GENERATOR_PARAMS}
    assert [(r["component"], r["name"]) for r in rows] == [(c, p.name) for c, t in tables.items() for p in t]
    for r in rows:
        p = {q.name: q for q in tables[r["component"]]}[r["name"]]
        assert (p.kind, p.rule.text, p.unit, p.description) == (r["type"], r["range"], r["unit"], r["description"])
        assert p.default == float(r["default"]) and p.group == r["component"]
    assert isinstance({p.name: p for p in tb.WIND_PARAMS}["seed"].default, int)
    assert {p.name: p for p in tb.ROTOR_PARAMS}["eta_up"].rule.text == "(0, 1]"


def test_messages_name_component_variable_value_unit_and_range():
    with pytest.raises(ParameterError) as ei:
        tb.Rotor({"R": 0.0})
    assert str(ei.value) == "parameter 'Rotor.R' = 0.0 m is out of range; allowed: finite, in (0, inf)"
    with pytest.raises(ParameterError, match=r"^parameter 'Wind\.v_mean' = 60\.0 m/s is out of range; allowed: "
                                             r"finite, in \[0, 50\]$"):
        tb.Wind({"v_mean": 60.0})
    with pytest.raises(ParameterError, match=r"'Wind\.seed' = 1\.5 is not an integer"):
        tb.Wind({"seed": 1.5})


def test_import_runs_no_optimisation():
    code = ("import scipy.optimize\n"
            "def trap(*a, **k):\n"
            "    raise SystemExit('scipy.optimize.minimize_scalar called at import')\n"
            "scipy.optimize.minimize_scalar = trap\n"
            "import hgrbs.turbine as tb\n"
            "assert tb.GENERATOR_PARAMS[0].name == 'k_opt' and tb.GENERATOR_PARAMS[0].default > 0\n"
            "print('ok')\n")
    env = {**os.environ, "PYTHONPATH": str(Path(tb.__file__).resolve().parents[2])}
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=300)
    assert r.returncode == 0 and r.stdout.strip() == "ok", r.stderr


def test_k_opt_default_is_k_optimal():
    k = {p.name: p for p in tb.GENERATOR_PARAMS}["k_opt"].default
    assert k == pytest.approx(tb.k_optimal(), rel=1e-6)
    assert tb.Generator().k == k


def test_the_gear_ratio_belongs_to_the_gear_stage():
    assert "ratio_gs" not in {p.name for p in tb.ROTOR_PARAMS}
    with pytest.raises(ParameterError, match=r"Rotor\.ratio_gs.*gear stage"):
        tb.Rotor({"ratio_gs": 4.0})
    assert tb.stage_ratio() == Parameters().ratio == 4.0
    assert tb.Rotor().G == 20.0 * Parameters().ratio
    stage = Parameters({"gear2.teeth": 20})                       # z1/z2 = 5
    assert tb.Rotor(stage=stage).G == pytest.approx(100.0)
    assert tb.k_optimal(stage=stage) == pytest.approx(tb.k_optimal() * (4.0 / 5.0) ** 3, rel=1e-12)
    assert tb.k_optimal(stage={"gear2.teeth": 20}) == tb.k_optimal(stage=stage)
    r = tb.simulate_plain(2.0, 1e-3, wind={"v_mean": 8.0, "i_ref": 0.0}, rotor={"n_rotor0": 14.0}, stage=stage)
    assert r["n_filt"][0] == pytest.approx(14.0 * 20.0 * 5.0)
