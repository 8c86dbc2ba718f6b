"""``hgrbs ssp run``: run an SSP package (.ssp) with the hgrbs fixed-step Jacobi master (hgrbs_tools.hosts.ssp_runner).

    hgrbs ssp run build/Drivetrain.ssp --stop 20 --step 1e-3 --out /tmp/dt.nc
    hgrbs ssp run build/GearStage.ssp --stop 0.5 --ssv ssp/cases/n700_e100_c30_m0.ssv --record GearStage.mesh.F
    hgrbs ssp run build/Drivetrain.ssp --stop 5 --ssv my_wind.ssv --record Rotor.n_rotor --record Generator.P_gen
"""
from __future__ import annotations

import sys
from pathlib import Path


def register(subparsers) -> None:
    ap = subparsers.add_parser("ssp", help="SSP systems: run a packed .ssp", description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="ssp_command", required=True)
    run = sub.add_parser("run", help="run an .ssp with the fixed-step Jacobi master (as libcosim's)",
                         description="Run an .ssp: component ParameterBindings applied, connectors started from "
                                     "the FMUs' initial outputs, Jacobi fixed-step master.")
    run.add_argument("ssp", type=Path, help="the package (.ssp, e.g. build/Drivetrain.ssp)")
    run.add_argument("--stop", type=float, default=20.0, help="stop time [s] (default 20)")
    run.add_argument("--start", type=float, default=0.0, help="start time [s] (default 0)")
    run.add_argument("--step", type=float, default=1e-3, help="communication step [s] (default 1e-3)")
    run.add_argument("--ssv", type=Path, action="append", default=[], metavar="FILE",
                     help="extra parameter set applied after the package's bindings (repeatable); names are "
                          "Component.variable, or a variable of exactly one component")
    run.add_argument("--set", dest="sets", action="append", default=[], metavar="NAME=VALUE",
                     help="one parameter after the package's bindings and --ssv (repeatable): Component.variable "
                          "(or a variable of exactly one component), the value typed by the variable (Real in "
                          "the FMU's unit, Integer, String: e.g. Controller.discon_in=my/DISCON.IN)")
    run.add_argument("--record", action="append", default=None, metavar="NAME",
                     help="Component.variable to record (repeatable; default: every output connector)")
    run.add_argument("--record-every", type=int, default=1, metavar="N", help="record every N-th step (default 1)")
    run.add_argument("--out", type=Path, default=None, help="result file, .csv or .nc (default: print a summary)")
    run.add_argument("--plot", type=Path, default=None, metavar="PNG",
                     help="also plot every recorded signal against time into this PNG")
    run.set_defaults(func=cmd_run)


def cmd_run(args) -> int:
    from hgrbs_tools.hosts.ssp_runner import SSPError, SSPRunError, run_ssp
    if args.plot is not None and (args.plot.suffix.lower() != ".png" or not args.plot.parent.is_dir()):
        print(f"hgrbs ssp run: --plot {args.plot}: must be a .png in an existing folder", file=sys.stderr)
        return 2
    if args.record_every < 1:
        print(f"hgrbs ssp run: --record-every = {args.record_every} is not allowed; allowed: >= 1", file=sys.stderr)
        return 2
    sets = {}
    for item in args.sets:
        name, eq, value = item.partition("=")
        if not eq or not name.strip():
            print(f"hgrbs ssp run: --set {item!r} is not allowed; allowed: NAME=VALUE", file=sys.stderr)
            return 2
        sets[name.strip()] = value
    try:
        t, res = run_ssp(args.ssp, args.stop, args.step, ssv=args.ssv, record=args.record, out=args.out,
                         start=args.start, record_every=args.record_every, sets=sets)
    except (SSPError, SSPRunError) as exc:
        print(f"hgrbs ssp run: {exc}", file=sys.stderr)
        return 1
    if args.plot is not None:
        plot(t, res, args.plot, title=args.ssp.name)
        print(args.plot)
    if args.out is not None:
        print(args.out)
    else:
        print(f"{args.ssp.name}: {len(t)} samples, t = {t[0]:g} .. {t[-1]:g} s")
        for name, v in res.items():
            print(f"  {name:32s} first {v[0]:14.6g}  last {v[-1]:14.6g}  mean {v.mean():14.6g}")
    return 0


def plot(t, res: dict, path: Path, title: str = "") -> Path:
    """One panel per recorded signal (name and unit-free values) against time."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    n = max(1, len(res))
    fig, axes = plt.subplots(n, 1, sharex=True, figsize=(8, 1.6 * n + 0.8), squeeze=False)
    for ax, (name, v) in zip(axes[:, 0], res.items()):
        ax.plot(t, v, lw=0.8)
        ax.set_ylabel(name, fontsize=8, rotation=0, ha="right", va="center")
        ax.grid(alpha=0.3)
    axes[-1, 0].set_xlabel("time [s]")
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
