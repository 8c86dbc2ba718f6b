"""``hgrbs life``: from recorded runs or a design-load-case netCDF to the stage's lifetime (docs/life.md).

    hgrbs life run_v05.nc run_v08.nc run_v11.nc          # recorded runs with a 'wind_speed' attribute
    hgrbs life a.nc b.nc --wind 6,12 --class II           # wind speeds given, IEC class II
    hgrbs life dlc.nc --out build/life                    # a DLC netCDF (case x time, 'wind_speed' over case)
    hgrbs life --steady 4,6,8,10,12,16,20,24 --out build/life   # record steady cases first, then the life
"""
from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np

FIG_WIDTH_IN = 17 / 2.54        # 17 cm: the printed width the text sizes are chosen for
FONT_PT = 8.5                   # >= 8 pt at 17 cm
DPI = 300


def register(sub) -> None:
    ap = sub.add_parser("life", help="bearing and gear life over a set of load cases (ISO 281, ISO 6336, "
                                     "IEC 61400-1 wind distribution)", description=__doc__.split("\n\n")[0])
    ap.add_argument("files", nargs="*", type=Path, help="recorded runs (.nc, .csv) or a DLC netCDF")
    ap.add_argument("--wind", default=None, help="wind speed of each file [m/s], comma separated")
    ap.add_argument("--class", dest="turbine_class", default="II", help="IEC 61400-1 class I, II, III (default II)")
    ap.add_argument("--weibull", default=None, metavar="K,C", help="Weibull shape and scale [m/s] instead of the class")
    ap.add_argument("--availability", type=float, default=None, help="fraction of the hours with the wind between cut-in and cut-out "
                    "that the turbine operates, (0, 1] (default 1.0: idle and parked hours count as no damage, "
                    "so less than 1 is non-conservative without a load case for them)")
    ap.add_argument("--years", type=float, default=None, help="design life [years] (default 20)")
    ap.add_argument("--t-skip", type=float, default=0.1, help="start-up transient left out of every case [s]")
    ap.add_argument("--steady", default=None, metavar="V,...",
                    help="first record steady cases at these wind speeds (library model, --duration each)")
    ap.add_argument("--duration", type=float, default=1.0, help="length of each steady case [s] (default 1)")
    ap.add_argument("--out", type=Path, default=Path("build/life"), help="output folder (default build/life)")
    ap.add_argument("--oil-vg", type=float, default=None, help="ISO VG of the oil: its viscosity at 40 C [mm2/s] "
                    "(default 320)")
    ap.add_argument("--oil-nu100", type=float, default=None, help="the oil's viscosity at 100 C [mm2/s] (default 24: "
                    "a mineral VG 320 of VI ~95-100; a synthetic PAO VG 320 has 33-38)")
    ap.add_argument("--oil-temp", type=float, default=None, help="bearing operating temperature [C] (default 70)")
    ap.add_argument("--cleanliness", default=None, help="ISO 281 Table 13 level: extreme, high, normal, slight, "
                    "typical, severe, 'very severe' (default normal; the lower e_C of the level's range)")
    ap.add_argument("--e-c", type=float, default=None, help="contamination factor e_C itself (overrides --cleanliness)")
    ap.add_argument("--ldd-bins", type=int, default=40, help="input-torque bins of ldd_input_torque.csv (default 40)")
    ap.add_argument("--markov-bins", type=int, default=64, help="range and mean bins of markov_input_torque.csv "
                    "(default 64)")
    ap.add_argument("--no-plots", action="store_true")
    ap.set_defaults(func=cmd_life)


def _floats(text, name):
    from hgrbs.life import LifeInputError
    try:
        return [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise LifeInputError(name, text, "comma-separated numbers") from None


def cmd_life(args) -> int:
    from hgrbs.life import LifeInputError
    from hgrbs_tools.loads import lifetime as L
    try:
        files = list(args.files)
        if args.steady:
            speeds = _floats(args.steady, "--steady")
            print(f"recording {len(speeds)} steady cases of {args.duration:g} s in {args.out / 'cases'}")
            files += L.record_steady_cases(speeds, args.out / "cases", duration=args.duration)
        if not files:
            raise LifeInputError("FILE", None, "at least one recorded run or DLC netCDF (or --steady)")
        wind = _floats(args.wind, "--wind") if args.wind else None
        if args.weibull:
            kc = _floats(args.weibull, "--weibull")
            if len(kc) != 2:
                raise LifeInputError("--weibull", args.weibull, "K,C")
            k, C = kc
            L.weibull_cdf(1.0, k, C)          # refuses k <= 0, C <= 0 naming them
        else:
            k, C = L.class_weibull(args.turbine_class)
        cases = L.read_cases(files, wind, t_skip=args.t_skip)
        extremes = L.read_extreme_cases(files, t_skip=args.t_skip)
        lub = _lubrication(args)
        lt = L.lifetime(cases, k, C, availability=L.AVAILABILITY if args.availability is None else args.availability,
                        years=args.years or L.DESIGN_YEARS, lubrication=lub, extreme_cases=extremes)
    except (LifeInputError, FileNotFoundError, ValueError) as exc:
        print(f"hgrbs life: {exc}", file=sys.stderr)
        return 2
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    text = L.format_table(lt)
    dels = _del_table(lt)
    (out / "life.md").write_text(text + "\n\n" + dels + "\n")
    (out / "life.json").write_text(json.dumps(_jsonable(lt), indent=1))
    tables = L.write_tables(lt, out, ldd_bins=args.ldd_bins, markov_bins=args.markov_bins)
    print(text)
    print()
    print(dels)
    print("tables " + " ".join(str(p) for p in tables))
    if not args.no_plots:
        figs = life_figures(lt, out)
        print("figures " + " ".join(str(f) for f in figs))
    return 0


def _lubrication(args):
    """The stated oil, temperature and cleanliness (hgrbs.life.Lubrication; its defaults where not given)."""
    from hgrbs.life import LifeInputError, Lubrication, ISO281_EC
    d = Lubrication()
    lub = Lubrication(vg=d.vg if args.oil_vg is None else args.oil_vg,
                      nu100=d.nu100 if args.oil_nu100 is None else args.oil_nu100,
                      temperature=d.temperature if args.oil_temp is None else args.oil_temp,
                      cleanliness=d.cleanliness if args.cleanliness is None else args.cleanliness, e_C=args.e_c)
    if lub.cleanliness not in ISO281_EC:
        raise LifeInputError("--cleanliness", lub.cleanliness, ", ".join(ISO281_EC) + " (ISO 281 Table 13)")
    lub.viscosity()                    # refuses nu40 <= nu100 naming them
    lub.e_c(1.0)                       # refuses an e_C outside 0..1
    if args.ldd_bins < 1 or args.markov_bins < 1:
        raise LifeInputError("--ldd-bins, --markov-bins", (args.ldd_bins, args.markov_bins), ">= 1")
    return lub


def _del_table(lt) -> str:
    from hgrbs_tools.loads.lifetime import DEL_EXPONENTS
    lines = ["1 Hz damage-equivalent loads per case (rainflow, ASTM E1049-85), exponents "
             + ", ".join(f"m = {m:g}" for m in DEL_EXPONENTS) + " [N or N.m]", "",
             "| case | v [m/s] | channel | " + " | ".join(f"DEL m={m:g}" for m in DEL_EXPONENTS) + " |",
             "| --- | --- | --- |" + " --- |" * len(DEL_EXPONENTS)]
    for c, pc in zip(lt.cases, lt.per_case):
        for ch, d in pc["DEL"].items():
            if ch in ("shaft1.T", "mesh.F", "bearing3.F_r"):
                lines.append(f"| {c.name} | {c.wind_speed:g} | {ch} | "
                             + " | ".join(f"{d[m]:.4g}" for m in DEL_EXPONENTS) + " |")
    return "\n".join(lines)


def _jsonable(lt):
    def clean(x):
        if isinstance(x, dict):
            return {str(k): clean(v) for k, v in x.items()}
        if isinstance(x, (list, tuple, np.ndarray)):
            return [clean(v) for v in x]
        if isinstance(x, (np.floating, float)):
            return float(x) if math.isfinite(x) else str(x)
        if isinstance(x, np.integer):
            return int(x)
        return x
    return clean({"table": lt.table, "cases": [{"name": c.name, "wind_speed": c.wind_speed, "hours": h}
                                               for c, h in zip(lt.cases, lt.hours)],
                  "per_case": lt.per_case, "weibull": {"k": lt.k, "C": lt.C}, "availability": lt.availability,
                  "years": lt.years, "indicative": lt.indicative})


def _plt():
    from hgrbs_tools.common.plotting import _plt as base
    plt = base()
    plt.rcParams.update({"font.size": FONT_PT, "axes.titlesize": FONT_PT + 0.5, "axes.labelsize": FONT_PT,
                         "xtick.labelsize": FONT_PT, "ytick.labelsize": FONT_PT, "legend.fontsize": FONT_PT})
    return plt


# one grey-safe look per series: a marker and a dash pattern each, so that no two tell apart by colour alone
_LIFE_STYLES = [dict(color="#0072B2", marker="o", ls="-"), dict(color="#56B4E9", marker="s", ls="--"),
                dict(color="#009E73", marker="^", ls="-."), dict(color="#E69F00", marker="v", ls=":"),
                dict(color="#D55E00", marker="D", ls=(0, (5, 1.5))), dict(color="#CC79A7", marker="P", ls=(0, (1, 1, 4, 1)))]


def life_figures(lt, out: Path) -> list[Path]:
    """Damage contribution per wind-speed bin (a numeric wind axis: the bins as they are, 1 to 2 m/s wide, their
    edges drawn), the load duration distribution of the input torque, the rainflow matrix of the input torque;
    on the figure standard of ``plotting.save_figure`` (17 cm, >= 8 pt, 300 dpi, the style checks)."""
    from hgrbs_tools.loads.lifetime import load_duration, rainflow_matrix_cycles
    from hgrbs_tools.common.plotting import journal_figure, save_figure
    plt = _plt()
    paths = []
    # 1. damage per wind-speed bin, against the wind speed
    speeds = np.asarray(lt.speeds, float)
    edges = np.asarray(lt.edges, float)
    series = [(f"bearing {j} (ISO 281)", lt.table[f"bearing{j}"]["per_case"]) for j in range(1, 5)]
    series += [("gear 2 root", lt.table["gear2"]["per_case_F"]), ("gear 2 flank", lt.table["gear2"]["per_case_H"])]
    fig, ax = journal_figure(9.0)
    for (name, per_case), st in zip(series, _LIFE_STYLES):
        per_bin = np.array([sum(d for c, d in zip(lt.cases, per_case) if c.wind_speed == v) for v in speeds])
        tot = per_bin.sum()
        ax.plot(speeds, 100 * per_bin / tot if tot > 0 else per_bin, lw=0.9, ms=3.5, mfc="white", mew=0.8,
                label=name, **st)
    for e in edges:
        ax.axvline(e, color="0.85", lw=0.5, zorder=0)
    ax.set_xlim(edges[0], edges[-1])
    ax.set_ylim(bottom=0)
    ax.set_xlabel("wind speed [m/s] (bin edges: vertical lines)")
    ax.set_ylabel("share of lifetime damage in the bin [%]")
    ax.legend(loc="upper left", bbox_to_anchor=(0.0, -0.16), ncol=3, frameon=False)
    ax.text(0.99, 0.97, f"Weibull k = {lt.k:g}, C = {lt.C:.2f} m/s, {lt.years:g} years", transform=ax.transAxes,
            ha="right", va="top")
    ax.grid(axis="y", alpha=0.3)
    fig.subplots_adjust(left=0.09, right=0.98, top=0.97, bottom=0.3)
    paths.append(save_figure(fig, out / "life_damage_per_bin.png"))
    plt.close(fig)
    # 2. load duration distribution of the input torque
    edges_t, hours, revs = load_duration(lt.cases, lt.hours)
    mid = 0.5 * (edges_t[1:] + edges_t[:-1]) / 1e3
    fig, (a1, a2) = journal_figure(7.5, ncols=2)
    a1.bar(mid, hours, width=np.diff(edges_t) / 1e3, color="0.35")
    a1.set_xlabel("input-shaft torque [kN m]")
    a1.set_ylabel("hours over the design life [h]")
    a2.bar(mid, revs, width=np.diff(edges_t) / 1e3, color="0.35")
    a2.set_yscale("log")
    a2.set_xlabel("input-shaft torque [kN m]")
    a2.set_ylabel("input-shaft revolutions")
    for a in (a1, a2):
        a.grid(alpha=0.3)
    fig.subplots_adjust(left=0.1, right=0.98, top=0.96, bottom=0.18, wspace=0.35)
    paths.append(save_figure(fig, out / "life_load_duration.png"))
    plt.close(fig)
    # 3. rainflow matrix of the input torque, lifetime-weighted counts
    cyc = []
    for c, h in zip(lt.cases, lt.hours):
        cy = rainflow_matrix_cycles(c.signals["shaft1.T"])
        cy[:, 2] *= h * 3600.0 / (c.t[-1] - c.t[0])
        cyc.append(cy)
    cy = np.concatenate(cyc)
    fig, ax = journal_figure(9.0)
    if cy.size:
        H, xe, ye = np.histogram2d(cy[:, 1] / 1e3, cy[:, 0] / 1e3, bins=(40, 40), weights=cy[:, 2])
        H = np.ma.masked_where(H <= 0, H)
        from matplotlib.colors import LogNorm
        im = ax.pcolormesh(xe, ye, H.T, norm=LogNorm(), cmap="Greys")
        fig.colorbar(im, ax=ax, label="cycles over the design life")
    ax.set_xlabel("cycle mean of the input-shaft torque [kN m]")
    ax.set_ylabel("cycle range [kN m]")
    fig.subplots_adjust(left=0.1, right=0.97, top=0.96, bottom=0.14)
    paths.append(save_figure(fig, out / "life_rainflow_matrix.png"))
    plt.close(fig)
    return paths
