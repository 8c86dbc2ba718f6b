"""``hgrbs sweep | waterfall | campbell | figures``: the studies (sweeps on dask.distributed, 3-D spectrum
waterfalls, the Campbell diagram, the paper's figure set)."""
from __future__ import annotations

import sys
from pathlib import Path

from hgrbs.params import ParameterError


def _values(text):
    from hgrbs_tools.common.values import parse_values
    return parse_values(text)


def _set(text, option="--set"):
    from hgrbs_tools.common.values import parse_number
    return parse_number(text, option)


def cmd_sweep(args) -> int:
    from hgrbs_tools.studies.sweep import SweepSpec, run_sweep
    grid = {}
    for item in args.param:
        from hgrbs_tools.common.values import split_assignment
        k, v = split_assignment(item, "--param", "NAME=VALUES, e.g. n_in=300:900:20 or rho=5e-5,1e-4")
        grid[k] = _values(v)
    spec = SweepSpec(grid, t_end=args.t_end, t_skip=args.t_skip, dt_out=args.dt_out, fmax=args.fmax,
                     signals=tuple(args.signals.split(",")) if args.signals else SweepSpec.__dataclass_fields__[
                         "signals"].default, base=dict(_set(s) for s in args.set), h=args.h)
    ds = run_sweep(spec, args.output, scheduler=args.scheduler, n_workers=args.workers,
                   progress=not args.no_progress)
    return 1 if ds.attrs["failed"] else 0


def cmd_waterfall(args) -> int:
    from hgrbs_tools.studies.figures import waterfall
    from hgrbs_tools.studies.sweep import open_sweep
    ds = open_sweep(args.file)
    select = {}
    for s in args.select:
        k, v = _set(s, "--select")
        select[k] = v
    out = args.output or str(Path(args.file).with_suffix("")) + "_" + "_".join(args.signal) + ".png"
    try:
        waterfall(ds, args.signal, out, dim=args.dim,
                  fmax=args.fmax if args.fmax is not None else float(ds.attrs["fmax"]), select=select,
                  side_by_side=args.side_by_side, log=not args.linear)
    except ValueError as exc:
        print(f"hgrbs waterfall: error: {exc}", file=sys.stderr)
        return 2
    print(out)
    return 0


def cmd_campbell(args) -> int:
    from hgrbs_tools.studies.campbell import BEARING_LINES, campbell
    from hgrbs.params import Parameters
    p = Parameters.from_ssv(args.ssv) if args.ssv else Parameters()
    speeds = _values(args.speeds)
    fmax = args.fmax if args.fmax is not None else max(2000.0, 1.1 * p.frequencies(max(speeds))["f_m"])
    c = campbell(speeds, p, fmax=fmax, progress=not args.no_progress)
    c.plot(args.output, fmax=fmax)
    print(c.crossings_table(only=None if args.all else BEARING_LINES))
    print(args.output)
    return 0


def cmd_figures(args) -> int:
    from hgrbs_tools.studies.report import make_all
    from hgrbs_tools.studies.runup import SIGNALS, make as make_runup
    runup = None
    if not args.no_runup:             # the run-up study first: the report quotes its numbers
        runup = make_runup(args.output, t_ramp=args.runup_ramp)
    paths = make_all(args.output, data_dir=args.data, t_end=args.t_end, t_skip=args.t_skip,
                     speeds=_values(args.speeds), rhos=_values(args.rho), gammas=_values(args.gamma),
                     scan=_values(args.scan), scheduler=args.scheduler, n_workers=args.workers,
                     progress=not args.no_progress, report=args.report, template=args.template,
                     runup=runup)
    if runup is not None:
        paths += [Path(args.output) / f"runup_order_map_{s.replace('.', '_')}.png" for s, _ in SIGNALS]
    for p in paths:
        print(p)
    return 0


def cmd_runup(args) -> int:
    import json
    from hgrbs.params import Parameters
    from hgrbs_tools.studies.runup import make
    p = Parameters.from_ssv(args.ssv) if args.ssv else Parameters()
    numbers = make(args.output, p, t_ramp=args.t_ramp)
    path = Path(args.output) / "runup.json"
    path.write_text(json.dumps(numbers, indent=1))
    print(path)
    return 0


def _run(func):
    def wrapped(args):
        try:
            return func(args)
        except ParameterError as exc:
            print(f"hgrbs {args.command}: error: {exc}", file=sys.stderr)
            return 2
    return wrapped


def register(sub) -> None:
    ap = sub.add_parser("sweep", help="run a parameter/input sweep on dask.distributed into a netCDF dataset",
                        description="Each case is a task (a library simulation from the static equilibrium); "
                                    "results go to one labelled netCDF file, parameters as coordinates. A rerun "
                                    "skips cases already present; failed cases are reported and the rest go on.")
    ap.add_argument("output", help="dataset file (.nc)")
    ap.add_argument("--param", "-p", action="append", required=True, metavar="NAME=VALUES",
                    help="swept name (parameters.csv name, input, or alias rho / gamma_0) and its values: "
                         "'v1,v2,...' or 'start:stop:step' (stop included) or 'start:stop:Nj'; "
                         "several --param make a grid")
    ap.add_argument("--set", action="append", default=[], metavar="NAME=VALUE", help="fixed override for all cases")
    ap.add_argument("--t-end", type=float, default=1.5, help="simulated time per case [s] (default 1.5)")
    ap.add_argument("--t-skip", type=float, default=0.5, help="transient left out of the spectra [s] (default 0.5)")
    ap.add_argument("--dt-out", type=float, default=1e-4, help="output interval [s] (default 1e-4)")
    ap.add_argument("--fmax", type=float, default=None,
                    help="spectra kept up to [Hz] (default: past the mesh frequency at the highest speed)")
    ap.add_argument("--h", type=float, default=None, help="RK4 step [s] (default: the model's)")
    ap.add_argument("--signals", default=None, help="comma-separated outputs to keep (default: gears, bearings 1 "
                                                    "and 3, mesh.F)")
    ap.add_argument("--scheduler", default=None, metavar="ADDRESS", help="use an existing dask cluster")
    ap.add_argument("--workers", type=int, default=None, help="LocalCluster worker processes (default: all cores)")
    ap.add_argument("--no-progress", action="store_true")
    ap.set_defaults(func=_run(cmd_sweep))

    ap = sub.add_parser("waterfall", help="3-D spectrum waterfall from a sweep dataset")
    ap.add_argument("file")
    ap.add_argument("--signal", action="append", required=True, help="output name (repeat for several panels)")
    ap.add_argument("--dim", default=None, help="swept dimension on the depth axis (default: the only one)")
    ap.add_argument("--select", action="append", default=[], metavar="NAME=VALUE", help="fix another dimension")
    ap.add_argument("--side-by-side", default=None, metavar="NAME", help="one column per value of this dimension")
    ap.add_argument("--fmax", type=float, default=None, help="highest frequency [Hz] (default: the dataset's)")
    ap.add_argument("--linear", action="store_true", help="linear amplitude axis (default log10, three decades)")
    ap.add_argument("--output", "-o", default=None, help="PNG path (default: next to FILE)")
    ap.set_defaults(func=_run(cmd_waterfall))

    ap = sub.add_parser("campbell", help="Campbell diagram and the speeds where excitation lines meet modes")
    ap.add_argument("--speeds", default="300:900:20", help="input speeds [r/min] (default 300:900:20)")
    ap.add_argument("--fmax", type=float, default=None,
                    help="highest frequency shown and tracked [Hz] (default: the highest speed's mesh frequency "
                         "plus 10 %%, at least 2000)")
    ap.add_argument("--ssv", default=None, help="parameter set (.ssv) instead of the reference values")
    ap.add_argument("--all", action="store_true", help="list crossings of every line, not only f3, f4 and harmonics")
    ap.add_argument("--output", "-o", default="campbell.png")
    ap.add_argument("--no-progress", action="store_true")
    ap.set_defaults(func=_run(cmd_campbell))

    ap = sub.add_parser("runup", help="run-up of the drivetrain variant 300 -> 900 r/min with order tracking",
                        description="The drivetrain variant driven by a constant torque surplus over a smooth "
                                    "generator torque law (k n^2 at low speed, rated power at high speed); order "
                                    "maps and order cuts of mesh.F, bearing3.F_z, mesh.DTE, bearing3.x and gear2.z "
                                    "with the crossings of the Campbell diagram linearised along the run's "
                                    "operating points marked; numbers in OUTPUT/runup.json.")
    ap.add_argument("output", help="folder for the PNGs and runup.json")
    ap.add_argument("--t-ramp", type=float, default=20.0, help="duration of the ramp [s] (default 20)")
    ap.add_argument("--ssv", default=None, help="parameter set (.ssv) instead of the reference values")
    ap.set_defaults(func=_run(cmd_runup))

    ap = sub.add_parser("figures", help="the paper's figure set (Figs. 5-19, the Campbell diagram, a run-up order map), numbers.json and the report")
    ap.add_argument("output", help="folder for the PNGs (and numbers.json)")
    ap.add_argument("--data", default=None, help="folder for the sweep datasets (default OUTPUT/data); reused")
    ap.add_argument("--t-end", type=float, default=2.5, help="simulated time of every run [s] (default 2.5)")
    ap.add_argument("--t-skip", type=float, default=0.5, help="transient left out [s] (default 0.5)")
    ap.add_argument("--speeds", default="300:900:20", help="speed study [r/min] (default 300:900:20)")
    ap.add_argument("--rho", default="0:1e-4:11j", help="eccentricity study [m] (default 0:1e-4:11j)")
    ap.add_argument("--gamma", default="0:1e-4:11j", help="clearance study [m] (default 0:1e-4:11j)")
    ap.add_argument("--scan", default="470:570:5", help="fine speed scan for the f4 peak of gear2.z [r/min] "
                                                       "(default 470:570:5)")
    ap.add_argument("--report", default=None, metavar="PATH",
                    help="render the report template into PATH (e.g. docs/reproduction.md): every number from "
                         "numbers.json")
    ap.add_argument("--template", default=None, metavar="PATH",
                    help="report template (default OUTPUT/reproduction.template.md)")
    ap.add_argument("--no-runup", action="store_true", help="leave out the run-up order-tracking figures")
    ap.add_argument("--runup-ramp", type=float, default=20.0, help="duration of the run-up's ramp [s] (default 20)")
    ap.add_argument("--scheduler", default=None, metavar="ADDRESS")
    ap.add_argument("--workers", type=int, default=None)
    ap.add_argument("--no-progress", action="store_true")
    ap.set_defaults(func=_run(cmd_figures))
