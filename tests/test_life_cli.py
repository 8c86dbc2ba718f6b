"""``hgrbs life``: the answer's CSV tables (LDD, Markov matrix, lifetime DELs, extremes, S0) on small sets, rainflow DELs (a sine, pCrunch on a random history), the IEC 61400-1 weighting by hand,
the input contract's refusals, and the command end to end on recorded steady cases (table and figures)."""
import csv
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
    # the annual energy: no electrical power in these cases, none given; with it, 8766 h x availability x
    # sum over the bins of P(bin) x the case's mean power
    assert lt.table["aep"] is None and lt.table["capacity_factor"] is None
    for c, P in zip(cases, (2e5, 1.2e6)):
        c.signals[L.AEP_CHANNEL] = np.full(c.t.shape, P) + np.sin(np.arange(c.t.size))   # the mean is what counts
    lt97 = L.lifetime(cases, k, C, availability=0.97)
    want = 8766 * 0.97 * sum(pr * float(np.mean(c.signals[L.AEP_CHANNEL])) for c, pr in zip(cases, prob))
    assert lt97.table["aep"] == pytest.approx(want, rel=1e-12)
    assert lt97.table["capacity_factor"] == pytest.approx(want / (1.5e6 * 8766), rel=1e-12)
    assert f"{want / 1e6:.5g} MWh" in L.format_table(lt97)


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


# ---------------------------------------------------------------------------------------------------------
# the tables: LDD, Markov matrix and DELs, extremes, S0; the command on a small DLC netCDF
# ---------------------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def p():
    return Parameters()


SCALE = 37.5          # [N m] the level step of the synthetic torque histories (the Markov range bins' width)


def _case(p, name, v, seed, n_in=300.0, dur=2.0, per_mesh=8, dt=None):
    """A case with every channel of the contract: a random input torque on 257 levels (SCALE apart, closed:
    it starts and ends at its maximum and holds level 0 and 256), the mesh force and bearing loads following
    it, sampled `per_mesh` times a mesh period."""
    f_mesh = n_in / 60 * 100
    dt = dt or 1.0 / (f_mesh * per_mesh)
    t = np.arange(int(round(dur / dt)) + 1) * dt
    rng = np.random.default_rng(seed)
    k = rng.integers(0, 257, t.size).astype(float)
    k[5], k[50] = 0.0, 256.0
    i = int(np.argmax(k))
    k = np.concatenate([k[i:], k[:i]])
    k[-1] = k[0]
    T = 20e3 + SCALE * k
    rb = p["gear1.teeth"] * p["mesh.m_n"] / math.cos(p["mesh.beta"]) / 2 * math.cos(math.atan(math.tan(p["mesh.alpha_n"]) / math.cos(p["mesh.beta"])))
    Fm = T / rb * (1 + 0.05 * np.sin(2 * np.pi * f_mesh * t))
    sig = {"shaft1.T": T, "shaft2.T": T / 4, "mesh.F": Fm}
    for j in range(1, 5):
        sig[f"bearing{j}.F_x"] = 0.1 * Fm
        sig[f"bearing{j}.F_y"] = 0.3 * Fm * (1 + 0.2 * j)
        sig[f"bearing{j}.F_z"] = 0.05 * Fm * j
        for c in "xyz":
            sig[f"bearing{j}.{c}"] = np.zeros(t.shape)
    return L.Case(name, t, sig, n_in, v, p, extra={"units": {"shaft1.T": "N.m", "mesh.F": "N"}})


def _read(path):
    with open(path) as fh:
        rows = list(csv.reader(fh))
    return rows[0], rows[1:]


def test_ldd_hours_and_markov_dels_against_hgrbs_life_and_pcrunch(p, tmp_path):
    """Three cases in two bins: the LDD's hours sum to the operating hours and its revolutions to the
    lifetime's; the Markov matrix's cycles give back the lifetime DELs (exactly, the history on its bins'
    centres); one case alone gives back the case's DEL that hgrbs life prints and pCrunch's (fatpack)."""
    from hgrbs_tools.loads import lifetime as L
    cases = [_case(p, "a", 8.0, 1), _case(p, "b", 8.0, 2), _case(p, "c", 14.0, 3, n_in=450.0)]
    lt = L.lifetime(cases, *L.class_weibull("II"))
    L.write_tables(lt, tmp_path, markov_bins=256)                  # max range 256 SCALE: bin width SCALE
    head, rows = _read(tmp_path / "ldd_input_torque.csv")
    assert head[:5] == ["T_low [N m]", "T_high [N m]", "T_mid [N m]", "hours [h]", "revolutions_input [rev]"]
    hours = sum(float(r[3]) for r in rows)
    revs = sum(float(r[4]) for r in rows)
    op = lt.table["operating_hours"]
    print(f"\nLDD: {hours:.6f} h of {op:.6f} operating hours")
    # to the CSV's 10 significant digits (the sums of the unrounded bins agree to 3e-14)
    assert hours == pytest.approx(op, rel=1e-9)
    assert revs == pytest.approx(sum(h / (pc["duration"] / 3600) * pc["revolutions1"]
                                     for h, pc in zip(lt.hours, lt.per_case)), rel=1e-9)
    edges, hb, rb = L.load_duration(lt.cases, lt.hours)
    assert hb.sum() == pytest.approx(op, rel=1e-13)
    head, rows = _read(tmp_path / "markov_input_torque.csv")
    assert head == ["range_low [N m]", "range_high [N m]", "range_mid [N m]", "mean_low [N m]", "mean_high [N m]",
                    "mean_mid [N m]", "cycles [-]"]
    rng_mid = np.array([float(r[2]) for r in rows])
    cyc = np.array([float(r[6]) for r in rows])
    N_eq = op * 3600.0
    ours = L.lifetime_dels(lt)["shaft1.T"]
    head, drows = _read(tmp_path / "dels_lifetime.csv")
    printed = {float(r[2]): float(r[4]) for r in drows if r[0] == "shaft1.T"}
    for m in L.DEL_EXPONENTS:
        from_markov = (np.sum(cyc * rng_mid ** m) / N_eq) ** (1 / m)
        print(f"lifetime DEL m = {m:g}: Markov {from_markov:.10g}, hgrbs life {ours[m]:.10g}")
        assert from_markov == pytest.approx(ours[m], rel=1e-9) and printed[m] == pytest.approx(ours[m], rel=1e-9)
    # one case alone: the lifetime weighting cancels; the case's DEL (hgrbs life) and pCrunch's
    pcrunch = pytest.importorskip("pCrunch", reason="pCrunch (NREL) is not installed: the independent check")
    one = L.lifetime([cases[2]], *L.class_weibull("II"))
    r_e, _m_e, H, N1 = L.markov_matrix(one.cases, one.hours, range_width=SCALE)
    x = cases[2].signals["shaft1.T"]
    dur = float(cases[2].t[-1] - cases[2].t[0])
    for m in L.DEL_EXPONENTS:
        mk = L.del_from_markov(r_e, H, m, N1)
        case_del = one.per_case[0]["DEL"]["shaft1.T"][m]
        theirs = pcrunch.FatigueParams(slope=m, units="N").compute_del(x, dur, rainflow_bins=SCALE * np.arange(-0.5, 257.0, 1.0))
        print(f"one case, m = {m:g}: Markov {mk:.10g}, hgrbs life {case_del:.10g}, pCrunch {theirs:.10g}")
        assert mk == pytest.approx(case_del, rel=1e-9) and mk == pytest.approx(theirs, rel=1e-6)


def test_extremes_and_static_safety_include_the_extreme_cases(p):
    """The extreme table gives each channel's max and min with case and time, over the fatigue and the extreme
    cases; S0 = C0 / P0max takes the extreme case's larger load."""
    from hgrbs_tools.loads import lifetime as L
    cases = [_case(p, "a", 8.0, 1), _case(p, "b", 14.0, 2)]
    gust = _case(p, "eog", 12.0, 4)
    i = 777
    for j in range(1, 5):
        gust.signals[f"bearing{j}.F_y"][i] *= 3.0
    gust.signals["shaft1.T"][i] = 1e5
    lt = L.lifetime(cases, *L.class_weibull("II"), extreme_cases=[gust])
    rows = {r["channel"]: r for r in L.extreme_table(cases + [gust])}
    assert rows["shaft1.T"]["max"] == 1e5 and rows["shaft1.T"]["max_case"] == "eog"
    assert rows["shaft1.T"]["max_time"] == pytest.approx(gust.t[i], rel=1e-15)
    mins = [(c.signals["shaft1.T"].min(), c.name) for c in cases + [gust]]
    assert rows["shaft1.T"]["min"] == min(mins)[0] and rows["shaft1.T"]["min_case"] == min(mins)[1]
    g = life.BearingGeometry.of(p, 2)
    Fr = math.hypot(gust.signals["bearing3.F_x"][i], gust.signals["bearing3.F_y"][i])
    P0 = max(0.5 * Fr + 0.38 * abs(gust.signals["bearing3.F_z"][i]), Fr)
    b = lt.table["bearing3"]
    assert b["P0_max"] == pytest.approx(P0, rel=1e-12) and b["P0_case"] == "eog"
    assert b["S0"] == pytest.approx(life.static_load_rating(g.D_w, g.D_pw, g.alpha_0, g.Z) / P0, rel=1e-12)
    assert rows["bearing3.P0"]["max"] == pytest.approx(P0, rel=1e-12)


def _write_dlc(path, cases, extreme, online=None):
    """A DLC netCDF in miniature (docs/life.md's contract: dims case x time, wind_speed, weight, case_name,
    n_in over case and time; the EOG-like case in the group 'extreme'); ``online``: per case the FMU's online
    sums (name -> value over the record: ``online_damage`` over case x damage, as hgrbs dlc writes it)."""
    import xarray as xr

    def ds_of(cs, online=None):
        names = list(cs[0].signals)
        data = {n: (("case", "time"), np.stack([c.signals[n] for c in cs]), {"units": "N.m" if n.endswith(".T") else "N"})
                for n in names}
        data["n_in"] = (("case", "time"), np.stack([np.full(c.t.shape, c.n_in) for c in cs]), {"units": "rpm"})
        data["wind_speed"] = ("case", np.array([c.wind_speed for c in cs]))
        data["weight"] = ("case", np.ones(len(cs)))
        data["case_name"] = ("case", np.array([c.name for c in cs]))
        data["status"] = ("case", np.ones(len(cs), int))
        coords = {"time": ("time", cs[0].t, {"units": "s"})}
        if online is not None:
            names = list(online[0])
            data["online_damage"] = (("case", "damage"), np.array([[o[n] for n in names] for o in online]))
            coords["damage"] = names
        return xr.Dataset(data, coords=coords)
    ds_of(cases, online).to_netcdf(path, engine="h5netcdf")
    ds_of([extreme]).to_netcdf(path, engine="h5netcdf", group="extreme", mode="a")


def test_cli_writes_the_tables_of_a_small_dlc_netcdf(p, tmp_path, capsys):
    """``hgrbs life dlc.nc --out DIR`` on a 3-case set with an extreme group, with the oil, temperature and
    cleanliness stated: every CSV with its header; the gears counted per engagement peak (the history resolves
    the mesh, 8 samples a period) come out below the time-averaged S; bad options refused naming them."""
    from hgrbs_tools.cli import main
    dt = 1 / (450 / 60 * 100 * 8)                               # one time grid: 8 samples a mesh period at 450 r/min
    cases = [_case(p, "dlc1.2_v08_s1", 8.0, 1, dur=1.0, dt=dt), _case(p, "dlc1.2_v08_s2", 8.0, 2, dur=1.0, dt=dt),
             _case(p, "dlc1.2_v14_s1", 14.0, 3, n_in=450.0, dur=1.0, dt=dt)]
    gust = _case(p, "eog_v11.97", 11.97, 4, dur=1.0, dt=dt)
    gust.signals["bearing3.F_y"][100] *= 4.0
    path = tmp_path / "dlc.nc"
    _write_dlc(path, cases, gust)
    out = tmp_path / "out"
    rc = main(["life", str(path), "--out", str(out), "--t-skip", "0", "--no-plots", "--oil-vg", "320",
               "--oil-nu100", "35", "--oil-temp", "65", "--cleanliness", "high"])
    text = capsys.readouterr().out
    assert rc == 0, text
    assert "L_nm, bearing 3" in text and "S0, bearing 3" in text and "per engagement peak" in text
    expected = {"bearings.csv": "bearing,C [N],C0 [N],C_u [N],e_C [-],nu [mm2/s],kappa [-],a_ISO [-]",
                "gears.csv": "gear,mode,method,damage [-],S [-],S_required [-],S_met [bool]",
                "ldd_input_torque.csv": "T_low [N m],T_high [N m],T_mid [N m],hours [h]",
                "markov_input_torque.csv": "range_low [N m],range_high [N m],range_mid [N m]",
                "dels_lifetime.csv": "channel,unit,m [-],N_eq [cycles],DEL_1Hz [unit],DEL_1e7 [unit]",
                "extremes.csv": "channel,unit,max [unit],max_case,max_time [s],min [unit],min_case,min_time [s]",
                "sensitivity.csv": "variant,k [-],C [m/s],availability [-],operating_hours [h],bearing1_damage [-]"}
    for name, head in expected.items():
        assert (out / name).read_text().splitlines()[0].startswith(head), name
    head, rows = _read(out / "bearings.csv")
    b3 = dict(zip(head, rows[2]))
    assert float(b3["e_C [-]"]) == 0.8                            # 'high', D_pw 140 mm >= 100: 0.8..0.9
    assert float(b3["nu [mm2/s]"]) == pytest.approx(life.oil_viscosity(65.0, 320.0, 35.0), rel=1e-9)
    assert b3["P0_case"] == "eog_v11.97"
    head, rows = _read(out / "gears.csv")
    g = {(r[0], r[1], r[2]): dict(zip(head, r)) for r in rows}
    for gear in ("gear1", "gear2"):
        for mode in ("root", "flank"):
            peak, avg = g[(gear, mode, "engagement peaks")], g[(gear, mode, "time-averaged")]
            assert peak["note"] == "" and float(peak["S [-]"]) < float(avg["S [-]"])
    # the sensitivity: the availability scales every damage and the hours alike (L10h unchanged); a site's
    # operating hours are 20 years x 8766 h x its Weibull probability of cut-in..cut-out
    import math
    head, rows = _read(out / "sensitivity.csv")
    sv = {r[0]: dict(zip(head, r)) for r in rows}
    base, a97 = sv["as set"], sv["availability 0.97"]
    for j in range(1, 5):
        assert float(a97[f"bearing{j}_damage [-]"]) == pytest.approx(0.97 * float(base[f"bearing{j}_damage [-]"]), rel=1e-9)
        assert float(a97[f"bearing{j}_L10h [h]"]) == pytest.approx(float(base[f"bearing{j}_L10h [h]"]), rel=1e-9)
    c1 = sv["IEC class I (V_ave 10 m/s, Rayleigh)"]
    C = 10.0 / math.gamma(1.5)
    F = lambda v: 1.0 - math.exp(-(v / C) ** 2)
    assert float(c1["C [m/s]"]) == pytest.approx(2 * 10.0 / math.sqrt(math.pi), rel=1e-9)
    assert float(c1["operating_hours [h]"]) == pytest.approx(20 * 8766 * (F(25.0) - F(3.0)), rel=1e-9)
    assert float(c1["bearing3_damage [-]"]) != pytest.approx(float(base["bearing3_damage [-]"]), rel=1e-3)
    assert len(rows) == 6
    head, rows = _read(out / "extremes.csv")
    ext = {r[0]: r for r in rows}
    assert ext["bearing3.F_y"][3] == "eog_v11.97" and "shaft1.T" in ext and "bearing2.P0" in ext
    rc = main(["life", str(path), "--out", str(out), "--t-skip", "0", "--no-plots", "--cleanliness", "spotless"])
    assert rc == 2 and "--cleanliness" in capsys.readouterr().err
    rc = main(["life", str(path), "--out", str(out), "--t-skip", "0", "--no-plots", "--oil-nu100", "400"])
    assert rc == 2 and "oil viscosities" in capsys.readouterr().err


def test_gears_per_engagement_from_the_fmu_sums_when_the_histories_are_coarse(p, tmp_path):
    """A DLC file whose histories do not resolve the mesh period (1 sample in 10 of a resolved run: 0.8 a
    period) but which carries the FMU's online sums (``online_damage``, here the resolved run's peaks, which the
    FMU's count equals: tests/test_life_online.py): the lifetime's per-engagement damage is theirs, weighted as
    the resolved histories' own count; a sum with coarse steps, or a record cut by --t-skip, is not used and
    the reason is given."""
    gf = life.gear_factors(p)
    dt = 1 / 6000.0                                   # 8 samples a mesh period at 450 r/min, 3000 intervals
    full = [_case(p, "dlc1.2_v08_s1", 8.0, 1, dur=0.5, dt=dt), _case(p, "dlc1.2_v14_s1", 14.0, 3, n_in=450.0, dur=0.5, dt=dt)]
    ref = L.lifetime(full, 2.0, 9.591, availability=1.0)
    assert ref.table["gear1"]["peaks_source"] == "the recorded histories"

    def online_of(c, coarse=0.0):
        pk = life.engagement_peaks(c.t, c.signals["mesh.F"], c.n_in, 100)
        g = life.gear_damage_peaks(pk["peaks"], gf)
        return {"gear1.damage_F_peaks": g["damage_F"][0], "gear1.damage_H_peaks": g["damage_H"][0],
                "gear2.damage_F_peaks": g["damage_F"][1], "gear2.damage_H_peaks": g["damage_H"][1],
                "mesh.engagements": float(pk["periods"]), "mesh.coarse_steps": coarse}

    def write(path, coarse=0.0):
        sub = [L.Case(c.name, c.t[::10], {n: v[::10] for n, v in c.signals.items()}, c.n_in, c.wind_speed, p)
               for c in full]
        path.unlink(missing_ok=True)
        _write_dlc(path, sub, sub[0], online=[online_of(c, coarse) for c in full])

    path = tmp_path / "coarse.nc"
    write(path)
    lt = L.lifetime(L.read_cases([path]), 2.0, 9.591, availability=1.0)
    for k in (1, 2):
        g, r = lt.table[f"gear{k}"], ref.table[f"gear{k}"]
        assert g["peaks_source"] == "the FMU's count at every internal step" and g["peaks_unresolved"] is None
        for key in ("F", "H"):
            # the weights: each case's damage over its record; the decimated record ends where the full one does
            assert g[f"peaks_damage_{key}"] == pytest.approx(r[f"peaks_damage_{key}"], rel=1e-9)
        assert g["peaks_cycles"] == pytest.approx(r["peaks_cycles"], rel=1e-9)
    cut = L.lifetime(L.read_cases([path], t_skip=0.1), 2.0, 9.591, availability=1.0)
    assert cut.table["gear1"]["peaks_S_F"] is None and "--t-skip 0.1 s cut" in cut.table["gear1"]["peaks_unresolved"]
    write(path, coarse=3.0)
    bad = L.lifetime(L.read_cases([path]), 2.0, 9.591, availability=1.0)
    assert bad.table["gear2"]["peaks_S_H"] is None
    assert "3 internal steps longer than a quarter mesh period" in bad.table["gear2"]["peaks_unresolved"]
    print(f"\nonline per-engagement S_H gear 2: {lt.table['gear2']['peaks_S_H']:.4g} "
          f"(histories {ref.table['gear2']['peaks_S_H']:.4g}); coarse: {bad.table['gear2']['peaks_unresolved'][:90]}")
