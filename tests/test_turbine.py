"""The reference turbine (ssp/Drivetrain/turbine.yaml) and the ROSCO files tuned for it (ssp/Drivetrain/rosco/).

Every value has a source; the derived values hold (the upstream ratio puts the stage at 500 r/min at rated rotor
speed, the rotor inertia is the stated estimate); the committed DISCON.IN carries this turbine (its speeds,
torque, radius, inertia, gearbox ratio); its rotor performance file is the published table, read back by
rosco.toolbox's own reader; the rated wind speed found on the table gives rated power.
"""
import math
import re

import numpy as np
import pytest

pytest.importorskip("rosco", reason="rosco (NREL ROSCO and its toolbox) is not installed")

from hgrbs import Parameters  # noqa: E402
from hgrbs_tools.turbine import definition as tu  # noqa: E402


@pytest.fixture(scope="module")
def t():
    return tu.read_turbine()


def discon_values(path):
    out = {}
    for line in path.read_text().splitlines():
        m = re.match(r"^\s*(\S+(?:\s+\S+)*?)\s+!\s*(\w+)", line)
        if m:
            out[m.group(2)] = m.group(1)
    return out


def test_every_value_has_a_source(t, tmp_path):
    assert len(t["sources"]) >= 25
    assert all(len(s) > 3 for s in t["sources"].values())
    bad = tmp_path / "turbine.yaml"
    bad.write_text(tu.TURBINE_YAML.read_text().replace('source: "[WP] TipRad"', 'source: ""'))
    with pytest.raises(ValueError, match="rotor_radius"):
        tu.read_turbine(bad)


def test_derived_values(t):
    # rated rotor speed x upstream ratio = the stage's rated input speed (500 r/min at 1.5 MW, the paper's)
    assert t["rated_rotor_speed"] * t["ratio_up"] == pytest.approx(t["stage_input_speed_rated"], rel=2e-6)
    assert t["rated_rotor_speed"] == pytest.approx(1800.0 / 87.965, rel=1e-5)
    R = t["rotor_radius"]
    J = t["hub_inertia"] + 3 * t["blade_mass"] * (t["blade_radius_of_gyration"] * R) ** 2
    assert t["rotor_inertia"] == pytest.approx(J, rel=1e-3)
    assert t["v_ref"] == 42.5 and t["i_ref"] == 0.16 and t["iec_class"] == "IIA"


def test_discon_in_is_this_turbine(t):
    d = discon_values(tu.ROSCO_DIR / tu.DISCON_IN)
    Ng = tu.gearbox_ratio(t, Parameters().ratio)
    w = t["rated_rotor_speed_rad_s"]
    assert float(d["PC_RefSpd"]) == pytest.approx(w * Ng, rel=1e-6)
    assert float(d["VS_RtPwr"]) == t["rated_power"]
    assert float(d["VS_RtTq"]) == pytest.approx(t["rated_power"] / (t["generator_efficiency"] * w * Ng), rel=1e-5)
    assert float(d["WE_BladeRadius"]) == t["rotor_radius"]
    assert float(d["WE_GearboxRatio"]) == pytest.approx(Ng, rel=1e-3)      # rosco writes it to 0.1
    assert float(d["WE_Jtot"]) == pytest.approx(t["rotor_inertia"] + t["generator_inertia"] * Ng ** 2, rel=1e-6)
    assert float(d["VS_GenEff"]) == pytest.approx(100 * t["generator_efficiency"])
    assert int(d["Ext_Interface"]) == 0
    assert d["PerfFileName"].strip('"') == tu.PERF_TXT


def test_rotor_performance_is_the_published_table_continued(t):
    """ROSCO's Cp_Ct_Cq.txt is the turbine's table: NREL's published 30 x 30 (tip-speed ratio 2..12, pitch
    -5..30 deg) untouched, continued to 89 deg and down to a ratio of 0.97 by the BEM surface."""
    from rosco.toolbox.utilities import load_from_txt
    src = tu.rotor_performance(t)
    import contextlib, io
    with contextlib.redirect_stdout(io.StringIO()):
        written = load_from_txt(str(tu.ROSCO_DIR / tu.PERF_TXT))
    for a, b in zip(src, written):
        np.testing.assert_allclose(b, a, rtol=2e-3, atol=1e-6)     # rosco writes 4-6 digits
    p, tsr, cp, ct, cq = src
    pub = tu.published_performance(t)
    assert pub[2].shape == (30, 30) and cp.shape == (len(tsr), len(p)) == (33, 79)
    np.testing.assert_array_equal(p[:30], pub[0])
    np.testing.assert_array_equal(tsr[3:], pub[1])
    for a, b in zip((cp, ct, cq), pub[2:]):
        np.testing.assert_array_equal(a[3:, :30], b)                # NREL's numbers wherever NREL gives one
    assert np.degrees(p[-1]) == pytest.approx(89.14, abs=0.01) and tsr[0] == pytest.approx(0.9655, abs=1e-4)
    np.testing.assert_allclose(cq[:, 30:], cp[:, 30:] / tsr[:, None], rtol=1e-12)
    assert cp.max() == pytest.approx(0.4767, abs=1e-4)


def test_bem_surface_reproduces_nrel_table_and_feathers(t):
    """The BEM surface (hgrbs_tools.turbine.bem: CCBlade on NREL's blade and polars, committed) is an independent
    computation of NREL's table: on the 900 points they share it agrees to 0.0075 rms in Cp (0.034 at worst,
    at a ratio of 12 and 17 deg, Cp -1.26), to 0.0065 on the 30 deg edge where the continuation starts.  Past
    30 deg the rotor feathers: at every ratio >= 2 Cp falls with pitch and turns negative by 60 deg; and the
    table now holds rated power at rated speed in the gusts a class-A 24 m/s record reaches (to 37 m/s),
    which NREL's 30 deg could not (it ends at 28.1 m/s)."""
    from hgrbs_tools.turbine import bem
    from rosco.toolbox.turbine import RotorPerformance
    b_tsr, b_pitch, b_cp, b_ct = bem.read(t["path"].parent / t["rotor_performance"]["extension"]["file"])
    p, tsr, cp, ct, cq = tu.published_performance(t)
    d = b_cp[3:, :30] - cp
    print(f"\nBEM vs NREL's table: Cp rms {np.sqrt((d ** 2).mean()):.4f}, max {np.abs(d).max():.4f}, "
          f"30 deg edge {np.abs(d[:, -1]).max():.4f}; Ct rms {np.sqrt(((b_ct[3:, :30] - ct) ** 2).mean()):.4f}")
    assert np.sqrt((d ** 2).mean()) < 0.0080 and np.abs(d).max() < 0.035 and np.abs(d[:, -1]).max() < 0.0070
    assert np.sqrt(((b_ct[3:, :30] - ct) ** 2).mean()) < 0.0075
    X = tu.rotor_performance(t)
    past = X[2][3:, 29:]                                            # ratio >= 2, from 30 deg on
    assert (np.diff(past, axis=1) < 1e-4).all()
    assert (past[:, -1] < 0).all() and (X[2][3:, np.degrees(X[0]) > 60] < 0).all()
    R, w = t["rotor_radius"], t["rated_rotor_speed_rad_s"]
    eta = t["eta_up"] * t["generator_efficiency"]
    need = lambda v: t["rated_power"] / (eta * 0.5 * t["rho_air"] * math.pi * R * R * v ** 3)   # Cp for rated power
    old, new = RotorPerformance(cp, p, tsr), RotorPerformance(X[2], X[0], X[1])
    lowest = lambda rp, v: float(rp.interp_surface(rp.pitch_initial_rad[-1], w * R / v))        # at the last pitch
    assert lowest(old, 28.0) < need(28.0) and lowest(old, 28.5) > need(28.5)     # NREL's edge: ~28.1 m/s
    for v in (30.0, 33.0, 37.0):
        grid = np.radians(np.arange(30.0, 60.0, 0.25))
        c = np.array([float(new.interp_surface(b, w * R / v)) for b in grid])
        assert (c < need(v)).any(), v                                        # some pitch below 60 deg holds it


def test_rated_wind_gives_rated_power(t):
    from rosco.toolbox.turbine import RotorPerformance
    v = tu.rated_wind_speed(t)
    p, tsr, cp, _, _ = tu.rotor_performance(t)
    rp = RotorPerformance(cp, p, tsr)
    R, w = t["rotor_radius"], t["rated_rotor_speed_rad_s"]
    P = 0.5 * t["rho_air"] * math.pi * R ** 2 * v ** 3 * rp.interp_surface(rp.pitch_opt, w * R / v) \
        * t["eta_up"] * t["generator_efficiency"]
    assert P == pytest.approx(t["rated_power"], rel=1e-5)
    assert 11.0 < v < 13.0
    # the yaml's tuning input carries it
    import yaml
    ty = yaml.safe_load((tu.ROSCO_DIR / tu.TUNING_YAML).read_text())
    assert ty["turbine_params"]["v_rated"] == pytest.approx(v, abs=1e-4)


def test_rotor_table_equals_rosco_interpolation(t):
    """The physics rotor's compiled Cp lookup (cp_model 1: bilinear on the bicubic spline refined 8x) equals
    rosco.toolbox's RotorPerformance.interp_surface (the interpolation rosco.toolbox.sim.Sim uses) to 2e-4 of
    Cp over the operating range, and its packaged table is the turbine's (hgrbs_tools.turbine.definition regenerates it)."""
    from rosco.toolbox.turbine import RotorPerformance
    from hgrbs import turbine as tb
    from hgrbs.turbine.rotor_model import read_table, rotor_cp
    p, tsr, cp, _, _ = tu.rotor_performance(t)
    pp, tt, cc = read_table()
    np.testing.assert_array_equal(pp, p)
    np.testing.assert_array_equal(tt, tsr)
    np.testing.assert_array_equal(cc, cp)
    rp = RotorPerformance(cp, p, tsr)
    r = tb.Rotor({"cp_model": 1})
    rng = np.random.default_rng(4)
    lam = rng.uniform(3.0, 11.5, 300)
    beta = rng.uniform(0.0, np.radians(25.0), 300)
    ours = np.array([rotor_cp(a, b, r.P) for a, b in zip(lam, beta)])
    theirs = np.array([float(np.clip(rp.interp_surface(b, a), 0.0, None)) for a, b in zip(lam, beta)])
    err = np.abs(ours - theirs).max()
    print(f"\ncompiled table lookup vs rosco interp_surface: max |dCp| = {err:.2e} over 300 points")
    assert err < 2e-4
    # at the optimum the table's maximum, not Heier's
    assert rotor_cp(rp.TSR_opt, rp.pitch_opt, r.P) == pytest.approx(rp.max, abs=2e-4)


def test_rotor_pitch_follows_the_demand_through_the_actuator():
    from hgrbs import turbine as tb
    r = tb.Rotor({"cp_model": 1, "pitch_source": 1, "n_rotor0": 20.0, "pitch0": 0.05, "R": 35.0})
    r.initialize(12.0)
    dx = r.rhs(r.x, 12.0, 400.0, pitch_demand=0.06)
    assert dx[2] == pytest.approx((0.06 - 0.05) / r.p["pitch_tau"], rel=1e-12)   # first order, below the rate limit
    assert dx[3] == 0.0                                                        # no integrator of its own
    dx = r.rhs(r.x, 12.0, 400.0, pitch_demand=0.5)
    assert dx[2] == pytest.approx(r.p["pitch_rate"], rel=1e-12)                # rate limited


def test_off_the_table_cp_is_extrapolated_in_tsr_counted_and_reported_once():
    """A turbulent lull takes the tip-speed ratio past the table's 12: Cp goes on linearly from the table's
    last cell (per pitch), stays >= 0, and the rotor counts the time off the table and reports it once."""
    from hgrbs import turbine as tb
    from hgrbs.turbine.rotor_model import cp_grid, cp_table
    r = tb.Rotor({"cp_model": 1, "pitch_source": 1, "n_rotor0": 20.0, "R": 35.0})
    r.initialize(10.0)
    fp, ft, g = cp_grid()
    for beta in (0.0, 0.05, 0.2):
        j = int(np.searchsorted(fp, beta, side="right") - 1)
        fx = (beta - fp[j]) / (fp[j + 1] - fp[j])
        edge = (1 - fx) * g[-2:, j] + fx * g[-2:, j + 1]            # Cp at the last two tsr of the grid
        slope = (edge[1] - edge[0]) / (ft[-1] - ft[-2])
        for lam in (12.5, 14.0):
            want = max(0.0, edge[1] + slope * (lam - ft[-1]))
            assert cp_table(lam, beta, r.P) == pytest.approx(want, abs=1e-12), (beta, lam)
        assert cp_table(ft[-1], beta, r.P) == pytest.approx(max(0.0, edge[1]), abs=1e-12)   # continuous
    assert cp_table(40.0, 0.0, r.P) == 0.0                                   # the rotor idles far off the table
    assert r.off_table(10.0) is None and r.t_off_table == 0.0
    r.x[0] = 60.0 * tb.RPM                                                   # tsr 22 at 10 m/s
    assert "off the rotor table" in r.off_table(10.0) and "21.99" in r.off_table(10.0)
    for k in range(3):
        r.advance(0.01 * k, 0.01, 10.0, 400.0, pitch_demand=0.0)
    assert r.t_off_table == pytest.approx(0.03, rel=1e-12)
    msg = r.take_table_warning()
    assert msg.startswith("at t = 0 s:") and r.take_table_warning() is None      # once
    r.initialize(10.0)
    assert r.t_off_table == 0.0


def test_pitch_loop_is_scheduled_stabilising_and_peak_shaving_is_on(t):
    """The committed DISCON.IN: every PC_GS_KP and PC_GS_KI entry of the stabilising sign (negative: more speed,
    more pitch) over the whole schedule, the pitch loop's bandwidth scheduled with the wind (turbine.yaml's
    U_pc / omega_pc), peak shaving on (a minimum pitch above 0 near rated) as ROSCO's reference tunings."""
    d = discon_values(tu.ROSCO_DIR / tu.DISCON_IN)
    kp = [float(x) for x in d["PC_GS_KP"].split()]
    ki = [float(x) for x in d["PC_GS_KI"].split()]
    assert len(kp) == len(ki) == int(d["PC_GS_n"]) == 30
    assert max(kp) < 0.0 and max(ki) < 0.0
    c = t["controller"]
    assert len(c["U_pc"]) == len(c["omega_pc"]) >= 2 and c["omega_pc"] == sorted(c["omega_pc"])
    assert int(d["PS_Mode"]) == 1 and c["ps_percent"] == 0.8
    assert max(float(x) for x in d["PS_BldPitchMin"].split()) > 0.01
    assert float(d["WE_Jtot"]) == pytest.approx(2.9538e6 + 56.442 * tu.gearbox_ratio(t) ** 2, rel=1e-6)
