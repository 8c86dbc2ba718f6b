"""Spectral analysis: amplitude scaling, transient skipping, labelled line identification on synthetic
signals whose lines are known."""
import numpy as np
import pytest

from hgrbs import Parameters
from hgrbs.analysis import (CANDIDATES, amplitude_spectrum, base_frequencies, candidate_lines, hann_line,
                            identify_lines, lines_table, skip_transient, spectrum_of)

DT = 1e-4


def tone(t, a, f, ph=0.3):
    return a * np.sin(2 * np.pi * f * t + ph)


@pytest.mark.parametrize("f0", [50.0, 50.25, 33.3333, 159.155, 833.33])
def test_amplitude_scaling_hann_and_flattop(f0):
    t = np.arange(20001) * DT
    x = 4.0 + tone(t, 2.5, f0)          # an offset must not leak into the line
    f, a = amplitude_spectrum(x, DT)
    amp, ff = hann_line(f, a, f0)
    assert amp == pytest.approx(2.5, rel=1e-4)
    assert ff == pytest.approx(f0, abs=1e-3)
    _, a_ft = amplitude_spectrum(x, DT, window="flattop")
    assert a_ft.max() == pytest.approx(2.5, rel=2e-3)       # flat top: any frequency, no correction


def test_amplitude_of_two_lines_and_bin_centred_reading():
    t = np.arange(10000) * DT
    x = tone(t, 1e-6, 50.0) + tone(t, 3e-7, 200.0, 1.0)
    f, a = amplitude_spectrum(x, DT)
    k50, k200 = int(round(50 / (f[1] - f[0]))), int(round(200 / (f[1] - f[0])))
    assert a[k50] == pytest.approx(1e-6, rel=1e-6) and a[k200] == pytest.approx(3e-7, rel=1e-6)


def test_transient_is_skipped():
    t = np.arange(25001) * DT
    x = tone(t, 1.0, 52.0) + np.where(t < 0.5, 50.0 * np.sin(2 * np.pi * 87.0 * t), 0.0)
    f, a = spectrum_of(t, x, t_skip=0.5)
    assert hann_line(f, a, 52.0)[0] == pytest.approx(1.0, rel=1e-3)
    assert hann_line(f, a, 87.0)[0] < 1e-3
    ts, xs = skip_transient(t, x, 0.5)
    assert ts[0] == pytest.approx(0.5) and xs.size == ts.size == 20001


@pytest.mark.parametrize("bad", [-0.1, float("nan"), 3.0])
def test_skip_transient_rejects_bad_t_skip(bad):
    t = np.arange(25001) * DT
    with pytest.raises(ValueError, match="t_skip"):
        skip_transient(t, np.zeros_like(t), bad)


def synthetic(params, n_in, lines, t_end=2.5, noise=1e-4, extra=()):
    base = base_frequencies(params, n_in)
    freq = dict(candidate_lines(base))
    t = np.arange(int(round(t_end / DT)) + 1) * DT
    rng = np.random.default_rng(1)
    x = noise * rng.standard_normal(t.size)
    for k, (lab, amp) in enumerate(lines.items()):
        x += tone(t, amp, freq[lab], 0.7 * k)
    for f0, amp in extra:
        x += tone(t, amp, f0, 0.1)
    return t, x, freq


@pytest.mark.parametrize("n_in", [500.0, 700.0])
def test_identify_known_lines(n_in):
    p = Parameters()
    want = {"f1": 0.8, "f2": 2.0, "f2-f1": 0.3, "f3": 0.5, "2f2": 0.2, "f4": 0.4, "f_t": 5.0, "f_m": 0.6,
            "f_m+f2": 0.05, "f_m-f2": 0.07}
    t, x, freq = synthetic(p, n_in, want, extra=[(86.7, 0.25)])
    lines = identify_lines(t, x, p, n_in, t_skip=0.5, fmax=1500.0, natural=np.array([86.7, 103.6]))
    by = {ln.label: ln for ln in lines}
    for lab, amp in want.items():
        ln = by[lab]
        assert ln.present, lab
        assert ln.amplitude == pytest.approx(amp, rel=0.01), lab
        assert ln.f_found == pytest.approx(freq[lab], abs=0.05), lab
        assert ln.ratio > 100
    # candidates that are not in the signal are not reported present
    for lab in ("f2+f1", "3f2", "2f3", "f_t+f2", "2f_m"):
        if lab in by:
            assert not by[lab].present, lab
    # the extra line is not a candidate: it comes back unlabelled, named after the nearest natural frequency
    extra = [ln for ln in lines if ln.label.startswith("fn=")]
    assert len(extra) == 1 and extra[0].f_found == pytest.approx(86.7, abs=0.05)
    assert extra[0].amplitude == pytest.approx(0.25, rel=0.01)
    assert "f2-f1" in lines_table(lines)


def test_coincident_candidates_take_the_papers_name():
    """With z1/z2 = 4, 3 f1 = f2 - f1 and 4 f1 = f2: the line at 25 Hz is named f2-f1, once."""
    p = Parameters()
    t, x, _ = synthetic(p, 500.0, {"f2-f1": 1.0})
    lines = identify_lines(t, x, p, 500.0, 0.5, only_present=True)
    assert [ln.label for ln in lines] == ["f2-f1"]
    assert lines[0].f_expected == pytest.approx(25.0)


def test_labels_follow_the_parameters():
    """Another tooth count moves f_m; the line is found where the parameters put it."""
    p = Parameters({"gear1.teeth": 90})
    base = base_frequencies(p, 500.0)
    assert base["f_m"] == pytest.approx(750.0) and base["f2"] == pytest.approx(500 / 60 * 90 / 25)
    t, x, _ = synthetic(p, 500.0, {"f_m": 1.0, "f2": 0.5})
    got = {ln.label: ln for ln in identify_lines(t, x, p, 500.0, 0.5, only_present=True)}
    assert set(got) == {"f_m", "f2"}
    assert got["f_m"].f_found == pytest.approx(750.0, abs=0.05)


def test_candidates_are_well_formed():
    base = base_frequencies(Parameters(), 500.0)
    labels = [lab for lab, _ in CANDIDATES]
    assert len(labels) == len(set(labels))
    for need in ("f1", "f2", "f3", "f4", "f_t", "f_m", "f2-f1", "f2+f1", "2f2", "3f2", "f_m-f2", "f_m+f2"):
        assert need in labels
    fr = dict(candidate_lines(base))
    assert fr["f2+f1"] == pytest.approx(41.667, abs=1e-3) and fr["f3"] == pytest.approx(52.0, abs=0.05)
    assert fr["f4"] == pytest.approx(195.0, abs=0.1) and fr["f_t"] == pytest.approx(159.15, abs=0.01)


def test_identify_lines_on_a_model_run(ref_model):
    """A short run of the model: the mesh line and the torque line are found in the torsion."""
    res = ref_model.simulate(0.3, 1e-4)
    lines = identify_lines(res.t, res["gear1.theta"], ref_model.params, 500.0, t_skip=0.1, only_present=True)
    labels = {ln.label for ln in lines}
    assert {"f_m", "f_t"} <= labels


# ---- relative presence and derived signals ----------------------------------------------------------

def test_relevant_lines_need_floor_and_nearness_to_the_largest():
    from hgrbs.analysis import relevant_lines
    p = Parameters()
    # f_t dominant; f2 at -30 dB counts; f3 at -50 dB stands far above the floor but is too small to count
    t, x, _ = synthetic(p, 500.0, {"f_t": 1.0, "f2": 10 ** (-30 / 20), "f3": 10 ** (-50 / 20)}, noise=1e-7)
    lines = identify_lines(t, x, p, 500.0, 0.5, unlabelled=0)
    assert {ln.label for ln in lines if ln.present} >= {"f_t", "f2", "f3"}
    assert {ln.label for ln in relevant_lines(lines, 20.0, 40.0)} == {"f_t", "f2"}
    assert {ln.label for ln in relevant_lines(lines, 20.0, 60.0)} == {"f_t", "f2", "f3"}


def test_derived_signals_from_a_result():
    from hgrbs.analysis import DERIVED, derived_signal, signal_unit
    from hgrbs.results import Result
    p = Parameters()
    t = np.arange(100) * DT
    names = ("input.theta", "gear1.theta", "gear2.theta", "load.theta")
    data = np.column_stack([np.full(t.size, v) for v in (0.5, 0.4, 0.3, 0.1)])
    res = Result(t, data, names, p, None)
    assert np.allclose(derived_signal(res, "shaft1.twist"), 0.1)
    assert np.allclose(derived_signal(res, "shaft2.twist"), 0.2)
    assert np.allclose(derived_signal(res, "mesh.DTE"), p.base_radius(1) * 0.4 - p.base_radius(2) * 0.3)
    assert signal_unit(res, "mesh.DTE") == "m" and set(DERIVED) == {"shaft1.twist", "shaft2.twist", "mesh.DTE"}
    with pytest.raises(ValueError, match="gear7"):
        derived_signal(res, "gear7.x")


# ---- order tracking ---------------------------------------------------------------------------------

def _run_up(t_end=12.0, n0=300.0, n1=900.0, dt=1e-4):
    """A linear speed ramp and a signal of known orders: order 1 (0.8, constant), order 4 (amplitude
    rising linearly with speed, 0.2 at n0 to 0.6 at n1), order 100 (0.05, the mesh order of z1 = 100)."""
    t = np.arange(int(round(t_end / dt)) + 1) * dt
    n = n0 + (n1 - n0) * t / t_end
    rev = (n0 * t + 0.5 * (n1 - n0) * t ** 2 / t_end) / 60.0        # exact angle of the ramp
    a4 = 0.2 + 0.4 * (n - n0) / (n1 - n0)
    x = (0.8 * np.sin(2 * np.pi * rev + 0.3) + a4 * np.sin(2 * np.pi * 4 * rev + 1.1)
         + 0.05 * np.sin(2 * np.pi * 100 * rev + 0.2))
    return t, n, x, rev


def test_shaft_angle_and_resampling_follow_the_ramp():
    from hgrbs.analysis import resample_to_angle, shaft_angle
    t, n, x, rev = _run_up()
    assert np.max(np.abs(shaft_angle(t, n) - rev)) < 1e-9          # trapezoid exact for a linear ramp
    revs, xa, ta = resample_to_angle(t, x, n, samples_per_rev=256)
    want = (0.8 * np.sin(2 * np.pi * revs + 0.3)
            + (0.2 + 0.4 * (np.interp(ta, t, n) - 300) / 600) * np.sin(2 * np.pi * 4 * revs + 1.1)
            + 0.05 * np.sin(2 * np.pi * 100 * revs + 0.2))
    assert np.max(np.abs(xa - want)) < 2e-3
    with pytest.raises(ValueError, match="speed_rpm"):
        shaft_angle(t, np.zeros_like(t))


def test_order_map_and_cuts_recover_known_orders_through_a_ramp():
    """Orders 1, 4, 100 through 300 -> 900 r/min: each cut reads its amplitude within 1 % at every speed
    (order 4's amplitude varies with speed: the cut follows it), an absent order reads < 1 % of order 1."""
    from hgrbs.analysis import order_cuts, order_map
    t, n, x, _ = _run_up()
    om = order_map(t, x, n, samples_per_rev=256, revs_per_window=16, overlap=0.5)
    assert om.orders[1] - om.orders[0] == pytest.approx(1 / 16)
    assert om.speed[0] > 300 and om.speed[-1] < 900 and np.all(np.diff(om.speed) > 0)
    cuts = order_cuts(om, [1, 4, 100, 7])
    assert np.allclose(cuts[1.0], 0.8, rtol=0.01)
    assert np.allclose(cuts[4.0], 0.2 + 0.4 * (om.speed - 300) / 600, rtol=0.01)
    assert np.allclose(cuts[100.0], 0.05, rtol=0.01)
    assert np.all(cuts[7.0] < 0.008)
    # the map's strongest order in every window is order 1
    assert np.all(om.orders[np.argmax(om.amplitude, axis=1)] == pytest.approx(1.0))
    with pytest.raises(ValueError, match="revs_per_window"):
        order_map(t, x, n, revs_per_window=1e6)


def test_find_lines_applies_the_one_presence_rule_and_the_crossing_guard():
    """find_lines (hgrbs run, the report, the figures): a line 50 dB under the largest is not present; a line
    with a torque-intermodulation line |f_t - k f3| within 2 bins of it is not present either (the reading is
    theirs as much as its own)."""
    from hgrbs.analysis import PRESENCE_RULE, crossing_line, find_lines
    p = Parameters()
    n_in = 500.0
    fr = p.frequencies(n_in)
    t = np.arange(0.0, 2.5, 1e-4)
    x = (1e-5 * np.sin(2 * np.pi * fr["f2"] * t) + 1.2e-7 * np.sin(2 * np.pi * fr["f1"] * t)
         + 3e-8 * np.sin(2 * np.pi * fr["f3"] * t))
    got = {ln.label: ln for ln in find_lines(t, x, p, n_in, 0.5, unlabelled=0)}
    assert got["f2"].present and got["f1"].present and got["f1"].level_db == pytest.approx(-38.4, abs=0.3)
    assert not got["f3"].present and got["f3"].level_db < -40
    assert "20 dB" in PRESENCE_RULE and "40 dB" in PRESENCE_RULE
    # at ~400 r/min |f_t - 4 f3| passes f1 (the 10x "spike" of the speed maps)
    n_x = min(np.arange(380.0, 420.0, 0.5),
              key=lambda n: abs(abs(p.frequencies(n)["f_t"] - 4 * p.frequencies(n)["f3"]) - p.frequencies(n)["f1"]))
    from hgrbs.analysis import base_frequencies
    assert crossing_line(base_frequencies(p, n_x), p.frequencies(n_x)["f1"], 0.5) == "|f_t-4f3|"
    fr = p.frequencies(n_x)
    x = 1e-5 * np.sin(2 * np.pi * fr["f2"] * t) + 1e-6 * np.sin(2 * np.pi * fr["f1"] * t)
    f1 = {ln.label: ln for ln in find_lines(t, x, p, n_x, 0.5, unlabelled=0)}["f1"]
    assert f1.crossed == "|f_t-4f3|" and not f1.present
