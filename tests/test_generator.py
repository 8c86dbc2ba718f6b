"""The generator (hgrbs.turbine.Generator): the air-gap torque follows the controller's demand through a
first-order lag (exact update: the same response at any step), electrical power at the stated efficiency, the
generator's own law unchanged when no lag is asked."""
import math

import numpy as np
import pytest

from hgrbs import ParameterError
from hgrbs import turbine as tb


def _run(g, T_d, n_gen, dt_, t_end):
    out = []
    for k in range(int(round(t_end / dt_))):
        g.advance(dt_, n_gen, T_d(k * dt_))
        out.append(g.outputs(n_gen, T_d((k + 1) * dt_))["T_gen"])
    return np.array(out)


def test_first_order_lag_behind_the_demand():
    tau = 0.02
    T_d = lambda t: 7000.0                                          # noqa: E731
    g = tb.Generator({"torque_source": 1, "tau_T": tau})
    g.start(5000.0)                                                 # the lag starts at the demand of t = 0
    assert g.outputs(2000.0, 5000.0)["T_gen"] == 5000.0
    fine = _run(g, T_d, 2000.0, 1e-3, 0.1)
    t = np.arange(1, 101) * 1e-3
    np.testing.assert_allclose(fine, 7000.0 - 2000.0 * np.exp(-t / tau), rtol=1e-12)
    g2 = tb.Generator({"torque_source": 1, "tau_T": tau})
    g2.start(5000.0)
    coarse = _run(g2, T_d, 2000.0, 5e-3, 0.1)                     # another step: the same torque at common times
    np.testing.assert_allclose(coarse, fine[4::5], rtol=1e-12)
    assert fine[19] == pytest.approx(7000.0 - 2000.0 / math.e, rel=1e-12)   # one time constant: 63 %


def test_electrical_power_and_efficiency():
    g = tb.Generator({"torque_source": 1, "tau_T": 0.0, "eta_gen": 0.95})
    g.start(7539.0)
    o = g.outputs(2000.0, 7539.0)
    w = 2000.0 * math.pi / 30.0
    assert o["T_gen"] == 7539.0 and o["P_gen"] == pytest.approx(7539.0 * w, rel=1e-15)
    assert o["P_el"] == pytest.approx(0.95 * o["P_gen"], rel=1e-15) and o["eta"] == 0.95
    assert o["P_el"] == pytest.approx(1.5e6, rel=1e-3)             # rated: 7539 N.m at 2000 rpm, 95 %


def test_own_law_unchanged_without_lag():
    g = tb.Generator({"n_gen0": 1800.0})
    assert g.p["torque_source"] == 0 and g.p["tau_T"] == 0.0
    g.advance(1e-3, 1800.0)
    w = 1800.0 * math.pi / 30.0
    assert g.outputs(1800.0)["T_gen"] == pytest.approx(g.k * w * w, rel=1e-12)


def test_refusals_name_the_value():
    with pytest.raises(ParameterError, match="Generator.torque_source"):
        tb.Generator({"torque_source": 2})
    with pytest.raises(ParameterError, match="Generator.tau_T"):
        tb.Generator({"tau_T": -0.1})
    with pytest.raises(ParameterError, match="Generator.eta_gen"):
        tb.Generator({"eta_gen": 1.2})
