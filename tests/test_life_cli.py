"""``hgrbs life``: rainflow DELs (a sine, pCrunch on a random history), the IEC 61400-1 weighting by hand,
the input contract's refusals, and the command end to end on recorded steady cases (table and figures)."""
import math

import numpy as np
import pytest

from hgrbs.errors import ParameterError

from hgrbs import Parameters
from hgrbs import life
from hgrbs_tools.loads import lifetime as L

pytestmark = pytest.mark.studies


def test_del_of_a_sine_is_its_range():
    """A constant-amplitude sine of n whole cycles, N_eq = n: the DEL is the range 2A at every exponent."""
    A, f, n = 3.7e4, 7.0, 50
    t = np.linspace(0.0, n / f, 20 * n + 1)
    x = 1e5 + A * np.cos(2 * np.pi * f * t)            # starts and ends on a peak: n full cycles
    for m in (3.0, 4.0, 10.0):
        assert L.damage_equivalent_load(x, m, t[-1], f_eq=f) == pytest.approx(2 * A, rel=1e-12)


def test_del_equals_pcrunch_on_a_random_history():
    """Our DELs (``rainflow``, ASTM E1049-85) against NREL's pCrunch (FatigueParams.compute_del, counting with
    fatpack): to 1e-6.  The history is random on a grid of 257 levels, closed (it starts and ends at its
    maximum), so pCrunch's 256 loaded classes and its range bins (edges halfway between range levels) are exact and
    the two residue conventions (half cycles; fatpack's concatenation) agree; the scale is arbitrary."""
    pcrunch = pytest.importorskip("pCrunch", reason="pCrunch (NREL) is not installed: the independent check")
    rng = np.random.default_rng(17)
    k = rng.integers(0, 257, 20000).astype(float)
    k[5], k[50] = 0.0, 256.0
    i = int(np.argmax(k))
    k = np.concatenate([k[i:], k[:i], [k[i]]])
    scale, offset = 123.4, -5e3
    x = offset + scale * k
    T = 600.0
    for m in (3.0, 4.0, 8.738, 10.0):
        ours = L.damage_equivalent_load(x, m, T)
        fp = pcrunch.FatigueParams(slope=m, units="N")
        theirs = fp.compute_del(x, T, rainflow_bins=scale * np.arange(-0.5, 257.0, 1.0))   # bins of the ranges
        print(f"\nDEL m = {m:g}: ours {ours:.10g}, pCrunch {theirs:.10g} ({ours / theirs - 1:+.1e})")
        assert ours == pytest.approx(theirs, rel=1e-6)


def test_class_weibull_and_bins_by_hand():
    k, C = L.class_weibull("II")                      # V_ave = 0.2 * 42.5 = 8.5 m/s
    assert k == 2.0 and C == pytest.approx(2 * 8.5 / math.sqrt(math.pi), rel=1e-15)
    ws, edges, prob = L.bin_probabilities([5.0, 10.0, 20.0], k, C)
    assert edges.tolist() == [3.0, 7.5, 15.0, 25.0]
    PR = lambda v: 1 - math.exp(-math.pi * (v / (2 * 8.5)) ** 2)      # IEC 61400-1 eq. (8)
    assert prob == pytest.approx([PR(7.5) - PR(3), PR(15) - PR(7.5), PR(25) - PR(15)], rel=1e-12)


def _constant_case(p, name, v, Fr, Fz, F_mesh, n_in, dur=1.0):
    t = np.linspace(0.0, dur, 101)
    sig = {}
    for j in range(1, 5):
        sig[f"bearing{j}.F_x"] = np.full(t.shape, 0.0)
        sig[f"bearing{j}.F_y"] = np.full(t.shape, Fr)
        sig[f"bearing{j}.F_z"] = np.full(t.shape, Fz)
        for c in "xyz":
            sig[f"bearing{j}.{c}"] = np.zeros(t.shape)
    sig["mesh.F"] = np.full(t.shape, F_mesh)
    sig["shaft1.T"] = np.full(t.shape, 1e4)
    return L.Case(name, t, sig, n_in, v, p)


def test_lifetime_weighting_by_hand():
    """Two cases of constant load: the lifetime ISO 281 damage is sum over the bins of 20 y 8766 h x the
    availability (1.0 by default, stated) x P(bin) times the damage per hour of the case."""
    p = Parameters()
    cases = [_constant_case(p, "a", 6.0, 20e3, 5e3, 30e3, 300.0), _constant_case(p, "b", 12.0, 40e3, 10e3, 70e3, 500.0)]
    k, C = L.class_weibull("III")
    lt = L.lifetime(cases, k, C)
    _, _, prob = L.bin_probabilities([6.0, 12.0], k, C)
    g = life.BearingGeometry.of(p, 2)
    D = 0.0
    for c, pr in zip(cases, prob):
        P = c.signals["bearing3.F_y"][0]            # F_a/F_r = 0.25 <= e: P = F_r
        rev_per_h = c.n_in * p.ratio * 60.0
        D += 20 * 8766 * 1.0 * pr * rev_per_h / (1e6 * (g.C / P) ** 3)
    assert L.AVAILABILITY == 1.0 and lt.availability == 1.0
    assert lt.table["bearing3"]["damage"] == pytest.approx(D, rel=1e-9)
    assert lt.table["operating_hours"] == pytest.approx(20 * 8766 * prob.sum(), rel=1e-12)
    lt97 = L.lifetime(cases, k, C, availability=0.97)                  # the option: hours and damage scale
    assert lt97.table["bearing3"]["damage"] == pytest.approx(0.97 * D, rel=1e-9)
    assert lt97.table["operating_hours"] == pytest.approx(20 * 8766 * 0.97 * prob.sum(), rel=1e-12)
    with pytest.raises(life.LifeInputError, match="availability.*1.2.*0, 1"):
        L.lifetime(cases, k, C, availability=1.2)


def _full_set(p, bins=tuple(range(4, 25, 2)), seeds=6, dur=600.0):
    return [_constant_case(p, f"v{v}s{s}", float(v), 20e3, 5e3, 30e3, 300.0, dur=dur)
            for v in bins for s in range(1, seeds + 1)]


def test_a_full_dlc_set_is_trusted():
    """11 bins (4..24 m/s) x 6 seeds x 600 s: IEC 61400-1 DLC 1.2's set; the verdicts carry no mark."""
    p = Parameters()
    lt = L.lifetime(_full_set(p), *L.class_weibull("II"))
    assert lt.indicative == []
    text = L.format_table(lt)
    assert "indicative" not in text and ("| yes |" in text or "| NO |" in text)


@pytest.mark.parametrize("what, cases, reason", [
    ("bins", lambda p: [c for c in _full_set(p) if c.wind_speed not in (8.0, 10.0)],
     "the bins do not cover cut-in 3 to cut-out 25 m/s in 2 m/s bins .*6-12 m/s"),
    ("top bin", lambda p: [c for c in _full_set(p) if c.wind_speed < 24.0], "leave 22-25 m/s"),
    ("seeds", lambda p: _full_set(p)[:-1], "fewer than 6 seeds a bin .*24 m/s 5"),
    ("record", lambda p: _full_set(p, dur=60.0), "records shorter than 600 s: v4s1 60 s"),
])
def test_an_incomplete_set_marks_every_verdict_indicative(what, cases, reason):
    """Each reason alone (bins with a gap, a bin short of six seeds, records shorter than 10 min) marks
    every verdict of the table indicative and says why."""
    import re
    p = Parameters()
    lt = L.lifetime(cases(p), *L.class_weibull("II"))
    assert len(lt.indicative) == 1 and re.search(reason, lt.indicative[0]), lt.indicative
    text = L.format_table(lt)
    verdicts = [row.rsplit("|", 2)[-2].strip() for row in text.splitlines() if row.startswith("| bearing")
                or row.startswith("| gear")]
    assert len(verdicts) == 8 and all(v.endswith("(indicative)") for v in verdicts), verdicts
    assert "Every verdict is indicative: " + lt.indicative[0] in text


def test_the_record_is_judged_before_t_skip(tmp_path):
    """A 600 s record read with --t-skip keeps its 600 s for the trust check (the skip is a transient)."""
    p = Parameters()
    c = _constant_case(p, "a", 8.0, 20e3, 5e3, 30e3, 300.0, dur=600.0)
    csv = tmp_path / "a.csv"
    names = ["time"] + list(c.signals) + ["n_in"]
    data = np.column_stack([c.t] + [c.signals[k] for k in c.signals] + [np.full(c.t.shape, 300.0)])
    np.savetxt(csv, data, delimiter=",", header=",".join(names), comments="")
    [r] = L.read_cases([csv], [8.0], t_skip=30.0)
    assert r.t[-1] - r.t[0] < 600.0 and r.extra["record"] == pytest.approx(600.0)
    assert not any("records shorter" in w for w in L.trust([r]))


def test_bad_input_refused(tmp_path):
    with pytest.raises(ParameterError, match="Weibull shape k"):
        L.weibull_cdf(5.0, 0.0, 8.0)
    with pytest.raises(ParameterError, match="Weibull shape k"):
        L.weibull_cdf(5.0, -1.0, 8.0)
    with pytest.raises(ParameterError, match="turbine class"):
        L.class_weibull("IV")
    p = Parameters()
    bad = _constant_case(p, "neg", 8.0, 20e3, 5e3, 30e3, -100.0)
    with pytest.raises(life.LifeInputError, match="n_in"):
        L.lifetime([bad], 2.0, 8.0)
    nomesh = _constant_case(p, "nomesh", 8.0, 20e3, 5e3, 30e3, 300.0)
    del nomesh.signals["mesh.F"]
    with pytest.raises(life.LifeInputError, match="mesh.F"):
        L.lifetime([nomesh], 2.0, 8.0)
    csv = tmp_path / "run.csv"
    csv.write_text("time,mesh.F\n0,1\n1,2\n")
    with pytest.raises(life.LifeInputError, match="n_in"):
        L.read_cases([csv], [8.0])


def test_cli_end_to_end(tmp_path, capsys):
    """Three recorded steady cases (library runs, 0.15 s each) through ``hgrbs life``: the table, the JSON, the
    three figures at 300 dpi and 17 cm; the lifetime equals the sum of the cases by hand."""
    from PIL import Image
    from hgrbs_tools.cli import main
    paths = L.record_steady_cases([6.0, 10.0, 14.0], tmp_path / "cases", duration=0.15)
    rc = main(["life", *map(str, paths), "--out", str(tmp_path / "out"), "--class", "II", "--t-skip", "0.05"])
    out = capsys.readouterr().out
    assert rc == 0, out
    assert "bearing3" in out and "S_H" in out and "IEC 61400-4" in out
    import json
    js = json.loads((tmp_path / "out" / "life.json").read_text())
    hours = [c["hours"] for c in js["cases"]]
    D = sum(h / (pc["duration"] / 3600) * pc["bearing1"]["damage"] for h, pc in zip(hours, js["per_case"]))
    assert js["table"]["bearing1"]["damage"] == pytest.approx(D, rel=1e-12)
    for f in ("life_damage_per_bin", "life_load_duration", "life_rainflow_matrix"):
        with Image.open(tmp_path / "out" / f"{f}.png") as im:
            assert im.info["dpi"][0] == pytest.approx(300, abs=0.5)
            assert im.size[0] == pytest.approx(17 / 2.54 * 300, abs=3)
    # drawn under the figure standard's style checks: none found (save_figure refuses a figure with one)
    man = json.loads((tmp_path / "out" / "figures_manifest.json").read_text())
    assert all(man[f"{f}.png"]["style_findings"] == [] for f in ("life_damage_per_bin", "life_load_duration",
                                                                  "life_rainflow_matrix"))
    # a file without a wind speed is refused naming it
    rc = main(["life", str(tmp_path / "out" / "life.json"), "--out", str(tmp_path / "o2")])
    assert rc == 2 and "FILE" in capsys.readouterr().err


def test_committed_life_figures_pass_the_style_checks():
    """docs/life/*.png were drawn by ``hgrbs life --steady 4,...,24 --duration 2 --t-skip 0.2 --class II``
    (docs/life.md) under the style checks; their manifest records no finding and a numeric wind axis."""
    import json
    from pathlib import Path
    folder = Path(__file__).resolve().parents[1] / "docs" / "life"
    man = json.loads((folder / "figures_manifest.json").read_text())
    assert sorted(man) == sorted(p.name for p in folder.glob("*.png"))
    for name, m in man.items():
        assert m["width_cm"] == 17.0 and m["min_font_pt"] >= 8.0 and m["style_findings"] == [], name
