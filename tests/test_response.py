"""The response at 500 r/min (paper Sec. 3): spectral lines at the frequencies the parameters predict, and the
eccentricity study (Sec. 3.2): doubling rho doubles the f1 and f2 lines."""
import numpy as np
import pytest

from hgrbs import GearStage, Parameters
from hgrbs.analysis import line_amplitude, local_floor

T_END, T_SKIP = 2.5, 0.5     # 2 s of signal after the lightly damped 87 Hz transient: 0.5 Hz resolution

# where each line is physically expected (the source it comes from), and the least ratio to the floor
EXPECTED = {
    "f1": (("gear1.x", "gear1.y", "gear1.theta"), 100.0),      # driving-gear eccentricity
    "f2": (("gear2.x", "gear2.y", "bearing3.y"), 100.0),       # driven-gear eccentricity
    "2f2": (("gear2.x", "bearing3.x", "bearing3.y"), 30.0),    # its harmonic (bearing nonlinearity)
    "f3": (("bearing1.z", "gear1.z", "bearing1.x"), 100.0),    # ball passage, bearings 1-2
    "f4": (("bearing3.x", "bearing3.z", "gear2.z"), 100.0),    # ball passage, bearings 3-4
    "f_t": (("gear1.theta", "gear2.theta", "mesh.F"), 100.0),  # input-torque fluctuation
    "f_m": (("mesh.F", "gear1.theta", "gear2.y"), 100.0),      # transmission error
}
PP_SIGNALS = ("gear1.x", "gear1.y", "gear1.z", "gear2.x", "gear2.y", "gear2.z", "bearing1.x", "bearing1.y",
              "bearing3.x", "bearing3.y", "mesh.F", "bearing1.F_y", "bearing3.F_y")


@pytest.fixture(scope="module")
def runs():
    out = {}
    for rho in (5e-5, 1e-4):
        m = GearStage(Parameters({"rho_1": rho, "rho_2": rho}))
        out[rho] = m.simulate(T_END, 1e-4)
    return out


def _lines(f):
    return {"f1": f["f1"], "f2": f["f2"], "2f2": 2 * f["f2"], "f2-f1": f["f2"] - f["f1"],
            "f2+f1": f["f2"] + f["f1"], "f3": f["f3"], "f4": f["f4"], "f_t": f["f_t"], "f_m": f["f_m"]}


def _line(res, signal, f0, window="hann"):
    f, a = res.spectrum(signal, T_SKIP, window=window)
    amp, f_peak = line_amplitude(f, a, f0, halfwidth_bins=2)
    return amp, f_peak, amp / local_floor(f, a, f0)


def test_spectral_lines_at_500_rpm(runs):
    res = runs[5e-5]
    lines = _lines(Parameters().frequencies(500.0))
    for name, (signals, least) in EXPECTED.items():
        best = max((_line(res, s, lines[name]) + (s,) for s in signals), key=lambda r: r[2])
        amp, f_peak, ratio, sig = best
        print(f"{name:5s} {lines[name]:8.2f} Hz: in {sig:12s} amplitude {amp:.3g} {res.unit(sig)}, "
              f"{ratio:9.0f} x floor, peak at {f_peak:.2f} Hz")
        assert ratio > least, name
        assert f_peak == pytest.approx(lines[name], abs=0.3), name
    # the mesh never unloads in this reading
    assert np.min(res.window(T_SKIP)["mesh.F"]) > 0.0


def test_combination_lines_are_weak_and_grow_as_the_product_of_eccentricities(runs):
    """f2 -/+ f1 (paper: weak): reported, not tuned.  They sit next to the strong f2 line, so they are read
    with a Blackman-Harris window (sidelobes -92 dB; Hann's leakage from f2 is at their level).  In the mesh
    force they are a few times the floor at 50 um; as products of the two eccentricities they grow 4x when
    both double."""
    lines = _lines(Parameters().frequencies(500.0))
    for sig in ("mesh.F", "gear1.x", "gear2.x", "bearing3.x"):
        for name in ("f2-f1", "f2+f1"):
            a50, _, r50 = _line(runs[5e-5], sig, lines[name], "blackmanharris")
            a100, _, r100 = _line(runs[1e-4], sig, lines[name], "blackmanharris")
            print(f"{name} in {sig:10s}: {a50:.3g} ({r50:.1f} x floor) at 50 um, {a100:.3g} ({r100:.1f} x floor) "
                  f"at 100 um")
            if sig == "mesh.F":
                assert r50 < 20.0                                  # weak
                assert a100 / a50 == pytest.approx(4.0, rel=0.25)  # rho_1 * rho_2


def test_doubling_eccentricity_doubles_f1_f2_lines_not_peak_to_peak(runs):
    lines = _lines(Parameters().frequencies(500.0))
    checked = 0
    for sig in ("gear1.x", "gear1.y", "gear2.x", "gear2.y", "gear2.z", "bearing1.x", "bearing1.y", "bearing3.x",
                "bearing3.y", "bearing3.z", "bearing4.y", "bearing1.F_y", "bearing3.F_y"):
        for name in ("f1", "f2"):
            a50, _, r50 = _line(runs[5e-5], sig, lines[name])
            a100, _, _ = _line(runs[1e-4], sig, lines[name])
            if r50 > 50:       # a line, not the floor
                checked += 1
                assert a100 / a50 == pytest.approx(2.0, rel=0.05), (sig, name)
    assert checked >= 20
    pp = {s: np.ptp(runs[1e-4].window(T_SKIP)[s]) / np.ptp(runs[5e-5].window(T_SKIP)[s]) for s in PP_SIGNALS}
    print("peak-to-peak ratio 100/50 um:", {k: round(v, 3) for k, v in pp.items()})
    assert max(pp.values()) < 1.3      # transmission error and torque fluctuation dominate the p-p
