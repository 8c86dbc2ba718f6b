"""The studies behind the reproduction report: the library runs and sweeps, their numbers (``numbers.json``)
and the figure set (``hgrbs figures``).  The plots are ``hgrbs_tools.studies.figures``, the verdict rules
``hgrbs_tools.studies.claims``; every line reading here is ``hgrbs.analysis.find_lines`` (the one presence rule).
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from hgrbs.analysis import (FLOOR_DB, WITHIN_DB, base_frequencies, candidate_lines, derived_signal, find_lines,
                            find_lines_in_spectrum, hann_line, line_reading, signal_unit, skip_transient,
                            spectrum_of)
from hgrbs_tools.studies.claims import claims, render_report, rounded
from hgrbs_tools.studies.figures import (BAR_LINES, LATERAL_ALL, LATERAL_DRIVEN, LATERAL_DRIVING, TORSION,
                                 line_curves, spectrum_map, waterfall, waveforms_and_spectra)

CURVE_SIGNALS = LATERAL_ALL + TORSION + ("gear1.theta", "gear2.theta")
CURVE_LINES = BAR_LINES


def line_summary(res, names, t_skip: float, fmax: float = 1000.0, natural=None) -> dict:
    """Per signal: p-p, mean, the largest line, the present lines ranked, and the lines (amplitude, dB re
    the largest, dB over the floor, present) of every present line, every ``BAR_LINES`` label and every
    line 20 dB over its floor within 60 dB of the largest, in SI."""
    out = {}
    n_in = float(res.u[1])
    fr = dict(candidate_lines(base_frequencies(res.params, n_in)))
    for n in names:
        x = derived_signal(res, n)
        lines = find_lines(res.t, x, res.params, n_in, t_skip, fmax=fmax, unlabelled=3, natural=natural)
        rel = [ln for ln in lines if ln.present]
        top = max([ln.amplitude for ln in rel], default=float("nan"))
        f, a = spectrum_of(res.t, x, t_skip, fmax)
        d = {}
        for ln in lines:
            if ln.label.startswith(("peak", "fn=")):
                continue
            if ln.present or ln.label in BAR_LINES or (ln.ratio >= 10 and ln.level_db >= -60):
                d[ln.label] = {"a": ln.amplitude, "dB": ln.level_db,
                               "floor_dB": float(20 * np.log10(max(ln.ratio, 1e-300))), "present": ln.present}
        for lab in BAR_LINES:
            if lab not in d and lab in fr:
                amp = hann_line(f, a, fr[lab], 1)[0]
                d[lab] = {"a": amp, "dB": float(20 * np.log10(max(amp, 1e-300) / top)), "floor_dB": None,
                          "present": False}
        _, xs = skip_transient(res.t, x, t_skip)
        out[n] = {"p2p": float(np.ptp(xs)), "mean": float(np.mean(xs)), "top": top,
                  "unit": signal_unit(res, n),
                  "rank": [[ln.label, ln.amplitude] for ln in sorted(rel, key=lambda ln: -ln.amplitude)],
                  "unexplained": sum(1 for ln in rel if ln.label.startswith(("peak", "fn="))),
                  "lines": d}
    return out


def sweep_curves(ds, dim, params, signals=CURVE_SIGNALS, labels=CURVE_LINES, select: dict | None = None,
                 tag: str = "", n_fixed: float = 500.0) -> tuple[dict, dict]:
    """({"<tag>:<signal>@<label>": {"a": [...], "present": "1101...", "unit"}}, {"<tag>:<signal>": [top...]})
    from every case's spectrum through ``find_lines_in_spectrum`` (the presence rule); label "p-p" is the
    peak-to-peak (always present)."""
    select = dict(select or {})
    f = ds["frequency"].values
    fmax = float(ds.attrs["fmax"])
    pre = tag + ":" if tag else ""
    curves, tops = {}, {}
    for s in signals:
        if s not in ds["signal"].values:
            continue
        unit = ds.attrs["signal_units"].split(",")[list(ds["signal"].values).index(s)]
        A = {lab: [] for lab in labels}
        P = {lab: [] for lab in labels}
        top = []
        for v in ds[dim].values:
            a = ds["spectrum"].sel(signal=s, **{dim: v}, **select).values.astype(float)
            n = float(v) if dim == "n_in" else n_fixed
            if not np.all(np.isfinite(a)):
                for lab in labels:
                    A[lab].append(None)
                    P[lab].append(False)
                top.append(None)
                continue
            lines = find_lines_in_spectrum(f, a, params, n, fmax=fmax, unlabelled=0)
            pres = [ln.amplitude for ln in lines if ln.present]
            top.append(max(pres) if pres else None)
            fr = dict(candidate_lines(base_frequencies(params, n)))
            for lab in labels:
                ln = line_reading(lines, lab)
                if ln is None:
                    A[lab].append(hann_line(f, a, fr[lab], 1)[0])
                    P[lab].append(False)
                else:
                    A[lab].append(ln.amplitude)
                    P[lab].append(ln.present)
        for lab in labels:
            curves[f"{pre}{s}@{lab}"] = {"a": A[lab], "present": "".join("1" if p else "0" for p in P[lab]),
                                         "unit": unit}
        pp = ds["p2p"].sel(signal=s, **select).transpose(dim).values
        curves[f"{pre}{s}@p-p"] = {"a": [float(v) for v in pp], "present": "1" * len(pp), "unit": unit}
        tops[f"{pre}{s}"] = top
    return curves, tops


def _fmt(v, unit=None, sig=3):
    from hgrbs_tools.studies.claims import fmt
    return fmt(v, unit, sig)


SPEED_ITEMS = [("gear1.x", ("f1", "f3", "f_t", "f_m")), ("gear1.y", ("f2", "f1", "f_t", "f_m")),
               ("gear1.z", ("f2", "f1", "f3", "f_m")), ("gear2.x", ("f2", "f4", "f_m")),
               ("gear2.y", ("f1", "f2", "f_m")), ("gear2.z", ("f1", "f4", "f_m")), ("bearing1.z", ("f3",)),
               ("bearing3.x", ("f4", "f_t")), ("gear2.theta", ("f2",)), ("shaft1.twist", ("f1", "f2", "f_t", "f_m")),
               ("shaft2.twist", ("f1", "f2", "f_m")), ("mesh.DTE", ("f1", "f2", "f_m", "f_t"))]
ECC_ITEMS = [("gear1.x", ("f1", "f2", "f3", "f_t")), ("gear1.y", ("f1", "f2", "2f1", "f_t", "f_m")),
             ("gear1.z", ("f1", "f3")), ("gear2.x", ("f2", "f1")), ("gear2.y", ("f1", "2f2", "f_m")),
             ("gear2.z", ("f1", "f2-f1", "2f2", "3f2")), ("shaft1.twist", ("f1", "f2", "f_t", "f_m")),
             ("shaft2.twist", ("f1", "f2", "f_t", "f_m")), ("mesh.DTE", ("f1", "f2", "f_m", "f_t"))]
CL_ITEMS = [("gear1.x", ("f1", "2f1", "f_t", "p-p")), ("gear1.y", ("f2", "f_m", "f3", "f_t", "p-p")),
            ("gear1.z", ("f1", "f2", "f3")), ("gear2.x", ("f2",)), ("gear2.y", ("f2", "f_m", "p-p")),
            ("gear2.z", ("f1",)), ("bearing3.x", ("f4",)), ("shaft1.twist", ("f_t", "p-p")),
            ("shaft2.twist", ("p-p",)), ("mesh.DTE", ("f1", "f2", "f_m", "p-p"))]
TORSION_MAP = TORSION + ("gear2.theta",)
GEAR_ANGLES = ("gear1.theta", "gear2.theta")         # the paper's θ1, θ2 (Figs. 7, 10, 12, 15, 17, 19)
TORSION_FIG = GEAR_ANGLES + TORSION                  # Figs. 7, 10, 15: the angles, then twists and the DTE


def make_all(out_dir, data_dir=None, t_end: float = 2.5, t_skip: float = 0.5, speeds=None, rhos=None,
             gammas=None, scan=None, campbell_speeds=None, scheduler=None, n_workers=None, progress: bool = True,
             log=print, report=None, template=None, runup: dict | None = None) -> list[Path]:
    """Produce the figure set into ``out_dir``; sweep datasets go to ``data_dir`` (reused: a rerun computes
    only missing cases).  Writes ``numbers.json`` (every value the report quotes, the claims' texts and
    verdicts) and ``campbell_crossings.txt``; renders ``template`` (default ``out_dir/
    reproduction.template.md`` when it exists) into ``report``.  Returns the PNG paths."""
    import time
    from hgrbs_tools.studies.campbell import campbell
    from hgrbs.model import GearStage
    from hgrbs.params import Parameters
    from hgrbs_tools.studies.sweep import SweepSpec, run_sweep

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    data = Path(data_dir) if data_dir else out / "data"
    data.mkdir(parents=True, exist_ok=True)
    speeds = list(speeds) if speeds is not None else list(np.arange(300.0, 901.0, 20.0))
    rhos = list(rhos) if rhos is not None else list(np.linspace(0.0, 1e-4, 11))
    gammas = list(gammas) if gammas is not None else list(np.linspace(0.0, 1e-4, 11))
    scan = list(scan) if scan is not None else list(np.arange(470.0, 571.0, 5.0))
    campbell_speeds = list(campbell_speeds) if campbell_speeds is not None else speeds
    p0 = Parameters()
    paths = []
    numbers = {"t_end": t_end, "t_skip": t_skip, "floor_db": FLOOR_DB, "within_db": WITHIN_DB, "range_db": 60.0,
               "df": 1.0 / (t_end - t_skip)}
    fr500 = p0.frequencies(500.0)
    numbers["f500"] = {k: round(float(fr500[k]), 2) for k in ("f1", "f2", "f3", "f4", "f_t", "f_m")}

    # Campbell diagrams first: their natural frequencies label the spectra and the maps
    fmax_c = max(2000.0, 1.1 * p0.frequencies(max(campbell_speeds))["f_m"])
    camp = campbell(campbell_speeds, p0, fmax=fmax_c)
    camp1 = campbell(campbell_speeds, p0.replace({"clearance_model": 1}), fmax=fmax_c)
    nat = camp.natural[int(np.argmin(np.abs(camp.speeds - 500))), :]
    p = out / "campbell.png"
    camp.plot(p, fmax=fmax_c)
    paths.append(p)
    for key, c in (("campbell", camp), ("campbell_cm1", camp1)):
        numbers[key] = {"fmax": fmax_c, "natural_at_500": [round(float(v), 1) for v in
                                                           c.natural[int(np.argmin(np.abs(c.speeds - 500))), :]],
                        "crossings": [{"excitation": x.excitation, "n_in": round(x.n_in, 1),
                                       "frequency": round(x.frequency, 1), "mode": x.mode, "dofs": list(x.dofs)}
                                      for x in c.crossings]}
    (out / "campbell_crossings.txt").write_text(
        f"# clearance_model 0 (default), modes to {fmax_c:g} Hz, speeds {campbell_speeds[0]:g}-{campbell_speeds[-1]:g} r/min\n"
        + camp.crossings_table() + "\n\n# clearance_model 1\n" + camp1.crossings_table() + "\n")
    numbers["natural_text"] = ", ".join(f"{v:.1f}" for v in nat)

    # single runs through the library
    runs = {}
    single = (("500", 500.0, 5e-5, {}), ("700", 700.0, 5e-5, {}), ("500_rho100", 500.0, 1e-4, {}),
              ("500_Tr0", 500.0, 5e-5, {"torque.T_r": 0.0}), ("700_Tr0", 700.0, 5e-5, {"torque.T_r": 0.0}),
              ("500_beta0", 500.0, 5e-5, {"mesh.beta": 0.0}), ("500_cm1", 500.0, 5e-5, {"clearance_model": 1}),
              ("700_cm1", 700.0, 5e-5, {"clearance_model": 1}))
    for key, n_in, rho, over in single:
        m = GearStage(p0.replace(over) if over else p0)
        runs[key] = m.simulate(t_end, 1e-4, m.inputs(n_in=n_in, rho_1=rho, rho_2=rho))
        log(f"run {key}: done")

    def fmax_of(r):    # spectra shown to past the mesh frequency
        return max(1000.0, 100.0 * math.ceil(1.1 * r.params.frequencies(float(r.u[1]))["f_m"] / 100.0))

    for key, figs in (("500", (5, 6, 7)), ("700", (8, 9, 10))):
        r = runs[key]
        for fig_no, names in zip(figs, (LATERAL_DRIVING, LATERAL_DRIVEN, TORSION_FIG)):
            p = out / f"fig{fig_no:02d}_{key}rpm_{'torsion' if names is TORSION_FIG else names[0].split('.')[0]}.png"
            paths.append(waveforms_and_spectra(r, names, p, t_skip, fmax=fmax_of(r), natural=nat))
    # Figs. 13-15 as the paper draws them (waveform and spectrum at 100 µm), the 50 µm waveform dashed behind
    for fig_no, names in zip((13, 14, 15), (LATERAL_DRIVING, LATERAL_DRIVEN, TORSION_FIG)):
        p = out / f"fig{fig_no:02d}_rho100_{'torsion' if names is TORSION_FIG else names[0].split('.')[0]}.png"
        r = runs["500_rho100"]
        paths.append(waveforms_and_spectra(r, names, p, t_skip, fmax=fmax_of(r), natural=nat, ref=runs["500"]))
    sig = LATERAL_ALL + TORSION + ("gear1.theta", "gear2.theta", "mesh.F")
    numbers["runs"] = {k: line_summary(r, sig, t_skip, fmax=fmax_of(r), natural=nat) for k, r in runs.items()}

    # sweeps on dask
    kw = dict(t_end=t_end, t_skip=t_skip)
    fmax_speed = max(1000.0, 100.0 * math.ceil(1.05 * p0.frequencies(max(speeds))["f_m"] / 100.0))
    sweeps = {
        "speed": SweepSpec({"n_in": speeds}, fmax=fmax_speed, **kw),
        "speed_cm1": SweepSpec({"n_in": speeds}, fmax=fmax_speed, base={"clearance_model": 1}, **kw),
        "f4scan": SweepSpec({"n_in": scan}, fmax=400.0, **kw),
        "eccentricity": SweepSpec({"rho": rhos}, **kw),
        "clearance": SweepSpec({"clearance_model": [0, 1], "gamma_0": gammas}, **kw),
    }
    ds = {}
    cluster = None
    from dask.distributed import Client
    if scheduler is None:
        from hgrbs_tools.common.cluster import local_cluster
        cluster = local_cluster(n_workers)
        client = Client(cluster)
    else:
        client = Client(scheduler)
    try:
        numbers["workers"] = len(client.scheduler_info()["workers"])
        for name, spec in sweeps.items():
            t0 = time.perf_counter()
            ds[name] = run_sweep(spec, data / f"{name}.nc", client=client, progress=progress, log=log)
            numbers[f"{name}_sweep"] = {"cases": len(spec.cases()), "computed": int(ds[name].attrs["computed"]),
                                        "wall_s": round(time.perf_counter() - t0, 1),
                                        "case_wall_sum_s": round(float(np.nansum(ds[name]["wall_time"].values)), 1)}
    finally:
        client.close()
        if cluster is not None:
            cluster.close()

    # maps
    sp, sp1, ec, cl = ds["speed"], ds["speed_cm1"], ds["eccentricity"], ds["clearance"]
    for fig_no, d, dim, signals, extra in (
            (11, sp, "n_in", LATERAL_ALL, {}),
            (12, sp, "n_in", TORSION_MAP, {"ncols": 2, "panel_cm": 5.2}),
            (16, ec, "rho", LATERAL_ALL, {}),
            (17, ec, "rho", TORSION_MAP, {"ncols": 2, "panel_cm": 5.2}),
            (18, cl, "gamma_0", LATERAL_ALL, {"select": {"clearance_model": 0}}),
            (19, cl, "gamma_0", TORSION, {"side_by_side": "clearance_model", "ncols": 2})):
        tag = {11: "speed", 12: "speed", 16: "eccentricity", 17: "eccentricity", 18: "clearance", 19: "clearance"}[fig_no]
        p = out / f"fig{fig_no:02d}_map_{tag}_{'lateral' if signals is LATERAL_ALL else 'torsion'}.png"
        if fig_no == 19:
            extra = {"side_by_side": "clearance_model", "ncols": 2}
            # 3 signals x 2 models: one row per signal
        paths.append(spectrum_map(d, signals, p, dim, params=p0, natural=nat, **extra))
    p = out / "fig18_map_clearance_lateral_cm1.png"
    paths.append(spectrum_map(cl, LATERAL_ALL, p, "gamma_0", select={"clearance_model": 1}, params=p0, natural=nat))

    # the paper's own form of Figs. 11, 12, 16-19: 3-D spectra, linear amplitude (the maps above: supplements)
    for fig_no, d, dim, signals, extra in (
            (11, sp, "n_in", LATERAL_ALL, {}), (12, sp, "n_in", GEAR_ANGLES, {}),
            (16, ec, "rho", LATERAL_ALL, {}), (17, ec, "rho", GEAR_ANGLES, {}),
            (18, cl, "gamma_0", LATERAL_ALL, {"select": {"clearance_model": 0}}),
            (19, cl, "gamma_0", GEAR_ANGLES, {"side_by_side": "clearance_model"})):
        tag = {11: "speed", 12: "speed", 16: "eccentricity", 17: "eccentricity", 18: "clearance", 19: "clearance"}[fig_no]
        p = out / f"fig{fig_no:02d}_3d_{tag}_{'lateral' if signals is LATERAL_ALL else 'torsion'}.png"
        paths.append(waterfall(d, signals, p, dim=dim, fmax=float(d.attrs["fmax"]), log=False, **extra))

    # line curves with presence (the report's rules read these)
    def block(d, dim, select_sets=({},)):
        B = {dim: [float(v) for v in d[dim].values], "curves": {}, "top": {}}
        for sel in select_sets:
            tag = "".join(f"cm{int(v)}" for k, v in sel.items() if k == "clearance_model")
            c, t = sweep_curves(d, dim, p0, select=sel, tag=tag)
            B["curves"].update(c)
            B["top"].update(t)
        return B
    numbers["speed"] = block(sp, "n_in")
    numbers["speed_cm1"] = block(sp1, "n_in")
    numbers["eccentricity"] = block(ec, "rho")
    numbers["clearance"] = block(cl, "gamma_0", ({"clearance_model": 0}, {"clearance_model": 1}))
    units = {s: signal_unit(runs["500"], s) for s in CURVE_SIGNALS}
    ratio = p0.ratio
    marks = {"gear1.x": [(500, "f1 min")], "gear1.y": [(500, "f2 peak")], "gear1.z": [(650, "f2 peak")],
             "gear2.x": [(2000 / ratio, "f2 peak")], "gear2.z": [(2600 / ratio, "f1 peak")],
             "gear2.theta": [(600, "f2 min")], "shaft1.twist": [(2400 / ratio, "f1 peak")],
             "shaft2.twist": [(600, "f2 min")]}
    x_sp = np.array(numbers["speed"]["n_in"])
    paths.append(line_curves(SPEED_ITEMS, "n_in", x_sp, "r/min", out / "fig11_lines_speed.png",
                             numbers["speed"]["curves"], numbers["speed"]["top"], marks=marks, units=units))
    paths.append(line_curves(ECC_ITEMS, "rho", np.array(numbers["eccentricity"]["rho"]) * 1e6, "µm",
                             out / "fig16_lines_eccentricity.png", numbers["eccentricity"]["curves"],
                             numbers["eccentricity"]["top"], marks={"gear1.x": [(60, "min")]}, units=units))
    paths.append(line_curves(CL_ITEMS, "gamma_0", np.array(numbers["clearance"]["gamma_0"]) * 1e6, "µm",
                             out / "fig18_lines_clearance.png", numbers["clearance"]["curves"],
                             numbers["clearance"]["top"], set_tags=("cm0", "cm1"), styles=("-", "--"),
                             set_names=("clearance model 0", "clearance model 1"),
                             marks={"gear2.x": [(60, "f2 min")]}, units=units))

    # beyond: the f4 peak of gear2.z from the fine scan, against the modes
    sc = ds["f4scan"]
    c4, _ = sweep_curves(sc, "n_in", p0, signals=("gear2.z",), labels=("f4",))
    a4 = np.array(c4["gear2.z@f4"]["a"], float)
    k = int(np.nanargmax(a4))
    n_pk = float(sc["n_in"].values[k])
    f4_pk = p0.frequencies(n_pk)["f4"]
    j = int(np.argmin(np.abs(nat - f4_pk)))
    numbers["f4scan"] = {"n_in": [float(v) for v in sc["n_in"].values], "gear2.z@f4": [float(v) for v in a4],
                         "present": c4["gear2.z@f4"]["present"],
                         "n_peak": n_pk, "f4_at_peak": round(f4_pk, 1), "mode": round(float(nat[j]), 1),
                         "mode_dofs": ", ".join(camp.dofs[j]) if camp.dofs else "",
                         "a_peak": _fmt(float(a4[k]), "m"),
                         "a_500": _fmt(float(a4[int(np.argmin(np.abs(sc['n_in'].values - 500)))]), "m"),
                         "range": f"{scan[0]:g}-{scan[-1]:g}", "step": f"{scan[1] - scan[0]:g}"}

    if runup is not None:
        numbers["runup"] = runup

    numbers = rounded(numbers)      # the claims read what numbers.json holds, so a reader can recompute them
    (out / "numbers.json").write_text(json.dumps(numbers, indent=1, ensure_ascii=False))   # kept if claims fail
    numbers["claims"] = claims(numbers, p0)
    from hgrbs_tools.studies.claims import rules_table
    numbers["rules_table"] = rules_table()
    if runup is not None:
        from hgrbs_tools.studies.runup import cuts_table, steady_state_check
        numbers["runup"]["steady"] = steady_state_check(numbers)
        numbers["runup"]["cuts_table"] = cuts_table(numbers["runup"])
    numbers = rounded(numbers)
    (out / "numbers.json").write_text(json.dumps(numbers, indent=1, ensure_ascii=False))
    tpl = Path(template) if template else out / "reproduction.template.md"
    if report is not None and tpl.exists():
        Path(report).write_text(render_report(tpl.read_text(encoding="utf-8"), numbers), encoding="utf-8")
        log(f"report: {report}")
    return paths
