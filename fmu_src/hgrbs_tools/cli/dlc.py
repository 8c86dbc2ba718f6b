"""``hgrbs dlc``: IEC 61400-1 design load cases of the turbine around the gear stage on Dask (docs/dlc.md).

    hgrbs dlc                                   # default: 4 bins (6, 10, 14, 20 m/s) x 1 seed, 60 s records, + EOG
    hgrbs dlc --full results/dlc_full.nc        # DLC 1.2: bins 4..24 m/s x 6 seeds, 600 s records, + EOG
    hgrbs dlc --scheduler tcp://host:8786       # on an existing dask cluster
    hgrbs dlc --figures --fig-dir docs/dlc      # run (or resume), then the figures
    hgrbs dlc --figures-only results/dlc.nc     # the figures of an existing file
"""
from __future__ import annotations

import sys
from pathlib import Path

DEFAULT_OUT = Path("results/dlc/dlc.nc")


def register(sub) -> None:
    from hgrbs_tools.loads import dlc as D
    ap = sub.add_parser("dlc", help="IEC 61400-1 DLC 1.2 (normal turbulence) + the EOG at rated on Dask: one netCDF "
                                    "and its figures", description=__doc__.split("\n\n")[0])
    ap.add_argument("output", nargs="?", type=Path, default=DEFAULT_OUT,
                    help=f"the netCDF (default {DEFAULT_OUT}); a rerun with the same file skips finished cases")
    ap.add_argument("--full", action="store_true",
                    help=f"the full DLC 1.2 set: every 2 m/s bin cut-in..cut-out, {D.FULL_SEEDS} seeds, "
                         f"{D.FULL_RECORD:g} s records (options given explicitly still win)")
    ap.add_argument("--bins", default=None,
                    help="DLC 1.2 wind speeds [m/s]: '6,10,14,20' or '4:24:2' (default "
                         + ",".join(f"{v:g}" for v in D.DEFAULT_BINS) + ")")
    ap.add_argument("--seeds", type=int, default=None, help="turbulence seeds per bin, 1..N (default 1)")
    ap.add_argument("--record", type=float, default=None,
                    help=f"record per case after the transient [s] (default {D.DEFAULT_RECORD:g}; --full "
                         f"{D.FULL_RECORD:g})")
    ap.add_argument("--transient", type=float, default=D.DEFAULT_TRANSIENT,
                    help=f"start-up transient discarded [s] (default {D.DEFAULT_TRANSIENT:g})")
    ap.add_argument("--dt-out", type=float, default=None,
                    help=f"interval of the stored histories [s] (default: every step, and at least "
                         f"{D.DEFAULT_DT_OUT:g}: 10 ms for DrivetrainRotorCut.ssp, 2 ms for Drivetrain.ssp; hgrbs "
                         "life's damage from 10 ms histories is within 0.1 %% (bearings) and 0.5 %% (gears) of the "
                         "FMU's online sums on 600 s records, a few %% on the gears of short ones, docs/dlc.md)")
    ap.add_argument("--i-ref", type=float, default=None, help="turbulence category I_ref (default: the turbine's)")
    ap.add_argument("--no-extreme", action="store_true", help="without the extreme operating gust case")
    ap.add_argument("--ssp", type=Path, default=D.DEFAULT_SSP,
                    help="the system (default build/DrivetrainRotorCut.ssp, the turbine cut across the rotor's "
                         "inertia; build/Drivetrain.ssp: the reference five-FMU system at 1 ms)")
    ap.add_argument("--step", type=float, default=None,
                    help="base communication step [s] (default: the package's own, 10 ms for "
                         "DrivetrainRotorCut.ssp, 1 ms for Drivetrain.ssp; a package's step multiples are kept)")
    ap.add_argument("--discon", type=Path, default=None, metavar="FILE",
                    help="another ROSCO DISCON.IN for every case (the controller's String parameter discon_in; "
                         "its rotor table path relative to it); default: the one the controller FMU ships")
    ap.add_argument("--scheduler", default=None, help="address of an existing dask scheduler (default: a "
                                                      "LocalCluster)")
    ap.add_argument("--workers", type=int, default=None, help="LocalCluster worker processes (default: all cores)")
    ap.add_argument("--no-progress", action="store_true")
    ap.add_argument("--figures", action="store_true", help="the figures after the run")
    ap.add_argument("--figures-only", type=Path, default=None, metavar="FILE",
                    help="only the figures of an existing DLC file (no run)")
    ap.add_argument("--fig-dir", type=Path, default=None,
                    help="folder of the figures (default: beside the netCDF, <name>_figures)")
    ap.set_defaults(func=cmd_dlc)


def spec_from_args(args):
    from hgrbs_tools.loads import dlc as D
    from hgrbs_tools.common.values import parse_values
    bins = parse_values(args.bins) if args.bins else (D.full_bins() if args.full else list(D.DEFAULT_BINS))
    seeds = args.seeds if args.seeds is not None else (D.FULL_SEEDS if args.full else 1)
    record = args.record if args.record is not None else (D.FULL_RECORD if args.full else D.DEFAULT_RECORD)
    return D.DLCSpec(bins=bins, seeds=seeds, record=record, transient=args.transient, dt_out=args.dt_out,
                     extreme=not args.no_extreme, i_ref=args.i_ref, ssp=args.ssp, discon=args.discon,
                     step=args.step)


def cmd_dlc(args) -> int:
    from hgrbs_tools.loads import dlc as D
    if args.figures_only is not None:
        fat, ext = D.open_dlc(args.figures_only)
        out = args.fig_dir or args.figures_only.with_name(args.figures_only.stem + "_figures")
        for p in D.figures(fat, ext, out):
            print(p)
        return 0
    spec = spec_from_args(args)
    cases = spec.cases()
    print(f"hgrbs dlc: {len(cases)} cases ({len(spec.bins)} bins x {spec.seeds} seed(s)"
          + (" + EOG at rated" if spec.extreme else "") + f"), {spec.transient:g} s transient + {spec.record:g} s "
          f"record each at a {spec.step * 1e3:g} ms step -> {args.output}")
    fat, ext = D.run_dlc(spec, args.output, scheduler=args.scheduler, n_workers=args.workers,
                         progress=not args.no_progress)
    ok = fat["status"].values == 1
    rtf = [float(x) for ds in (fat, ext) if ds is not None for x, s in zip(ds["realtime_factor"].values,
                                                                          ds["status"].values) if s == 1]
    if rtf:
        print(f"real-time factor per case (simulated / wall, in its worker): {min(rtf):.2f}..{max(rtf):.2f}x")
    rows = [r for ds in (fat, ext) if ds is not None for r in D.safety_flags(ds)]
    if rows:
        print(D.format_safety(rows))
    if args.figures and ok.any():
        out = args.fig_dir or args.output.with_name(args.output.stem + "_figures")
        for p in D.figures(fat, ext, out):
            print(p)
    failed = int(fat.attrs.get("failed", 0))
    if failed:
        print(f"hgrbs dlc: {failed} case(s) failed (status -1, 'error' holds the message); a rerun retries them",
              file=sys.stderr)
    return 1 if failed else 0
