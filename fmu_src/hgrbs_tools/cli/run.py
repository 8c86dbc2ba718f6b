"""``hgrbs run``: the main job.  Builds the FMU if needed, runs the reference case through fmpy, writes the
waveform and spectrum figures and a summary (static state, natural frequencies, spectral lines, speed).

    hgrbs run [--out results/reference] [--stop 2.5] [--step 1e-4] [--set NAME=VALUE ...] [--library]
"""
from __future__ import annotations

import json
import time
from pathlib import Path

FIG_GROUPS = {
    "gear1": ("gear1.x", "gear1.y", "gear1.z", "gear1.theta"),
    "gear2": ("gear2.x", "gear2.y", "gear2.z", "gear2.theta"),
    "bearing1": ("bearing1.x", "bearing1.y", "bearing1.z", "bearing1.F_y"),
    "bearing3": ("bearing3.x", "bearing3.y", "bearing3.z", "bearing3.F_y"),
    "mesh": ("mesh.F", "mesh.delta", "T_out", "n_out"),
}
PRIMARY = ("f1", "f2", "2f1", "2f2", "3f2", "f2-f1", "f2+f1", "f3", "f4", "f_t", "f_m", "f_m-f2", "f_m+f2",
           "f_m-f1", "f_m+f1")
LINE_SIGNALS = ("gear1.x", "gear1.y", "gear1.z", "gear1.theta", "gear2.x", "gear2.y", "bearing1.z", "bearing3.x",
                "mesh.F")


def register(sub) -> None:
    ap = sub.add_parser("run", help="main job: build the FMU, run the reference case through fmpy, "
                                    "write figures and a summary")
    ap.add_argument("--out", default="results/reference", help="output folder (default %(default)s)")
    ap.add_argument("--stop", type=float, default=2.5, help="simulated time [s] (default %(default)s)")
    ap.add_argument("--step", type=float, default=1e-4, help="communication/output step [s] (default %(default)s)")
    ap.add_argument("--skip", type=float, default=0.5, help="transient skipped by the spectra [s]")
    ap.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                    help="override a parameter or input (repeatable)")
    ap.add_argument("--fmu", default=None, help="FMU to run (default build/HelicalGearStage.fmu, built if missing)")
    ap.add_argument("--library", action="store_true", help="run the library instead of the FMU")
    ap.set_defaults(func=run)


def _overrides(items):
    from hgrbs.params import SPEC, Parameters
    from hgrbs_tools.common.values import parse_number
    out = {}
    for it in items:
        name, value = parse_number(it)
        if name not in SPEC:
            raise SystemExit(f"hgrbs run: --set {it!r}: '{name}' is not a parameter or input of the gear stage")
        out[name] = value
    Parameters(out)     # validates: a bad value is reported with its range
    return out


def run(args) -> int:
    from hgrbs import GearStage, Parameters
    from hgrbs.analysis import PRESENCE_RULE, find_lines, lines_table
    from hgrbs_tools.common.plotting import plot_spectra, plot_waveforms

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    ov = _overrides(args.set)
    params = Parameters(ov)
    model = GearStage(params)
    u = model.inputs()

    # static state and modes from the library (the same kernel the FMU runs)
    st = model.static_equilibrium(u)
    so = dict(zip(_names(), model.static_outputs(st)))
    modes = model.linearize(st)
    freqs = params.frequencies()

    t0 = time.perf_counter()
    if args.library:
        res = model.simulate(args.stop, args.step, u=u)
        host = "library (hgrbs.GearStage.simulate)"
    else:
        from hgrbs_tools.hosts.fmpy_host import ensure_fmu, simulate
        fmu = ensure_fmu(args.fmu)
        res = simulate(fmu, stop=args.stop, step=args.step, start_values=ov)
        host = f"fmpy simulate_fmu on {fmu}"
    wall = time.perf_counter() - t0

    lines = {name: freqs[name] for name in ("f1", "f2", "f3", "f4", "f_t", "f_m")}
    figs = []
    for group, names in FIG_GROUPS.items():
        figs.append(plot_waveforms(res, names, out / f"{group}_waveform.png", t_skip=args.skip,
                                       title=f"{group}: waveforms at {params['n_in']:g} r/min"))
        figs.append(plot_spectra(res, names, out / f"{group}_spectrum.png", t_skip=args.skip, fmax=1000.0,
                                     lines=lines, title=f"{group}: amplitude spectra (Hann, after {args.skip:g} s)"))
    csv_path = res.to_csv(out / "reference.csv")

    w = res.window(args.skip)
    drift = float(w["load.theta"][-1] - w["load.theta"][0])
    report = [f"# Reference case: {params['n_in']:g} r/min, T_in = {params['T_in']:g} N.m, "
              f"rho = {params['rho_1'] * 1e6:g}/{params['rho_2'] * 1e6:g} um",
              "", f"run: {host}, {args.stop:g} s at a {args.step:g} s step in {wall:.2f} s wall "
              f"({args.stop / wall:.1f} x real time, solver {model.solver.method} h = {model.solver.h:g} s)",
              "", "## Static equilibrium (mean loads)",
              f"residual {st.residual:.2e} N; mesh force {so['mesh.F']:.1f} N (T_in/r_b1 = "
              f"{params['T_in'] / params.base_radius(1):.1f} N), deflection {so['mesh.delta'] * 1e6:.3f} um",
              "bearing loads [kN]: " + "; ".join(
                  f"b{j} ({so[f'bearing{j}.F_x'] / 1e3:.2f}, {so[f'bearing{j}.F_y'] / 1e3:.2f}, "
                  f"{so[f'bearing{j}.F_z'] / 1e3:.2f})" for j in range(1, 5)),
              "", "## Natural frequencies of the linearisation [Hz]",
              ", ".join(f"{f:.1f}" for f in modes.frequencies),
              "", "## Excitation frequencies [Hz]",
              ", ".join(f"{k} = {v:.2f}" for k, v in freqs.items() if not k.startswith("bearing")),
              "", f"torsional rigid-body drift of load.theta over the analysed window: {drift:.3e} rad",
              "", "## Spectral lines (after the transient; the paper's named lines)", "",
              f"Present: {PRESENCE_RULE} (`hgrbs.analysis.PRESENCE_RULE`, the rule of docs/reproduction.md)."]
    summary = {"host": host, "wall_s": wall, "realtime_factor": args.stop / wall, "static_residual_N": st.residual,
               "static": so, "natural_frequencies_Hz": modes.frequencies.tolist(), "excitation_Hz": freqs,
               "load_theta_drift_rad": drift, "lines": {}}
    for sig in LINE_SIGNALS:
        found = [ln for ln in find_lines(res.t, res[sig], params, t_skip=args.skip, fmax=1000.0,
                                         unlabelled=0) if ln.label in PRIMARY]
        scale, unit = (1e6, "um") if res.unit(sig) == "m" else (1.0, res.unit(sig))
        report += ["", f"### {sig}", "```", lines_table(found, scale, unit), "```"]
        summary["lines"][sig] = [ln.as_dict() for ln in found]
    report += ["", "figures: " + ", ".join(p.name for p in figs), f"data: {csv_path.name}"]
    (out / "summary.md").write_text("\n".join(report) + "\n")
    (out / "summary.json").write_text(json.dumps(summary, indent=1, default=float))
    print("\n".join(report))
    print(f"\nwrote {out / 'summary.md'} and {len(figs)} figures in {out}")
    return 0


def _names():
    from hgrbs.dofs import OUTPUT_NAMES
    return OUTPUT_NAMES
