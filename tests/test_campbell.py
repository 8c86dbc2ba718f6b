"""Campbell diagram: crossings agree with the natural frequencies of the linearisation at those speeds."""
import numpy as np
import pytest

from hgrbs import GearStage, ParameterError, Parameters
from hgrbs_tools.studies.campbell import BEARING_LINES, campbell, excitation_frequency, natural_frequencies


@pytest.fixture(scope="module")
def diagram():
    return campbell(np.arange(300.0, 901.0, 100.0), fmax=1000.0)


def test_crossings_meet_the_natural_frequencies(diagram):
    p = Parameters()
    assert diagram.crossings, "no crossing found between 300 and 900 r/min"
    checked = 0
    for c in diagram.crossings:
        if c.excitation not in BEARING_LINES:
            continue
        fr, idx, _ = natural_frequencies(p, c.n_in)       # linearise again, at the crossing speed
        f_mode = fr[list(idx).index(c.mode)]
        f_exc = float(excitation_frequency(p, c.excitation, c.n_in))
        assert f_exc == pytest.approx(f_mode, rel=2e-3), (c.excitation, c.n_in)
        assert c.frequency == pytest.approx(f_mode, rel=2e-3)
        checked += 1
    assert checked >= 5


def test_crossings_are_complete(diagram):
    """Every sign change of (mode - excitation) on a finer speed grid is a listed crossing."""
    n = np.linspace(300.0, 900.0, 241)
    for lab in ("f3", "f4", "2f4"):
        e = excitation_frequency(diagram.params, lab, n)
        for j in range(diagram.natural.shape[1]):
            fj = np.interp(n, diagram.speeds, diagram.natural[:, j])
            changes = np.count_nonzero(np.diff(np.sign(fj - e)) != 0)
            listed = [c for c in diagram.crossings if c.excitation == lab and c.mode == diagram.mode_index[j]]
            assert len(listed) == changes, (lab, j)


def test_reference_case_sits_on_the_f4_resonance(diagram):
    """f4 (bearings 3-4 ball pass, 195.0 Hz at 500 r/min) meets the 195.7 Hz mode just above 500 r/min."""
    m = GearStage()
    modes = m.linearize(m.static_equilibrium(m.inputs(n_in=500.0)))
    f_mode = min(modes.frequencies, key=lambda f: abs(f - 195.7))
    f4_per_rpm = Parameters().frequencies(1.0)["f4"]
    n_star = f_mode / f4_per_rpm
    hit = [c for c in diagram.crossings if c.excitation == "f4" and abs(c.frequency - f_mode) < 1.0]
    assert len(hit) == 1 and hit[0].n_in == pytest.approx(n_star, abs=0.5)
    assert 500.0 < hit[0].n_in < 505.0
    assert "f4" in diagram.crossings_table(only=("f4",))


def test_plot_and_bad_input(diagram, tmp_path):
    p = diagram.plot(tmp_path / "c.png")
    assert p.stat().st_size > 10_000
    with pytest.raises(ParameterError, match="excitation"):
        excitation_frequency(Parameters(), "f9", 500.0)
    with pytest.raises(ParameterError, match="speeds"):
        campbell([500.0])


def test_a_run_sees_the_f4_crossing_the_diagram_predicts():
    """The Campbell diagram puts f4 on the 280.1 Hz mode at 718 r/min: a run there shows a much larger f4
    line in the driven bearing than a run at 620 r/min, clear of the f4 crossings (539, 718 r/min)."""
    from hgrbs.analysis import hann_line, spectrum_of
    m = GearStage()
    amp = {}
    for n in (620.0, 718.0):
        res = m.simulate(1.5, 1e-4, m.inputs(n_in=n))
        f, a = spectrum_of(res.t, res["bearing3.x"], t_skip=0.5)
        amp[n] = hann_line(f, a, m.params.frequencies(n)["f4"])[0]
    assert amp[718.0] > 3.0 * amp[620.0]
