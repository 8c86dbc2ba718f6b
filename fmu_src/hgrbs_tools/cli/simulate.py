"""``hgrbs simulate``: run the gear stage FMU through fmpy, write the results (CSV or netCDF), the waveform
and spectrum figures next to them, and print the spectral lines found.

    hgrbs simulate                                   # reference case, 2 s at 0.1 ms, build/simulate/result.csv
    hgrbs simulate --set n_in=700 --set rho_1=1e-4 --stop 1 --out /tmp/run.nc
    hgrbs simulate --ssv case.ssv --fmu build/HelicalGearStage.fmu
"""
from __future__ import annotations

import sys
from pathlib import Path

DEFAULT_SIGNALS = ("mesh.F", "gear1.x", "gear1.y", "bearing1.F_y")


def register(subparsers) -> None:
    ap = subparsers.add_parser("simulate", help="run the gear stage FMU through fmpy (results, figures, lines)",
                               description=__doc__.split("\n\n")[0])
    ap.add_argument("--fmu", type=Path, default=None,
                    help="the FMU (default build/HelicalGearStage.fmu, built if missing)")
    ap.add_argument("--ssv", type=Path, default=None, help="SSP parameter set (.ssv) with start values")
    ap.add_argument("--set", dest="sets", action="append", default=[], metavar="NAME=VALUE",
                    help="start value of an input or parameter (repeatable; applied after --ssv)")
    ap.add_argument("--stop", type=float, default=2.0, help="stop time [s] (default 2)")
    ap.add_argument("--step", type=float, default=1e-4, help="communication step = output interval [s] (default 1e-4)")
    ap.add_argument("--out", type=Path, default=Path("build/simulate/result.csv"),
                    help="results file, .csv or .nc (default build/simulate/result.csv)")
    ap.add_argument("--signals", default=",".join(DEFAULT_SIGNALS),
                    help="outputs to plot and analyse, comma separated (default %(default)s)")
    ap.add_argument("--t-skip", type=float, default=None,
                    help="transient left out of spectra and plots [s] (default min(0.5, stop/4))")
    ap.add_argument("--input", type=Path, default=None, metavar="SERIES.csv",
                    help="drive the inputs from a time series: a 'time' column and a column per input, headers "
                         "'NAME' (the FMU's unit) or 'NAME [unit]', e.g. 'T_in [kN.m]'")
    ap.add_argument("--record", default=None, metavar="NAME,...",
                    help="outputs to record, comma separated (default: all outputs)")
    ap.add_argument("--fmax", type=float, default=1000.0, help="highest frequency of spectra and lines [Hz]")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")
    ap.add_argument("--no-plots", action="store_true", help="do not write the PNG figures")
    ap.set_defaults(func=cmd_simulate)


def _check_grid(stop: float, step: float) -> None:
    from hgrbs.params import ParameterError
    if not (step > 0 and step == step and step != float("inf")):
        raise ParameterError("--step", step, "finite, > 0 s")
    if not (stop > 0 and stop != float("inf")):
        raise ParameterError("--stop", stop, "finite, > 0 s")
    if stop / step < 8:
        raise ParameterError("--stop", stop, f"at least 8 steps of --step = {step:g} s")


def write_results(res, out: Path) -> Path:
    """CSV (Result.to_csv) or netCDF (xarray, h5netcdf engine) with units and the start values."""
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    if out.suffix == ".csv":
        return res.to_csv(out)
    if out.suffix in (".nc", ".nc4", ".h5"):
        import xarray as xr
        ds = xr.Dataset({n: ("time", res[n], {"units": res.unit(n)}) for n in res.names},
                        coords={"time": ("time", res.t, {"units": "s"})})
        if res.params is not None:
            ds.attrs.update({f"param.{k}": v for k, v in res.params.items()})
        if res.u is not None:
            from hgrbs.dofs import INPUT_NAMES
            ds.attrs.update({f"input.{n}": float(v) for n, v in zip(INPUT_NAMES, res.u)})
        ds.to_netcdf(out, engine="h5netcdf")
        return out
    from hgrbs.params import ParameterError
    raise ParameterError("--out", str(out), "a file name ending in .csv or .nc", reason="not a supported format")


def cmd_simulate(args) -> int:
    from hgrbs.analysis import PRESENCE_RULE, find_lines, lines_table
    from hgrbs_tools.hosts.fmpy_host import (FMUHostError, _plain, ensure_fmu, parse_set, read_input_series, simulate, start_values,
                           variables)
    from hgrbs.params import ParameterError
    from hgrbs_tools.common.plotting import display, plot_spectra, plot_waveforms

    try:
        _check_grid(args.stop, args.step)
        if args.out.suffix not in (".csv", ".nc", ".nc4", ".h5"):
            raise ParameterError("--out", str(args.out), "a file name ending in .csv or .nc",
                                 reason="not a supported format")
        fmu = ensure_fmu(args.fmu)
        fvars = variables(fmu)
        sv = start_values(ssv=args.ssv, sets=parse_set(args.sets, fvars), fmu=fmu)
        series = read_input_series(args.input, fvars) if args.input is not None else None
        record = None
        if args.record:
            record = [s.strip() for s in args.record.split(",") if s.strip()]
            for s in record:
                if s not in fvars or fvars[s].causality != "output":
                    raise ParameterError("--record", s, "output names of the FMU", reason="not an output")
        signals = [s.strip() for s in args.signals.split(",") if s.strip()]
        if record is not None:
            signals = [s for s in signals if s in record] or record[:4]
        for s in signals:
            if s not in fvars or fvars[s].causality != "output":
                raise ParameterError("--signals", s, "output names of the FMU, e.g. " + ", ".join(DEFAULT_SIGNALS),
                                     reason="not an output")
    except (ParameterError, ValueError, FileNotFoundError) as exc:
        print(f"hgrbs simulate: {_plain(exc)}", file=sys.stderr)
        return 2
    print(f"FMU {fmu}")
    if sv:
        print("start values: " + ", ".join(f"{k}={v}" for k, v in sv.items()))
    try:
        res = simulate(fmu, stop=args.stop, step=args.step, start_values=sv, output=record, input=series,
                       progress=False if args.no_progress else None)
    except FMUHostError as exc:
        # the FMU's own messages (error, discard, fatal) are part of the exception's text: always shown
        print(f"hgrbs simulate: the FMU refused the run: {_plain(exc)}", file=sys.stderr)
        return 1
    out = write_results(res, args.out)
    print(f"results {out}  ({len(res.t)} points, {len(res.names)} outputs)")
    t_skip = args.t_skip if args.t_skip is not None else min(0.5, args.stop / 4)
    if res.params is None:
        print("hgrbs simulate: the start values are not a valid parameter set; no line identification",
              file=sys.stderr)
        return 1
    n_in = float(res.u[1])
    fr = res.params.frequencies(n_in)
    if not args.no_plots:
        stem = out.with_suffix("")
        lines = {k: fr[k] for k in ("f1", "f2", "f3", "f4", "f_t", "f_m")}
        w = plot_waveforms(res, signals, f"{stem}_waveforms.png", t_skip=t_skip,
                               title=f"gear stage FMU, n_in = {n_in:g} rpm")
        s = plot_spectra(res, signals, f"{stem}_spectra.png", t_skip=t_skip, fmax=args.fmax, lines=lines,
                             title=f"gear stage FMU, n_in = {n_in:g} rpm")
        print(f"figures {w} {s}")
    print("excitation frequencies [Hz]: " + ", ".join(f"{k} = {fr[k]:.2f}"
                                                       for k in ("f1", "f2", "f3", "f4", "f_t", "f_m")))
    for sig in signals:
        found = [ln for ln in find_lines(res.t, res[sig], res.params, n_in=n_in, t_skip=t_skip, fmax=args.fmax)
                 if ln.present]
        scale, unit = display(res.unit(sig))
        print(f"\nspectral lines of {sig} (t > {t_skip:g} s, up to {args.fmax:g} Hz; present: {PRESENCE_RULE}):")
        print(lines_table(found, scale=scale, unit=unit) if found else "  none above the threshold")
    return 0
