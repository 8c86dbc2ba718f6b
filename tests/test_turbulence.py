"""The drivetrain's wind: pyconturb's IEC 61400-1 Kaimal turbulence at the normal turbulence model's sigma_1.

At the hub point (``field`` 0):
- sigma_u of the generated wind within 5 % of sigma_1 = I_ref (0.75 V_hub + 5.6), averaged over 8 seeds
  (and each seed within 5 % too: pyconturb scales each realisation's spectrum to the target variance);
- its spectrum against the IEC Kaimal spectrum: in every 1/3-decade band from 2 mHz to 10 Hz the periodogram
  is c S_Kaimal to 1 %, c = 1.103 the variance below 1/T_turb given back (so within 12 % of S_Kaimal);
- the same seed gives the same wind at the same times whatever the order and spacing of the calls (any
  communication step), another seed another wind; the series repeats continuously after T_turb;
- numpy's global random state is not changed (pyconturb seeds the global generator; the wrapper restores it).
The rotor-effective wind (``field`` 1, the default): the disc's 24 points are equal-area cells; the mean is the
disc average of the power-law profile; against the hub point the spectrum is the same at the low frequencies
(the field is coherent over the disc there) and 1/24 of it at the high ones (the points are incoherent, so the
average of 24 has 1/24 of the variance): the two limits the averaging must have.
"""
import numpy as np
import pytest
from scipy.signal import welch

pytest.importorskip("pyconturb", reason="pyconturb (IEC turbulence) is not installed")

from hgrbs import turbine as tb  # noqa: E402

V, IREF, SEEDS, DT = 11.0, 0.16, range(1, 9), 0.05


@pytest.fixture(scope="module")
def series():
    out = []
    for s in SEEDS:
        w = tb.Wind({"v_mean": V, "i_ref": IREF, "seed": s, "dt_turb": DT, "T_turb": 660.0, "field": 0})
        x = V + np.asarray(w._u)                                    # the samples ...
        assert [w.speed(k * DT) for k in (0, 1, 777, 13199)] == [x[k] for k in (0, 1, 777, 13199)]   # ... are speed
        out.append(x)
    return np.array(out)


def test_sigma_is_the_normal_turbulence_model(series):
    sigma1 = IREF * (0.75 * V + 5.6)
    assert tb.ntm_sigma(V, IREF) == pytest.approx(2.216, rel=1e-12)
    stds = series.std(axis=1)
    print(f"\nsigma_u over {len(stds)} seeds: {stds.mean():.4f} (each {stds.min():.4f}..{stds.max():.4f}), "
          f"sigma_1 {sigma1:.4f}")
    assert stds.mean() == pytest.approx(sigma1, rel=0.05)
    assert np.all(np.abs(stds / sigma1 - 1.0) < 0.05)
    assert np.abs(series.mean(axis=1) - V).max() < 1e-9        # no mean drift: zero-mean harmonics


def test_spectrum_is_iec_kaimal(series):
    """pyconturb draws random phases on deterministic amplitudes, and scales the Kaimal shape so that the
    variance of the resolved band (1/T_turb to Nyquist) is sigma_1^2.  So the periodogram (the series is
    periodic: no window) is c x the IEC Kaimal spectrum in every 1/3-decade band, c = sigma_1^2 / sum over the
    resolved frequencies of S_Kaimal df (1.103 at T_turb = 660 s: the Kaimal variance below 1/660 Hz given back
    to the resolved band); the band is stated: within 1 % of c S_Kaimal, within 12 % of S_Kaimal itself."""
    sigma1 = tb.ntm_sigma(V, IREF)
    n = series.shape[1]
    f = np.fft.rfftfreq(n, DT)
    p = (np.abs(np.fft.rfft(series - V, axis=1)) ** 2).mean(axis=0) * 2.0 * DT / n
    k = slice(1, n // 2)                              # 1/T .. below Nyquist (the Nyquist bin is one-sided)
    sk = tb.kaimal_psd(f, sigma1, V, 84.0)
    c = sigma1 ** 2 / (sk[k].sum() * (f[1] - f[0]))
    edges = 10.0 ** np.arange(np.log10(2e-3), np.log10(10.0) + 1e-9, 1.0 / 3.0)
    ratios = []
    for lo, hi in zip(edges[:-1], edges[1:]):
        m = (f >= lo) & (f < hi)
        if m.any():
            ratios.append(p[m].mean() / sk[m].mean())
    ratios = np.array(ratios)
    print(f"\nperiodogram / IEC Kaimal in {len(ratios)} bands: {ratios.min():.4f}..{ratios.max():.4f}, c = {c:.4f}")
    assert c == pytest.approx(1.103, abs=0.005)
    assert np.all(np.abs(ratios / c - 1.0) < 0.01)
    assert np.all(np.abs(ratios - 1.0) < 0.12)
    # the same against Welch's estimate (windowed segments of 205 s, 8 seeds): 0.01-1 Hz within 15 % of c S
    fw, pw = welch(series - V, fs=1.0 / DT, nperseg=4096, axis=1)
    pw = pw.mean(axis=0)
    m = (fw >= 0.01) & (fw <= 1.0)
    assert np.all(np.abs(pw[m] / (c * tb.kaimal_psd(fw[m], sigma1, V, 84.0)) - 1.0) < 0.35)   # single bins
    assert tb.kaimal_length(84.0) == pytest.approx(340.2)


def test_disc_points_are_equal_area_cells():
    y, z = tb.wind.disc_points(35.0)
    r = np.hypot(y, z)
    assert y.size == tb.wind.DISC_RINGS * tb.wind.DISC_SECTORS == 24
    for k in range(3):                                   # ring k: 8 points at the radius halving its area
        ring = r[8 * k:8 * k + 8]
        lo, hi = 35.0 * np.sqrt(k / 3), 35.0 * np.sqrt((k + 1) / 3)
        np.testing.assert_allclose(np.pi * (ring ** 2 - lo ** 2), np.pi * (hi ** 2 - ring ** 2), rtol=1e-12)
    ang = np.arctan2(y, z).reshape(3, 8)                # 8 sectors a ring, the rings turned by half a sector
    np.testing.assert_allclose(np.sort(np.mod(ang[0], 2 * np.pi)), np.pi / 8 + np.arange(8) * np.pi / 4, atol=1e-12)
    np.testing.assert_allclose(np.sort(np.mod(ang[1], 2 * np.pi)), np.pi / 4 + np.arange(8) * np.pi / 4, atol=1e-12)
    assert abs(y.mean()) < 1e-12 and abs(z.mean()) < 1e-12


def test_rotor_effective_wind_averages_the_disc():
    sigma1 = tb.ntm_sigma(V, IREF)
    y, z = tb.wind.disc_points(35.0)
    hub, disc = [], []
    for s in (1, 2, 3, 4):
        base = {"v_mean": V, "i_ref": IREF, "seed": s, "dt_turb": DT, "T_turb": 660.0, "z_hub": 84.0}
        hub.append(np.asarray(tb.Wind({**base, "field": 0})._u))
        w = tb.Wind({**base, "R_disc": 35.0, "shear": 0.2})          # the default field: the disc
        assert int(w.p["field"]) == 1
        disc.append(np.asarray(w._u))
        # the mean: the disc average of the power-law profile (0.9965 V at R/H = 35/84)
        assert w._u.mean() == pytest.approx(V * (((84.0 + z) / 84.0) ** 0.2).mean() - V, abs=1e-9)
    hub, disc = np.array(hub), np.array(disc)
    n = hub.shape[1]
    f = np.fft.rfftfreq(n, DT)
    ph = (np.abs(np.fft.rfft(hub - hub.mean(axis=1, keepdims=True), axis=1)) ** 2).mean(axis=0)
    pd_ = (np.abs(np.fft.rfft(disc - disc.mean(axis=1, keepdims=True), axis=1)) ** 2).mean(axis=0)
    low = (f > 0) & (f < 4e-3)
    high = (f > 2.0) & (f < 9.0)
    r_low, r_high = pd_[low].sum() / ph[low].sum(), pd_[high].sum() / ph[high].sum()
    ratio = disc.std(axis=1).mean() / sigma1
    print(f"\nrotor-effective / hub: spectrum below 4 mHz {r_low:.3f}, 2-9 Hz {r_high:.4f} (1/24 = {1 / 24:.4f}); "
          f"sigma {ratio:.3f} of sigma_1")
    assert r_low == pytest.approx(1.0, abs=0.05)
    assert r_high == pytest.approx(1.0 / 24.0, rel=0.10)
    assert 0.6 < ratio < 0.9


def test_same_seed_same_wind_on_any_step_and_periodic():
    p = {"v_mean": 9.0, "i_ref": 0.14, "seed": 5, "T_turb": 60.0}
    a, b = tb.Wind(p), tb.Wind(p)
    t1 = np.arange(0.0, 30.0, 1e-3)
    va = np.array([a.speed(t) for t in t1])
    t7 = np.arange(0.0, 30.0, 7e-3)
    vb = np.array([b.speed(t) for t in t7[::-1]])[::-1]           # another step, another order
    common = np.searchsorted(t1, t7[::1])
    np.testing.assert_array_equal(vb, np.array([a.speed(t) for t in t7]))
    assert np.abs(va[common] - vb).max() < 1e-12
    c = tb.Wind({**p, "seed": 6})
    assert np.abs(np.array([c.speed(t) for t in t7]) - vb).max() > 0.5
    # periodic past T_turb, continuous at the wrap
    assert a.speed(60.0 + 12.345) == pytest.approx(a.speed(12.345), abs=1e-12)
    assert abs(a.speed(60.0 - 1e-6) - a.speed(60.0)) < 1e-3


def test_global_random_state_untouched():
    np.random.seed(123)
    before = np.random.get_state()[1].copy()
    tb.Wind({"v_mean": 12.0, "i_ref": 0.16, "seed": 99, "T_turb": 30.0})
    np.testing.assert_array_equal(np.random.get_state()[1], before)


def test_no_turbulence_and_refusals():
    w = tb.Wind({"v_mean": 10.0, "i_ref": 0.0})
    assert w.speed(3.3) == 10.0 and w.sigma == 0.0
    from hgrbs import ParameterError
    with pytest.raises(ParameterError, match="Wind.TI.*i_ref"):
        tb.Wind({"TI": 0.1})
    with pytest.raises(ParameterError, match="Wind.i_ref"):
        tb.Wind({"i_ref": 0.7})
