"""``hgrbs dlc`` (hgrbs_tools.loads.dlc): the DLC machinery on a tiny set (2 turbulent cases and the EOG, 12 s records
after an 8 s transient, 2 dask workers): the file's layout (docs/life.md's contract), the extreme case kept out of
the fatigue set, resume computes nothing twice and retries a failed case, a failed case recorded with its error,
``hgrbs life`` reading the file with damage equal to the FMU's online sums, the figures at the project's standard,
bad input refused naming the option."""
import json
import math
from pathlib import Path

import numpy as np
import pytest

from hgrbs import ParameterError

distributed = pytest.importorskip("distributed", reason="dask.distributed is needed for hgrbs dlc")
ROOT = Path(__file__).resolve().parents[1]
SSP = ROOT / "build" / "DrivetrainRotorCut.ssp"      # the DLCs' default system (hgrbs_tools.loads.dlc.DEFAULT_SSP)
# 8 s of start-up transient: a turbulent start far from the mean wind (seed 2 at 8 m/s starts in a 5 m/s lull)
# swings the mesh force to 3.7x its later mean in the first 2 s; those few peaks would dominate the gears' damage
TINY = dict(bins=[8.0, 14.0], record=12.0, transient=8.0)
# hgrbs life on the file's histories (the default: every step of the system, 10 ms for DrivetrainRotorCut.ssp;
# the figures below were measured on 2 ms histories of Drivetrain.ssp) against the FMU's online sums.
# A sample every dt_out estimates the time average of P^3 (bearings) and of the stress to the 8.7 / 13.2 (gears):
# sampling noise of the periodic stage loads against the sampling.  Measured on the 8 m/s case of this set:
# 2 ms within 0.06 % (bearings) / 0.46 % (gears) for three sampling phases; 5 ms and 10 ms up to 0.6 % / 3.7 %
# (docs/dlc.md), hence the 2 ms default; this test's two cases: 0.05 % / 0.45 %.  Allowed: bearings 0.3 %,
# gears 1 % (0.11 % on S_F = D^(-1/8.7)).
DAMAGE_RTOL = {"bearing": 3e-3, "gear": 1e-2}


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """The tiny set: 8 and 14 m/s (seed 1), the EOG, and a second extreme case made to fail (a stage step the
    FMU refuses: it fails at initialisation, so the test stays cheap, and in the extreme group the fatigue set
    stays complete for hgrbs life); then the same run again.  Returns what the tests read."""
    if not SSP.is_file():
        pytest.skip(f"{SSP} is not built (python build_fmu.py)")
    from hgrbs_tools.loads.dlc import DLCCase, DLCSpec, run_dlc
    spec = DLCSpec(**TINY)
    cases = spec.cases()
    bad = DLCCase("eog_bad_step", "EOG", cases[-1].wind_speed, 1, 0.0, cases[-1].gust_V, cases[-1].gust_t0,
                  extra={"GearStage.solver.h": (5e-4, "s", "Real")})
    path = tmp_path_factory.mktemp("dlc") / "dlc.nc"
    logged = []
    from hgrbs_tools.common.cluster import local_cluster
    cluster = local_cluster(2)
    client = distributed.Client(cluster)
    try:
        first = run_dlc(spec, path, client=client, progress=False, log=logged.append, cases=cases + [bad])
        from hgrbs_tools.loads.dlc import open_dlc
        after_first = open_dlc(path)
        second = run_dlc(spec, path, client=client, progress=False, log=logged.append, cases=cases + [bad])
    finally:
        client.close()
        cluster.close()
    return dict(spec=spec, path=path, first=first, after_first=after_first, second=second, logged=logged)


def test_a_failed_case_is_recorded_and_the_others_go_on(run):
    fat, ext = run["after_first"]
    assert dict(zip(fat["case_name"].values, fat["status"].values)) == {"dlc1.2_v08.00_s1": 1, "dlc1.2_v14.00_s1": 1}
    assert dict(zip(ext["case_name"].values, ext["status"].values)) == {"eog_v11.97": 1, "eog_bad_step": -1}
    err = str(ext["error"].sel(case="eog_bad_step").values)
    assert "solver.h" in err, err                       # the FMU's own refusal, naming the variable
    assert np.all(np.isnan(ext["mesh.F"].sel(case="eog_bad_step").values))
    assert run["first"][0].attrs["failed"] == 1 and run["first"][0].attrs["computed"] == 3
    assert sum("eog_bad_step failed" in m and "solver.h" in m for m in run["logged"]) == 2   # and retried


def test_rerun_skips_finished_cases_and_retries_the_failed_one(run):
    fat0, ext0 = run["after_first"]
    fat, ext = run["second"]
    # the failed case is run again (and fails again), the finished ones are not
    assert (fat.attrs["computed"], fat.attrs["skipped"], fat.attrs["failed"]) == (0, 3, 1)
    for ds, ds0, name in ((fat, fat0, "dlc1.2_v08.00_s1"), (fat, fat0, "dlc1.2_v14.00_s1"), (ext, ext0, "eog_v11.97")):
        # not recomputed: the wall time and the record are the first run's, bit for bit
        assert float(ds["wall_time"].sel(case=name)) == float(ds0["wall_time"].sel(case=name))
        assert np.array_equal(ds["mesh.F"].sel(case=name).values, ds0["mesh.F"].sel(case=name).values)
    assert not Path(str(run["path"]) + ".parts").exists()


def test_the_file_holds_the_life_contract_and_the_case_statistics(run):
    from hgrbs.life import required_channels
    from hgrbs_tools.loads.dlc import open_dlc
    fat, ext = open_dlc(run["path"])
    spec = run["spec"]
    assert fat.sizes["case"] == 2 and ext.sizes["case"] == 2
    nt = int(round(spec.record / spec.dt_out)) + 1
    assert fat.sizes["time"] == nt
    assert np.allclose(fat["time"].values, spec.transient + spec.dt_out * np.arange(nt))
    for n in (*required_channels(), "n_in"):
        assert fat[n].dims == ("case", "time") and fat[n].attrs["units"]
    assert fat["n_in"].attrs["units"] == "rpm" and fat["mesh.F"].attrs["units"] == "N"
    assert sorted(fat["wind_speed"].values) == [8.0, 14.0]
    assert list(fat["weight"].values) == [1.0, 1.0]
    assert "param.mesh.m_n" in fat.attrs and "param.gear1.teeth" in fat.attrs
    # statistics of the 1 ms record: ordered, and the stage's interval maxima (every internal step) bound them
    mn, mean, mx, sd = (fat[v].values for v in ("min", "mean", "max", "std"))
    assert np.all(mn <= mean + 1e-9 * np.abs(mean)) and np.all(mean <= mx + 1e-9 * np.abs(mx)) and np.all(sd >= 0)
    ch = list(fat["channel"].values)
    st = list(fat["statistic"].values)
    F_sampled_max = mx[:, ch.index("mesh.F")]
    F_step_max = fat["interval_statistics"].values[:, st.index("mesh.F_max")]
    assert np.all(F_step_max >= F_sampled_max) and np.all(F_step_max < 1.2 * F_sampled_max)
    # (the two compiled paths, the interval statistics and the output at a communication point, may round
    # differently: tests/_compare.py's 64 ulps)
    assert np.all(fat["interval_statistics"].values[:, st.index("mesh.F_min")]
                  <= mn[:, ch.index("mesh.F")] * (1 + 1e-12))
    # the 10 ms history is a sample of the 1 ms record: its mean is the record's to a small part of the std
    for n in ("mesh.F", "n_in", "Rotor.n_rotor", "Generator.T_gen"):
        j = ch.index(n)
        h = fat[n].values.astype(float)
        assert np.all(np.abs(h.mean(axis=1) - mean[:, j]) < 0.05 * sd[:, j] + 1e-6 * np.abs(mean[:, j])), n
    # the turbine: more power at 14 m/s than at 8 (12 s records of one seed: the 8 m/s one of the rotor-effective
    # wind sits in a gust, 1.1 MW against 1.5 MW at 14 m/s)
    p = mean[:, ch.index("Generator.P_el")]
    ws = fat["wind_speed"].values
    assert p[ws == 14.0].min() > 1.2 * p[ws == 8.0].max()


def test_the_eog_is_the_iec_gust_and_stays_out_of_the_fatigue_set(run):
    from hgrbs_tools.loads.dlc import eog_gust, open_dlc, rated_wind_speed
    fat, ext = open_dlc(run["path"])
    v_r = rated_wind_speed()
    assert v_r == pytest.approx(11.97, abs=0.01)                   # docs/turbine.md: 11.97 m/s
    # IEC 61400-1 6.3.3.2 by hand for this turbine: sigma_1 = 0.16 (0.75 V + 5.6), D = 70 m, Lambda_1 = 42 m,
    # V_e1 = 0.8 x 1.4 x 42.5 m/s (the min is the turbulence term)
    sigma1 = 0.16 * (0.75 * v_r + 5.6)
    assert eog_gust(v_r) == pytest.approx(min(1.35 * (0.8 * 1.4 * 42.5 - v_r), 3.3 * sigma1 / (1 + 0.1 * 70 / 42)),
                                          rel=1e-12)
    assert eog_gust(v_r) == pytest.approx(6.597, abs=1e-3)
    assert set(ext["dlc"].values) == {"EOG"} and "EOG" not in set(fat["dlc"].values)
    # the wind of the record: steady v_r, the gust's peak +0.74 V_gust at t0 + T/2 (IEC's Mexican hat)
    v = ext["Wind.v"].sel(case="eog_v11.97").values.astype(float)
    gV = float(ext["gust_V"].sel(case="eog_v11.97"))
    assert v.max() - v_r == pytest.approx(0.74 * gV, rel=2e-3)
    assert v[0] == pytest.approx(v_r, abs=1e-4)


def test_hgrbs_life_reads_the_file_and_matches_the_online_damage(run, tmp_path):
    from hgrbs_tools.cli import main
    from hgrbs_tools.loads.dlc import open_dlc
    path = run["path"]
    assert main(["life", str(path), "--t-skip", "0", "--no-plots", "--out", str(tmp_path)]) == 0
    out = json.loads((tmp_path / "life.json").read_text())
    assert sorted(c["name"] for c in out["cases"]) == ["dlc1.2_v08.00_s1", "dlc1.2_v14.00_s1"]   # no extreme
    fat, _ = open_dlc(path)
    dn = list(fat["damage"].values)
    worst = {"bearing": 0.0, "gear": 0.0}
    for c, d in zip(out["cases"], out["per_case"]):          # what hgrbs life computed from the file
        online = fat["online_damage"].sel(case=c["name"]).values
        for comp, key in [(f"bearing{j}", k) for j in range(1, 5) for k in ("damage", "damage_balls")] + \
                         [(f"gear{k}", s) for k in (1, 2) for s in ("damage_F", "damage_H")]:
            ref = online[dn.index(f"{comp}.{key}")]
            assert ref > 0
            kind = comp.rstrip("1234")
            worst[kind] = max(worst[kind], abs(d[comp][key] / ref - 1))
    print(f"\nhgrbs life on the {fat.attrs['dt_out'] * 1e3:g} ms histories / online damage - 1, worst: bearings "
          f"{worst['bearing']:.2e}, gears {worst['gear']:.2e} ({fat.sizes['case']} cases, {run['spec'].record:g} s "
          "records)")
    for kind, tol in DAMAGE_RTOL.items():
        assert worst[kind] < tol, kind


def test_figures_from_the_file_at_the_project_standard(run, tmp_path):
    from PIL import Image

    from hgrbs_tools.cli import main
    assert main(["dlc", "--figures-only", str(run["path"]), "--fig-dir", str(tmp_path)]) == 0
    man = json.loads((tmp_path / "figures_manifest.json").read_text())
    assert set(man) == {"dlc_turbine.png", "dlc_stage.png", "dlc_timeseries.png"}
    for name, m in man.items():
        assert m["width_cm"] == 17.0 and m["min_font_pt"] >= 8.0
        with Image.open(tmp_path / name) as im:
            assert tuple(round(x) for x in im.info["dpi"]) == (300, 300)


def test_a_file_of_other_settings_is_refused_naming_the_setting(run):
    from hgrbs_tools.loads.dlc import DLCSpec, run_dlc
    with pytest.raises(ParameterError, match="record"):
        run_dlc(DLCSpec(**{**TINY, "record": 10.0}), run["path"], progress=False)


@pytest.mark.parametrize("kw, option", [(dict(bins=[2.0]), "--bins"), (dict(bins=[26.0]), "--bins"),
                                        (dict(seeds=0), "--seeds"), (dict(record=0.0), "--record"),
                                        (dict(dt_out=0.0015), "--dt-out"), (dict(bins=[8.0, 8.0]), "--bins")])
def test_bad_input_is_refused_naming_the_option(kw, option):
    from hgrbs_tools.loads.dlc import DLCSpec
    with pytest.raises(ParameterError, match=option):
        DLCSpec(**{**TINY, **kw})


def test_cli_refuses_bad_bins_and_seeds(capsys, tmp_path):
    from hgrbs_tools.cli import main
    assert main(["dlc", str(tmp_path / "x.nc"), "--bins", "2,8"]) == 2
    assert "--bins" in capsys.readouterr().err
    assert main(["dlc", str(tmp_path / "x.nc"), "--seeds", "0"]) == 2
    err = capsys.readouterr().err
    assert "--seeds" in err and "0" in err
    assert not (tmp_path / "x.nc").exists()


def test_full_set_is_dlc_1_2():
    from hgrbs_tools.cli.dlc import spec_from_args
    from hgrbs_tools.cli import build_parser
    spec = spec_from_args(build_parser().parse_args(["dlc", "--full"]))
    assert spec.bins == [4.0 + 2 * k for k in range(11)] and spec.seeds == 6 and spec.record == 600.0
    assert len(spec.cases()) == 67 and spec.cases()[-1].dlc == "EOG"
    assert spec.t_turb() >= spec.t_end                   # the turbulence does not repeat inside a case
    assert math.isclose(spec.gust_t0(), spec.transient + 10.0)


def test_committed_dlc_figures_meet_the_standard_and_are_shown():
    """docs/dlc/*.png: 17 cm at 300 dpi read back from the PNG, >= 8 pt from the manifest, each shown in docs/dlc.md."""
    from PIL import Image
    folder = ROOT / "docs" / "dlc"
    man = json.loads((folder / "figures_manifest.json").read_text())
    text = (ROOT / "docs" / "dlc.md").read_text(encoding="utf-8")
    names = sorted(p.name for p in folder.glob("*.png"))
    assert names == ["dlc_stage.png", "dlc_timeseries.png", "dlc_turbine.png"]
    for name in names:
        with Image.open(folder / name) as im:
            dpi = im.info["dpi"]
            assert min(dpi) >= 299.5
            assert abs(im.size[0] / dpi[0] * 2.54 - 17.0) < 0.1
        assert man[name]["min_font_pt"] >= 8.0 and man[name]["texts"] > 10
        assert f"(dlc/{name})" in text, f"{name} is not shown in docs/dlc.md"


def _synthetic_dlc(n_t: int = 400):
    """A DLC file's datasets in miniature (the fields ``dlc.figures`` reads), with a pitch whose mean − std
    falls below 0 in the lowest bins (the committed figure's defect) and bearings of distinct loads."""
    import xarray as xr
    rng = np.random.default_rng(1)
    ws = np.array([6.0, 8.0, 10.0, 12.0, 14.0, 18.0, 22.0])
    chans = (["Generator.P_el", "Rotor.n_rotor", "Rotor.pitch", "Generator.T_gen", "mesh.F"]
             + [f"bearing{j}.F_{c}" for j in range(1, 5) for c in "rz"])
    vr = 11.4
    mean = np.zeros((ws.size, len(chans)))
    for i, v in enumerate(ws):
        frac = min(1.0, (v / vr) ** 3)
        pitch = 0.002 if v < vr else 0.02 * (v - vr)
        mean[i] = [1.5e6 * frac, 18 * min(1, v / vr) + 7, pitch, 6e5 * frac, 4e5 * frac]\
            + [1e4 * (j + 1) * frac + 2e3 for j in range(4) for _ in "rz"]
    std = np.abs(mean) * 0.08
    std[:, chans.index("Rotor.pitch")] = 0.01          # mean - std < 0 below rated
    t = np.arange(n_t) * 0.01
    data = {"status": ("case", np.ones(ws.size, int)), "wind_speed": ("case", ws), "seed": ("case", np.ones(ws.size, int)),
            "case_name": ("case", np.array([f"dlc12_{v:g}ms_s1" for v in ws])),
            "mean": (("case", "channel"), mean), "std": (("case", "channel"), std),
            "min": (("case", "channel"), mean - 2 * std), "max": (("case", "channel"), mean + 2 * std),
            "interval_statistics": (("case", "statistic"), mean[:, [chans.index("mesh.F")]] * 1.3)}
    for n, base in (("Wind.v", 14.0), ("Rotor.n_rotor", 25.0), ("Rotor.pitch", 0.05), ("Generator.T_gen", 6e5),
                    ("bearing3.F_x", 3e4), ("bearing3.F_y", 1e4)):
        data[n] = (("case", "time"), base * (1 + 0.05 * rng.standard_normal((ws.size, n_t))))
    ds = xr.Dataset(data, coords={"channel": chans, "statistic": ["mesh.F_max"], "time": t})
    ds.attrs.update(record=4.0, transient=8.0, dt_out=0.01, v_rated=vr)
    return ds


def test_dlc_figures_pass_the_style_checks_on_a_synthetic_file(tmp_path):
    """The DLC figures under the figure standard's style checks (``plotting.style_findings``, run by
    ``save_figure``: it refuses a figure with a finding): numeric wind axes, a rated-speed line, the pitch's
    bars clipped at 0, every series telling itself apart in greyscale.  A synthetic file: the committed
    docs/dlc PNGs need the turbine run (not regenerated here)."""
    from hgrbs_tools.loads.dlc import figures
    ds = _synthetic_dlc()
    paths = figures(ds, None, tmp_path)
    man = json.loads((tmp_path / "figures_manifest.json").read_text())
    assert {p.name for p in paths} == {"dlc_turbine.png", "dlc_stage.png", "dlc_timeseries.png"}
    for p in paths:
        assert man[p.name]["style_findings"] == [] and man[p.name]["min_font_pt"] >= 8.0, p.name


def test_dlc_pitch_bars_stop_at_zero_and_rated_line_is_drawn():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from hgrbs_tools.loads.dlc import _against_wind
    ds = _synthetic_dlc()
    fig, ax = plt.subplots()
    _against_wind(ax, ds, None, "Rotor.pitch", 1.0, lower=0.0)
    from matplotlib.collections import LineCollection
    segs = [s for c in ax.collections if isinstance(c, LineCollection) for s in c.get_segments()]
    assert segs and min(float(np.min(s[:, 1])) for s in segs) >= 0.0        # no bar below 0
    m = ds["mean"].sel(channel="Rotor.pitch").values
    sd = ds["std"].sel(channel="Rotor.pitch").values
    assert np.any(m - sd < 0)            # the data would have gone below: the clip is what keeps it
    plt.close(fig)


def test_discon_for_a_set(tmp_path, capsys):
    """``hgrbs dlc --discon FILE``: every case's parameter set binds the controller's String parameter
    discon_in to it (the runner takes it from the case's .ssv, as ``hgrbs ssp run --set`` does), and the set's
    settings carry it and its hash, so a resume with another DISCON.IN is refused; a missing file is refused
    naming --discon."""
    if not SSP.is_file():
        pytest.skip(f"{SSP} is not built (python build_fmu.py)")
    import shutil
    from hgrbs.ssv import write_ssv
    from hgrbs_tools.cli import main
    from hgrbs_tools.loads.dlc import DLCSpec, case_values
    from hgrbs_tools.hosts.ssp_runner import SSPRunner
    src = ROOT / "ssp" / "Drivetrain" / "rosco"
    for f in ("DISCON.IN", "Cp_Ct_Cq.txt"):
        shutil.copy2(src / f, tmp_path / f)
    spec = DLCSpec(**TINY, discon=tmp_path / "DISCON.IN")
    vals = case_values(spec.cases()[0], spec)
    assert vals["Controller.discon_in"] == (str((tmp_path / "DISCON.IN").resolve()), "", "String")
    with SSPRunner(SSP, [write_ssv(tmp_path / "case.ssv", vals, name="case")]) as r:
        assert r.values["Controller"]["discon_in"][0] == str((tmp_path / "DISCON.IN").resolve())
    s = spec.settings()
    assert s["discon"] == str((tmp_path / "DISCON.IN").resolve()) and len(s["discon_sha1"]) == 16
    assert DLCSpec(**TINY).settings()["discon"] == "" and "Controller.discon_in" not in case_values(
        DLCSpec(**TINY).cases()[0], DLCSpec(**TINY))
    with pytest.raises(ParameterError, match="--discon"):
        DLCSpec(**TINY, discon=tmp_path / "none.IN")
    assert main(["dlc", str(tmp_path / "x.nc"), "--discon", str(tmp_path / "none.IN")]) == 2
    assert "--discon" in capsys.readouterr().err and not (tmp_path / "x.nc").exists()


def test_an_overspeed_trip_is_roscos_shutdown_and_is_flagged(tmp_path, run):
    """The safety system is ROSCO's own shutdown (turbine.yaml: SD_EnableGenSpeed at +25 %): with its threshold
    lowered to rated generator speed (``--discon``, nothing else changed) a 14 m/s case trips when armed, the blades
    feather to 90 deg at 10 deg/s and the torque ramps down, the record is a shutdown's (no power at the end),
    and the flags say SHUTDOWN; the committed DISCON.IN has the trip at +25 % and the tiny set's cases end in
    none."""
    import re
    import shutil
    from hgrbs_tools.loads import dlc as D
    from hgrbs_tools.loads.dlc import DLCSpec, open_dlc, run_dlc
    src = ROOT / "ssp" / "Drivetrain" / "rosco"
    text = (src / "DISCON.IN").read_text()
    ref = float(re.search(r"^(\S+)\s+! VS_RefSpd", text, re.M).group(1))
    sd = re.search(r"^(\S+)(\s+! SD_MaxGenSpd)", text, re.M)
    assert float(sd.group(1)) == pytest.approx((1.0 + D.TRIP_OVERSPEED) * ref, rel=1e-5)
    assert int(re.search(r"^(\S+)\s+! SD_EnableGenSpeed", text, re.M).group(1)) == 1
    assert int(re.search(r"^(\S+)\s+! SD_Mode", text, re.M).group(1)) == 1
    # armed after the start-up transient the cases discard
    assert float(re.search(r"^(\S+)\s+! SD_TimeActivate", text, re.M).group(1)) == D.DEFAULT_TRANSIENT
    (tmp_path / "DISCON.IN").write_text(text[:sd.start()] + f"{0.99 * ref:.4f}" + text[sd.start(2):])
    shutil.copy2(src / "Cp_Ct_Cq.txt", tmp_path / "Cp_Ct_Cq.txt")
    # trips when armed (30 s), feathered past 81 deg 7 s later, the torque at 0 10 s later: record 41..45 s
    spec = DLCSpec(bins=[14.0], record=4.0, transient=41.0, extreme=False, discon=tmp_path / "DISCON.IN")
    fat, _ = run_dlc(spec, tmp_path / "trip.nc", progress=False, log=lambda m: None, n_workers=1)
    assert int(fat["status"].values[0]) == 1
    pitch = fat["Rotor.pitch"].values[0]
    assert pitch.min() > 0.9 * 1.57                                  # feathered from 9 s on (10 deg/s)
    assert np.abs(fat["Generator.P_el"].values[0]).max() < 0.05 * 1.5e6
    (r,) = D.safety_flags(fat)
    assert r["shutdown"] and "SHUTDOWN" in D.format_safety([r]) and "1 ended in a shutdown" in D.format_safety([r])
    fat0, ext0 = open_dlc(run["path"])
    assert not any(x["shutdown"] for x in D.safety_flags(fat0) + D.safety_flags(ext0))


def test_every_case_reports_its_peak_overspeed_time_off_the_table_and_trip(run):
    """Per finished case: the peak rotor speed (the record's max at every 1 ms step: at least the 2 ms
    history's, within 0.1 %) and its overspeed over rated, the time off the rotor table in the record (the
    running total's increase, between 0 and the record), and the trip flag at +25 % (the DTU controller's):
    a case made to peak at +30 % is flagged TRIP and counted, the tiny set's own cases are not."""
    from hgrbs_tools.loads import dlc as D
    from hgrbs_tools.turbine.definition import read_turbine
    fat, ext = D.open_dlc(run["path"])
    rated = read_turbine()["rated_rotor_speed"]
    rows = D.safety_flags(fat) + D.safety_flags(ext)
    assert len(rows) == 3                                   # 2 turbulent + the EOG (the failed case has none)
    for r in rows:
        ds = fat if r["case"] in list(fat["case_name"].values) else ext
        k = list(ds["case_name"].values).index(r["case"])
        h = float(ds["Rotor.n_rotor"].values[k].max())
        assert h <= r["peak_rpm"] * (1 + 1e-6) and r["peak_rpm"] == pytest.approx(h, rel=1e-3)
        assert r["overspeed"] == pytest.approx(r["peak_rpm"] / rated - 1.0, rel=1e-12)
        assert 0.0 <= r["t_off_table"] <= run["spec"].record and not r["trip"]
    text = D.format_safety(rows)
    assert "0 of 3 case(s) past the trip, 0 ended in a shutdown" in text and "TRIP" not in text
    hot = fat.copy(deep=True)
    j = list(hot["channel"].values).index("Rotor.n_rotor")
    hot["max"].values[0, j] = 1.30 * rated
    flagged = D.safety_flags(hot)
    assert flagged[0]["trip"] and flagged[0]["overspeed"] == pytest.approx(0.30) and not flagged[1]["trip"]
    text = D.format_safety(flagged)
    assert "TRIP" in text and "1 of 2 case(s) past the trip" in text and "SHUTDOWN" not in text
