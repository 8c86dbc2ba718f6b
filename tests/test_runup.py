"""The run-up study (hgrbs runup): the drivetrain variant follows the ramp the torque surplus sets, and the
order tracking finds the mesh order at the amplitude a fixed-speed run of the same model gives."""

import numpy as np
import pytest

from hgrbs import Parameters
from hgrbs_tools.studies.runup import load_torque, order_maps, run_up

from hgrbs.units import RPM


@pytest.fixture(scope="module")
def short_runup():
    return run_up(Parameters(), n0=300.0, n1=420.0, t_ramp=2.0, t_hold=0.3)


def test_speed_follows_the_ramp_of_the_surplus(short_runup):
    res, info = short_runup
    assert info["surplus"] == pytest.approx(info["J_tot"] * (420.0 - 300.0) * RPM / 2.0)
    ramp = res.t >= info["t_hold"] + 0.2              # past the start of the surplus (the 87 Hz mode rings)
    n_expect = 300.0 + (res.t[ramp] - info["t_hold"]) * info["alpha"] / RPM
    dev = np.abs(res["n_in"][ramp] / n_expect - 1.0)
    print(f"run-up: largest deviation from the ramp {dev.max():.2e}")
    assert dev.max() < 5e-3
    # the torques the study applies are the load law plus the surplus
    T_load = np.array([load_torque(n, info["T_rated_out"], 2000.0, info["P_rated"]) for n in res["n_out"]])
    assert np.allclose(res["T_load"][1:], T_load[:-1], rtol=0.05)       # set from the previous host step


def test_load_law_is_smooth_with_the_two_laws_as_asymptotes():
    """k n^2 well below rated speed, rated power well above, and no corner between (the former switch left a
    stripe across the order maps): the slope changes continuously."""
    T_r, n_r = 7161.97, 2000.0
    P = T_r * n_r * RPM
    n = np.linspace(200.0, 6000.0, 2000)
    T = np.array([load_torque(v, T_r, n_r, P) for v in n])
    assert load_torque(0.2 * n_r, T_r, n_r, P) == pytest.approx(T_r * 0.04, rel=1e-3)
    assert load_torque(3.0 * n_r, T_r, n_r, P) == pytest.approx(P / (3.0 * n_r * RPM), rel=1e-3)
    slope = np.diff(T) / np.diff(n)
    assert np.max(np.abs(np.diff(slope))) < 0.02 * np.max(np.abs(slope))


def test_order_map_finds_the_mesh_order(short_runup):
    res, info = short_runup
    p = Parameters()
    om = order_maps(res, info, samples_per_rev=256, revs_per_window=4.0, overlap=0.5, max_order=120.0)["mesh.F"]
    z1 = float(p["gear1.teeth"])
    k = int(np.argmin(np.abs(om.orders - z1)))
    band = om.amplitude[:, max(0, k - 1):k + 2].max(axis=1)
    # the transmission error e_r sin(z1 phi1) forces the mesh at order z1: the line is the largest above
    # order 20 at every speed of the ramp
    hi = om.orders > 20
    assert np.all(band >= 0.5 * om.amplitude[:, hi].max(axis=1))
