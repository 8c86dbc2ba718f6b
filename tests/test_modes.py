"""Natural frequencies: the eigen analysis of the linearisation against a free-vibration run of the nonlinear
model, and the clearance conclusion of the paper under both clearance readings."""
import numpy as np
import pytest

from hgrbs import GearStage, Parameters, SolverSettings
from hgrbs.analysis import amplitude_spectrum
from hgrbs.dofs import N_DOF


def test_eigen_frequencies_match_free_vibration_peaks():
    """Shafts at rest (no ball passage), no excitation: start from the static state displaced along modes
    2-18 and find each modal coordinate's spectral peak."""
    p = Parameters({"n_in": 0.0, "rho_1": 0.0, "rho_2": 0.0, "torque.T_r": 0.0, "mesh.e_r": 0.0})
    m = GearStage(p, SolverSettings(h=1e-5))
    u = m.inputs()
    st = m.static_equilibrium(u)
    modes = m.linearize(st)
    fd, zeta = modes.damped()
    # 0-based: modes 2..17; the rigid mode 1 has no peak, and the mesh mode 18 (2.34 kHz, zeta ~ 0.07)
    # decays within ~1 ms, too fast to leave a line in the modal coordinate
    ks = list(range(1, 17))
    y = st.y.copy()
    for k in ks:                                 # ~0.3 um per mode: small enough to stay linear
        phi = modes.shapes[:, k]
        y[:N_DOF] += 3e-7 * phi / np.max(np.abs(phi[1:21]))
    dt, T = 1e-4, 1.0
    n = int(round(T / dt))
    Q = np.empty((n, N_DOF))
    t = 0.0
    for i in range(n):
        y = m.advance(y, t, t + dt, u)
        t += dt
        Q[i] = y[:N_DOF] - st.y[:N_DOF]
    eta = Q @ modes.M @ modes.shapes              # modal coordinates
    pad = 16
    for k in ks:
        x = np.concatenate([eta[:, k] - eta[:, k].mean(), np.zeros((pad - 1) * n)])
        f, a = amplitude_spectrum(x, dt)
        fk = modes.frequencies[k]
        lo = 0.5 * (fk + modes.frequencies[k - 1]) if k > 1 else 0.5 * fk
        hi = 0.5 * (fk + modes.frequencies[k + 1])
        band = (f > lo) & (f < hi)              # between the neighbouring modes
        f_peak = f[band][np.argmax(a[band])]
        print(f"mode {k + 1:2d}: eigen {fk:8.2f} Hz (damped {fd[k]:8.2f} Hz, zeta {zeta[k]:.3f}), "
              f"free vibration peak {f_peak:8.2f} Hz")
        assert f_peak == pytest.approx(fk, rel=5e-3)          # the undamped natural frequency
        assert f_peak == pytest.approx(fd[k], rel=3e-3)   # the damped one, closer


def _freqs(overrides):
    m = GearStage(Parameters(overrides))
    return m.linearize(m.static_equilibrium()).frequencies[1:]


def _gamma(g):
    return {f"bearing{j}.gamma_0": g for j in range(1, 5)}


def test_clearance_as_printed_is_almost_inert():
    """clearance_model 1 (Eqs. 14-16 as printed): gamma_0 only enlarges A, so 0 -> 100 um moves every
    natural frequency by under 1 %."""
    f0 = _freqs({"clearance_model": 1, **_gamma(0.0)})
    f1 = _freqs({"clearance_model": 1, **_gamma(1e-4)})
    change = np.max(np.abs(f1 / f0 - 1))
    print(f"clearance_model 1: largest natural-frequency change {change:.2%}")
    assert change < 0.01


def test_clearance_as_a_gap_changes_the_frequencies():
    """clearance_model 0 (a radial gap): 0 -> 100 um unloads balls and visibly softens the bearings."""
    f0 = _freqs({"clearance_model": 0, **_gamma(0.0)})
    f1 = _freqs({"clearance_model": 0, **_gamma(1e-4)})
    change = np.max(np.abs(f1 / f0 - 1))
    print(f"clearance_model 0: largest natural-frequency change {change:.2%}")
    assert change > 0.05
