"""The paper's figures at a journal's standard (``plotting.save_figure``: 17 cm wide, text >= 8 pt at that
size, 300 dpi recorded in the PNG, the paper's symbols from ``plotting.SYMBOLS``, no titles: the captions
are the report's), drawn from library runs and sweep datasets.  Plots only: the runs that feed them are in
``hgrbs_tools.studies.report``, the verdict rules in ``hgrbs_tools.studies.claims``.

- Figs. 5-10 and 13-15 ("waveform and frequency"): waveform, 0-250 Hz and full-range spectrum of each signal;
  every line present by ``hgrbs.analysis.PRESENCE_RULE`` labelled on the plot; Figs. 13-15 (100 µm) with the
  50 µm waveform dashed behind.
- Figs. 11, 12, 16-19 ("3-D spectrum diagram"): ``waterfall``, 3-D spectra in linear amplitude as the paper
  draws them.  Supplements: 2-D colour maps (parameter against log frequency, dB re the panel's largest line),
  each display row the largest bin it holds, the order lines drawn and labelled; line-amplitude curves against
  the parameter with the presence threshold drawn and absent points grey.
- One 0 dB rule (``ZERO_DB_RULE``) and one marker per named line (``LINE_MARKERS``) in every figure; the style
  checks of ``plotting.style_findings`` run on each when it is saved.
- ``order_map_figure``: a run-up's order map with the Campbell crossings marked, and its order cuts.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from hgrbs.analysis import (FLOOR_DB, WITHIN_DB, INTERFERERS, base_frequencies, candidate_lines, derived_signal,
                            find_lines, find_lines_in_spectrum, hann_line, line_reading, signal_unit, spectrum_of)
from hgrbs_tools.common.plotting import (_plt, apply_style, coord_display, display, fine_display, journal_figure,
                                  line_symbol, plain_ticks, save_figure, save_png, spread, symbol)  # noqa: F401

LATERAL_DRIVING = ("gear1.x", "gear1.y", "gear1.z", "bearing1.x", "bearing1.y", "bearing1.z")
LATERAL_DRIVEN = ("gear2.x", "gear2.y", "gear2.z", "bearing3.x", "bearing3.y", "bearing3.z")
TORSION = ("shaft1.twist", "shaft2.twist", "mesh.DTE")
LATERAL_ALL = LATERAL_DRIVING + LATERAL_DRIVEN
WATERFALL_LATERAL = LATERAL_ALL
ORDER_LINES = ("f1", "f2", "f3", "f4", "f_t", "f_m")
# Okabe-Ito (the six order lines) and Tol's muted set (harmonics, combinations): distinct for colour-blind
# readers; one colour per line label in every figure
LINE_COLORS = {"f1": "#0072B2", "f2": "#E69F00", "f3": "#009E73", "f4": "#D55E00", "f_t": "#CC79A7",
               "f_m": "#56B4E9", "2f1": "#332288", "2f2": "#882255", "3f2": "#999933", "f2-f1": "#44AA99",
               "f2+f1": "#117733", "2f_m": "#56B4E9", "p-p": "#000000"}
MOVING_COLOR = "#999933"
# and one marker per line label, so that no two series differ by colour alone (a greyscale print: f2, f_m and
# f_t are the same grey); lines of many points carry it every few points (``series_style``)
LINE_MARKERS = {"f1": "o", "f2": "s", "f3": "^", "f4": "v", "f_t": "D", "f_m": "X", "2f1": "<", "2f2": ">",
                "3f2": "*", "f2-f1": "P", "f2+f1": "h", "2f_m": "X", "p-p": "d"}


def series_style(label, n_points: int, ms: float = 3.0) -> dict:
    """Line2D keywords of a named line's series: its colour and marker (every ~12th point on a dense
    line), hollow for the 3-4 marks per series that make it tell itself apart in greyscale."""
    every = max(1, n_points // 10) if n_points > 40 else 1
    return dict(color=_color(label), marker=LINE_MARKERS.get(label, "."), ms=ms, markevery=every,
                mfc="white", mew=0.7)
BAR_LINES = ("f1", "f2", "2f1", "2f2", "3f2", "f2-f1", "f2+f1", "f3", "f4", "f_t", "f_m")
RANGE_DB = 60.0         # amplitude axes span this far below the largest line
HEAD_DB = 72.0          # room above the largest line for the label levels


def _color(label):
    return LINE_COLORS.get(label, "0.35")


def _panel_tag(ax, text, loc="upper left"):
    """The panel's signal symbol inside the axes (instead of a title)."""
    x, ha = (0.02, "left") if loc == "upper left" else (0.98, "right")
    ax.text(x, 0.96, text, transform=ax.transAxes, ha=ha, va="top", fontsize=8,
            bbox=dict(boxstyle="square,pad=0.15", fc="white", ec="none", alpha=0.85), zorder=5)


def _unit_label(name, unit):
    return f"{symbol(name)} [{unit}]"


# ---- spectra of single runs (Figs. 5-10) ------------------------------------------------------------

def _label_text(label):
    """A present line's label as drawn: the paper's symbol; 'fn=1234.5' as $f_n$ 1234 (a natural frequency),
    'peak' as '?' (a peak no named line explains)."""
    if label.startswith("fn="):
        return f"$f_n$ {float(label[3:]):.0f}"
    if label.startswith("peak"):
        return "?"
    return line_symbol(label)


def _spectrum_axis(ax, f, a, scale, lines, fmin, fmax, top, range_db=RANGE_DB, levels_n: int = 4):
    """One log-amplitude spectrum panel ``range_db`` deep below ``top`` (the one 0 dB rule: the signal's
    largest present line, ``ZERO_DB_RULE``), every present line in the panel labelled on one of
    ``levels_n`` levels above the data, each joined to its peak by a dotted leader.  Returns the lines it
    could not place (none in a committed figure: ``waveforms_and_spectra`` refuses them)."""
    from matplotlib.transforms import blended_transform_factory
    keep = (f >= fmin) & (f <= fmax) & (f > 0)
    lo = top * 10 ** (-range_db / 20)
    ax.semilogy(f[keep], np.maximum(a[keep] * scale, lo * 1e-3), lw=0.5, color="0.1")
    ax.set_ylim(lo, top * 10 ** (HEAD_DB / 20))
    ax.set_xlim(fmin, fmax)
    fig = ax.figure
    r = fig.canvas.get_renderer()
    ab = ax.get_window_extent(r)
    y_data_top = range_db / (range_db + HEAD_DB)
    sel = sorted([ln for ln in lines if fmin < ln.f_found <= fmax], key=lambda ln: -ln.amplitude)
    tr = blended_transform_factory(ax.transData, ax.transAxes)
    named = [ln for ln in sel if not ln.label.startswith(("peak", "fn="))]
    for ln in sel:          # peaks no named line explains: an open circle, no label (the caption says so)
        if ln.label.startswith(("peak", "fn=")):
            ax.plot([ln.f_found], [ln.amplitude * scale], "o", ms=3, mfc="none", mec="0.3", mew=0.5, zorder=3)
    placed, levels, missed, leaders = [], [], [], []
    for ln in named:
        text = _label_text(ln.label)
        probe = ax.text(0, 0, text, fontsize=8)
        bb = probe.get_window_extent(r)
        probe.remove()
        w, h = (bb.width + 3) / ab.width, (bb.height + 3) / ab.height
        if not levels:
            n = max(1, int((0.985 - y_data_top - 0.02) / h))
            levels = [y_data_top + 0.02 + k * h for k in range(n)]
            placed = [[] for _ in levels]
        x0 = (ln.f_found - fmin) / (fmax - fmin)
        # the label inside the panel, over its peak or shifted sideways (its leader to the peak)
        spots = [(k, float(np.clip(x0 + d * w, w / 2, 1 - w / 2))) for d in (0, -0.6, 0.6, -1.2, 1.2, -1.8, 1.8, -2.4, 2.4)
                 for k in range(len(levels))]
        for k, x in spots:
            lev = levels[k]
            free = all(abs(x - x2) > (w + w2) / 2 for x2, w2 in placed[k])
            if free:
                placed[k].append((x, w))
                leaders.append((x0, k))
                col = _color(ln.label) if ln.label in LINE_COLORS else "0.3"
                ax.plot([ln.f_found], [ln.amplitude * scale], "v", ms=2.5, color=col, zorder=3)
                ax.annotate(text, xy=(ln.f_found, ln.amplitude * scale), xycoords="data",
                            xytext=(fmin + x * (fmax - fmin), lev), textcoords=tr, fontsize=8, color=col,
                            ha="center", va="bottom",
                            arrowprops=dict(arrowstyle="-", lw=0.4, color=col, ls=":", shrinkA=1, shrinkB=2))
                break
        else:
            missed.append(ln)
    ax.axhspan(top * 10 ** (3 / 20), top * 10 ** (HEAD_DB / 20), color="0.96", zorder=0)
    plain_ticks(ax, "y")
    ax.set_yticks([top * 10 ** (-k / 20) for k in (0, 20, 40, 60) if k <= range_db])
    ax.set_yticklabels(["0", "−20", "−40", "−60"][: len(ax.get_yticks())])
    return missed


ZERO_DB_RULE = ("0 dB is the signal's largest present line (its amplitude as the presence rule reads it, the "
                "interpolated DFT of `analysis.hann_line`), the same rule in every spectrum and map; a sweep map's "
                "0 dB is the largest over its cases (a raw spectrum bin lies up to 1.4 dB below the line it "
                "samples: the Hann window's scalloping)")


def waveforms_and_spectra(res, names, path, t_skip: float = 0.5, t_show: float = 0.2, fmax: float = 1000.0,
                          low: float = 250.0, floor_db: float = FLOOR_DB, within_db: float = WITHIN_DB,
                          range_db: float = RANGE_DB, natural=None, ref=None, ref_label: str = ""):
    """Per signal a row: the waveform (last ``t_show`` s), the spectrum 0-``low`` Hz and ``low``-``fmax``
    Hz in dB re the signal's largest line (``ZERO_DB_RULE``; its value in the y label), every present line
    labelled.  ``ref``: a second run whose waveform is drawn dashed behind (e.g. the 50 µm case under the
    100 µm one, so that "the waveform is unchanged" can be seen).  17 cm wide."""
    from matplotlib.lines import Line2D
    n_in = float(res.u[1])
    H = 4.0 * len(names) + 1.3 + (0.5 if ref is not None else 0.0)
    fig, axes = journal_figure(H, squeeze=False, nrows=len(names), ncols=3,
                               gridspec_kw={"width_ratios": [1, 1.3, 1.3]})
    top_m = (0.75 if ref is not None else 0.25) / H
    fig.subplots_adjust(left=0.11, right=0.975, top=1 - top_m, bottom=0.9 / H, wspace=0.42, hspace=0.45)
    missed = []
    for row, n in enumerate(names):
        axw, axl, axf = axes[row]
        x = derived_signal(res, n)
        scale, unit = fine_display(signal_unit(res, n))
        t = res.t
        keep = t >= t[-1] - t_show
        if ref is not None:
            xr = derived_signal(ref, n)
            kr = ref.t >= ref.t[-1] - t_show
            axw.plot(ref.t[kr] - ref.t[kr][0], xr[kr] * scale, lw=0.6, color="0.55", ls=(0, (3, 1.5)))
        axw.plot(t[keep] - t[keep][0], x[keep] * scale, lw=0.5, color="0.1")
        f, a = spectrum_of(t, x, t_skip, fmax)
        lines = find_lines(t, x, res.params, n_in, t_skip, fmax=fmax, unlabelled=3, natural=natural,
                           floor_db=floor_db, within_db=within_db)
        rel = [ln for ln in lines if ln.present]
        top = max([ln.amplitude for ln in rel], default=float(np.max(a[3:]))) * scale
        missed += [(n, ln.label) for ln in _spectrum_axis(axl, f, a, scale, rel, 0.0, low, top, range_db)]
        missed += [(n, ln.label) for ln in _spectrum_axis(axf, f, a, scale, [ln for ln in rel if ln.f_found > low],
                                                          low, fmax, top, range_db)]
        axw.set_ylabel(_unit_label(n, unit))
        axl.set_ylabel(f"dB re {top:.3g} {unit}")
        for ax in (axw, axl, axf):
            ax.grid(alpha=0.3, lw=0.4)
        axw.set_xlabel("time [s]", labelpad=1)
        axl.set_xlabel("frequency [Hz]", labelpad=1)
        axf.set_xlabel("frequency [Hz]", labelpad=1)
    if missed:
        raise ValueError(f"figure {Path(path).name}: present lines with no room for their label: {missed}")
    if ref is not None:
        fig.legend(handles=[Line2D([], [], color="0.1", lw=0.8, label=_run_label(res)),
                            Line2D([], [], color="0.55", lw=0.8, ls=(0, (3, 1.5)), label=ref_label or _run_label(ref))],
                   loc="upper left", bbox_to_anchor=(0.08, 1.0), ncol=2, frameon=False)
    save_figure(fig, path)
    _plt().close(fig)
    return Path(path)


def _run_label(res):
    rho = float(res.u[2]) if len(res.u) > 2 else float("nan")
    return rf"$\rho_1=\rho_2$ = {rho * 1e6:g} µm"


# ---- the eccentricity study as bars of the named lines (Figs. 13-15) ----------------------------------

def named_line_amplitudes(res, name, labels=BAR_LINES, t_skip: float = 0.5, fmax: float = 1000.0,
                          floor_db: float = FLOOR_DB, within_db: float = WITHIN_DB) -> dict:
    """label -> (amplitude as read at the expected frequency, present by the presence rule)."""
    x = derived_signal(res, name)
    lines = find_lines(res.t, x, res.params, float(res.u[1]), t_skip, fmax=fmax, unlabelled=0,
                       floor_db=floor_db, within_db=within_db)
    f, a = spectrum_of(res.t, x, t_skip, fmax)
    fr = dict(candidate_lines(base_frequencies(res.params, float(res.u[1]))))
    out = {}
    for lab in labels:
        if lab not in fr:
            continue
        ln = line_reading(lines, lab)
        out[lab] = (ln.amplitude, ln.present) if ln is not None else (hann_line(f, a, fr[lab], 1)[0], False)
    return out


# ---- 3-D waterfalls from a sweep dataset -----------------------------------------------------------

def _waterfall_axis(ax, ds, signal: str, dim: str, sel: dict, fmax: float, fmin: float = 0.0, log: bool = False,
                    decades: float = 3.0, max_spectra: int = 16):
    """One 3-D spectrum panel as the paper draws it: frequency [Hz] across, the swept parameter in depth,
    amplitude (linear, display unit; ``log``: log10, ``decades`` deep) up; each case's spectrum a white
    polygon edged black, so nearer spectra hide farther ones (hidden lines).  At most ``max_spectra`` cases
    are drawn (every k-th, ends kept)."""
    from matplotlib.collections import PolyCollection
    from matplotlib.ticker import MaxNLocator
    from hgrbs_tools.studies.sweep import unit_of
    da = ds["spectrum"].sel(signal=signal, **sel).transpose(dim, "frequency")
    unit = _sig_unit(ds, signal)
    scale, dunit = fine_display(unit)
    cs, cunit = coord_display(dim, unit_of(dim))
    f = ds["frequency"].values
    keep = (f >= fmin) & (f <= fmax)
    vals = ds[dim].values
    status = ds["status"].sel(**sel).transpose(dim).values
    spectra = da.values[:, keep] * scale
    top = np.nanmax(spectra) if np.isfinite(spectra).any() else 1.0
    floor = top * 10.0 ** -decades if log else 0.0
    fk = f[keep]
    idx = [k for k in range(len(vals)) if status[k] == 1]
    if len(idx) > max_spectra:
        step = math.ceil((len(idx) - 1) / (max_spectra - 1))
        idx = sorted(set(idx[::step]) | {idx[-1]})
    verts, zs = [], []
    base = np.log10(floor) if log else 0.0
    for k in idx[::-1]:                      # farthest first
        a = spectra[k]
        a = np.log10(np.maximum(a, floor)) if log else a
        verts.append(np.column_stack([np.r_[fk[0], fk, fk[-1]], np.r_[base, a, base]]))
        zs.append(vals[k] * cs)
    pc = PolyCollection(verts, facecolors="white", edgecolors="0.1", linewidths=0.35)
    ax.add_collection3d(pc, zs=zs, zdir="y")
    ax.set_xlim(fk[0], fk[-1])
    if zs:
        ax.set_ylim(min(zs), max(zs) if max(zs) > min(zs) else min(zs) + 1)
        hi = np.log10(top) if log else top
        ax.set_zlim(base, hi * 1.02 if not log else hi + 0.05 * (hi - base))
    ax.set_xlabel("frequency [Hz]", labelpad=6)
    # the depth axis' label, short: ρ1 = ρ2 is written ρ (the caption says both gears carry it)
    depth = r"$\rho$" if dim == "rho" else symbol(dim)
    ax.set_ylabel(f"{depth} [{cunit}]", labelpad=8)
    ax.set_zlabel(f"log10 amplitude [{dunit}]" if log else f"amplitude [{dunit}]", labelpad=-3)
    for a in (ax.xaxis, ax.yaxis, ax.zaxis):
        a.set_major_locator(MaxNLocator(3))
    plain_ticks(ax, "x")
    plain_ticks(ax, "y")
    from matplotlib.ticker import FuncFormatter
    ax.zaxis.set_major_formatter(FuncFormatter(lambda v, _p: np.format_float_positional(float(v), precision=3,
                                                                                       fractional=False, trim="-")))
    ax.tick_params(axis="both", pad=-2)
    ax.tick_params(axis="z", pad=-1)
    ax.view_init(elev=28, azim=-62)
    return top


def waterfall(ds, signals, path, dim: str | None = None, fmax: float = 1000.0, select: dict | None = None,
              side_by_side: str | None = None, ncols: int = 3, title: str = "", log: bool = False,
              fmin: float = 0.0):
    """3-D spectra ("3-D spectrum diagram", the paper's Figs. 11, 12, 16-19): one panel per signal, amplitude
    over frequency and the swept ``dim``, linear amplitude by default (``log``: log10, three decades).
    17 cm wide at 8 pt (``plotting.save_figure``); the panel's signal symbol is written at its top left.

    ``side_by_side``: a second swept dimension whose every value gets its own column (e.g. the clearance
    model); ``select``: fixed values of further dimensions.  ``title`` is accepted for the CLI and drawn as
    a figure label."""
    select = dict(select or {})
    dims = [d for d in ds["status"].dims if d not in select and d != side_by_side]
    if dim is None:
        if len(dims) != 1:
            raise ValueError(f"dim = None is ambiguous for a dataset over {list(ds['status'].dims)}; allowed: "
                             "one of them (the others fixed by select or side_by_side)")
        dim = dims[0]
    if dim not in ds["status"].dims:
        raise ValueError(f"dim = {dim!r} is not a swept dimension; allowed: one of {list(ds['status'].dims)}")
    rest = [d for d in dims if d != dim]
    if rest:
        raise ValueError(f"select = {select!r} leaves {rest} unfixed; allowed: a value for each of them")
    for s in signals:
        if s not in ds["signal"].values:
            raise ValueError(f"signal = {s!r} is not in the dataset; allowed: one of {list(ds['signal'].values)}")
    panels = []
    if side_by_side:
        for s in signals:
            for v in ds[side_by_side].values:
                panels.append((s, {**select, side_by_side: v}))
        ncols = ds[side_by_side].size
    else:
        panels = [(s, select) for s in signals]
    ncols = min(ncols, len(panels))
    nrows = math.ceil(len(panels) / ncols)
    row_cm = 6.2 if ncols >= 3 else 7.0
    H = row_cm * nrows + (0.6 if title else 0.2)
    plt = apply_style()
    fig = plt.figure(figsize=(17.0 / 2.54, H / 2.54))
    fmax = min(fmax, float(ds["frequency"].values[-1]))
    for i, (s, sel) in enumerate(panels):
        ax = fig.add_subplot(nrows, ncols, i + 1, projection="3d")
        _waterfall_axis(ax, ds, s, dim, sel, fmax, fmin=fmin, log=log)
        extra = ", ".join(("model " if k == "clearance_model" else f"{symbol(k)} = ") + f"{v:g}"
                          for k, v in sel.items() if k == side_by_side)
        ax.text2D(0.02, 0.97, symbol(s) + (f" ({extra})" if extra else ""), transform=ax.transAxes,
                  ha="left", va="top")
    if title:
        fig.text(0.5, 1 - 0.1 / H, title, ha="center", va="top")
    fig.subplots_adjust(left=0.04, right=0.9, bottom=1.5 / H, top=1 - (0.6 if title else 0.1) / H, wspace=0.32,
                        hspace=0.16)
    save_figure(fig, path)
    plt.close(fig)
    return Path(path)




# ---- 2-D colour maps and line curves from a sweep dataset (Figs. 11-12, 16-19) -------------------------

def _line_freq(params, label, n):
    """Frequency [Hz] of a named line (candidate or ``INTERFERERS`` label) at input speed(s) n [r/min]."""
    n = np.atleast_1d(np.asarray(n, dtype=float))
    inter = dict(INTERFERERS)
    out = []
    for v in n:
        base = base_frequencies(params, float(v))
        if label in inter:
            out.append(abs(sum(base[k] * m for k, m in inter[label].items())))
        else:
            out.append(dict(candidate_lines(base))[label])
    return np.array(out)


def _sig_unit(ds, signal):
    return ds.attrs["signal_units"].split(",")[list(ds["signal"].values).index(signal)]


def _x_of(ds, dim):
    from hgrbs_tools.studies.sweep import unit_of
    cs, cunit = coord_display(dim, unit_of(dim))
    return ds[dim].values * cs, cunit


def log_rows(f, L, fmin, fmax, rows: int = 220):
    """Max-pool the linear-frequency rows of ``L`` (cases x frequency, dB) into ``rows`` log-spaced rows: a
    line one bin wide is as visible at 200 Hz as at 5 Hz (a 0.5 Hz bin is a pixel's fraction up there).
    Returns (row edges [Hz], pooled (cases x rows))."""
    fe = np.geomspace(fmin, fmax, rows + 1)
    row = np.searchsorted(fe, f, side="right") - 1
    out = np.full((L.shape[0], rows), -np.inf)
    ok = (row >= 0) & (row < rows)
    for j in np.unique(row[ok]):
        out[:, j] = L[:, ok & (row == j)].max(axis=1)
    empty = ~np.isfinite(out[0])
    if empty.any():             # rows narrower than a bin (low frequencies): the nearest bin
        centres = np.sqrt(fe[:-1] * fe[1:])[empty]
        near = np.abs(f[None, :] - centres[:, None]).argmin(axis=1)
        out[:, empty] = L[:, near]
    return fe, out


MOVING = ("|f_t-4f3|", "|f_t-f4|", "|f_t-3f3|", "|f_t-2f3|")   # the V-shaped traces of the speed maps


def sweep_top(ds, signal, dim, sel, params, n_fixed: float = 500.0, fmax: float | None = None) -> float:
    """``ZERO_DB_RULE`` for a sweep: the largest present line (``find_lines_in_spectrum``) over its cases."""
    f = ds["frequency"].values
    fmax = float(ds.attrs["fmax"]) if fmax is None else fmax
    best = 0.0
    for v in ds[dim].values:
        a = ds["spectrum"].sel(signal=signal, **{dim: v}, **sel).values.astype(float)
        if not np.all(np.isfinite(a)):
            continue
        lines = find_lines_in_spectrum(f, a, params, float(v) if dim == "n_in" else n_fixed, fmax=fmax, unlabelled=0)
        best = max([best] + [ln.amplitude for ln in lines if ln.present])
    return best if best > 0 else float(np.nanmax(ds["spectrum"].sel(signal=signal, **sel).values))


def spectrum_map(ds, signals, path, dim: str, select: dict | None = None, side_by_side: str | None = None,
                 params=None, n_fixed: float = 500.0, fmin: float = 3.0, fmax: float | None = None,
                 range_db: float = RANGE_DB, ncols: int = 4, natural=None, panel_cm: float = 4.6):
    """Colour maps of the amplitude spectrum (dB re each panel's largest amplitude, ``range_db`` deep) over
    the swept ``dim`` (x) and a log frequency axis (y, ``log_rows``), the order lines f1 f2 f3 f4 f_t f_m
    drawn on the lines they mark and labelled at the panel's right edge (at the swept speed for dim = n_in,
    else at ``n_fixed``), for dim = n_in the moving intermodulation lines ``MOVING`` labelled at their
    turning point, the natural frequencies ``natural`` as ticks on the right edge.  17 cm wide."""
    from hgrbs.params import Parameters
    params = params if params is not None else Parameters()
    select = dict(select or {})
    fmax = float(ds.attrs["fmax"]) if fmax is None else fmax
    panels = []
    for s in signals:
        for v in (ds[side_by_side].values if side_by_side else [None]):
            panels.append((s, {**select, **({side_by_side: v} if side_by_side else {})}))
    ncols = min(ncols, len(panels))
    nrows = math.ceil(len(panels) / ncols)
    H = panel_cm * nrows + 1.7
    fig, axes = journal_figure(H, nrows=nrows, ncols=ncols, squeeze=False)
    f = ds["frequency"].values
    kf = (f > 0) & (f <= fmax)
    x, xunit = _x_of(ds, dim)
    xe = np.r_[x[0] - 0.5 * (x[1] - x[0]), 0.5 * (x[1:] + x[:-1]), x[-1] + 0.5 * (x[-1] - x[-2])] \
        if x.size > 1 else np.r_[x[0] - 0.5, x[0] + 0.5]
    mesh = None
    speeds = dim == "n_in"
    nn = np.linspace(xe[0], xe[-1], 120)
    for ax, (s, sel) in zip(axes.flat, panels):
        A = ds["spectrum"].sel(signal=s, **sel).transpose(dim, "frequency").values[:, kf].astype(float)
        scale, unit = fine_display(_sig_unit(ds, s))
        top = sweep_top(ds, s, dim, sel, params, n_fixed, fmax)
        L = 20 * np.log10(np.maximum(np.nan_to_num(A), top * 1e-12) / top)
        fe, Lr = log_rows(f[kf], L, fmin, fmax)
        mesh = ax.pcolormesh(xe, fe, Lr.T, cmap="Greys", vmin=-range_db, vmax=0, shading="flat", rasterized=True)
        ax.set_yscale("log")
        ax.set_ylim(fmin, fmax)
        ends = []
        for lab in ORDER_LINES:
            if speeds:
                fl = _line_freq(params, lab, nn)
                ax.plot(nn, fl, lw=0.6, ls=(0, (1.5, 2.5)), alpha=0.9, **series_style(lab, nn.size, ms=2.2))
                ends.append((math.log10(fl[-1]), line_symbol(lab), _color(lab)))
            else:
                fl = _line_freq(params, lab, n_fixed)[0]
                ax.axhline(fl, color=_color(lab), lw=0.6, ls=(0, (1.5, 2.5)), alpha=0.9)
                ends.append((math.log10(fl), line_symbol(lab), _color(lab)))
        if speeds:
            for q, lab in enumerate(MOVING):
                fl = _line_freq(params, lab, nn)
                ax.plot(nn, fl, color=MOVING_COLOR, lw=0.5, ls=(0, (3, 2)))
                k = int(np.argmin(fl))
                rel = (nn[k] - nn[0]) / (nn[-1] - nn[0])
                if ax is axes.flat[0] and 0.05 < rel < 0.95:
                    ax.annotate(line_symbol(lab), (nn[k], fmin), xytext=(nn[k], fmin * (1.1, 2.0, 3.7, 6.8)[q % 4]),
                                textcoords="data", ha="left" if rel < 0.3 else "right" if rel > 0.7 else "center",
                                va="bottom", fontsize=8, color="#666622",
                                bbox=dict(boxstyle="square,pad=0.05", fc="white", ec="none", alpha=0.8),
                                arrowprops=dict(arrowstyle="-", lw=0.4, color="#666622"))
        ok = [e for e in ends if math.log10(fmin) <= e[0] <= math.log10(fmax)]
        if ok and ax in axes[:, -1]:
            lf0, lf1 = math.log10(fmin), math.log10(fmax)
            pos = spread([e[0] for e in ok], 0.085 * (lf1 - lf0), lf0, lf1)
            for (want, text, col), y in zip(ok, pos):
                ax.annotate(text, xy=(1.0, 10 ** want), xycoords=("axes fraction", "data"), xytext=(1.06, 10 ** y),
                            textcoords=("axes fraction", "data"), fontsize=8, color=col, va="center", ha="left",
                            annotation_clip=False,
                            arrowprops=dict(arrowstyle="-", lw=0.4, color=col, shrinkA=0, shrinkB=0))
        for fn in (natural if natural is not None else []):
            if fmin <= fn <= fmax:
                ax.plot([1.0, 1.035], [fn, fn], transform=ax.get_yaxis_transform(), color="#00a0a0", lw=0.6,
                        clip_on=False)
        ticks = [v for v in (5, 10, 20, 50, 100, 200, 500, 1000, 2000) if fmin <= v <= fmax]
        ax.set_yticks(ticks, [f"{v:g}" for v in ticks])
        ax.yaxis.set_minor_formatter(_plt().NullFormatter())
        ax.set_xlim(xe[0], xe[-1])
        extra = ", ".join(("model " if k == "clearance_model" else f"{symbol(k)} = ") + f"{v:g}" for k, v in sel.items()
                          if side_by_side and k == side_by_side)
        _panel_tag(ax, f"{symbol(s)}{' (' + extra + ')' if extra else ''}\n0 dB={top * scale:.3g} {unit}")
    for ax in axes[:, 0]:
        ax.set_ylabel("frequency [Hz]")
    for ax in axes[-1, :]:
        ax.set_xlabel(f"{symbol(dim)} [{xunit}]")
    for ax in list(axes.flat)[len(panels):]:
        ax.set_visible(False)
    fig.subplots_adjust(left=0.08, right=0.855, top=1 - 0.2 / H, bottom=1.0 / H, wspace=0.42, hspace=0.32)
    cax = fig.add_axes([0.905, 0.25, 0.015, 0.5])
    cb = fig.colorbar(mesh, cax=cax)
    cb.set_label("level [dB re the panel's largest line]")
    save_figure(fig, path)
    _plt().close(fig)
    return Path(path)


_THRESHOLD_DASHES = ((4, 2), (1, 1.5), (6, 1, 1, 1))


def line_curves(items, dim, x, xunit, path, curves: dict, tops: dict, set_tags=("",), styles=("-",),
                set_names=("",), ncols: int = 4, marks: dict | None = None, params=None,
                within_db: float = WITHIN_DB, units: dict | None = None):
    """Line amplitude (log) against the swept parameter, a panel per signal; each line in its colour,
    points absent by the presence rule grey (open markers), the signal's threshold (``within_db`` below its
    largest present line) dashed grey; for several ``set_tags`` (e.g. the two clearance models) one line
    style each.  ``curves``: key -> {"a", "present"} as in numbers.json; ``tops``: key -> the signal's
    largest present line per point.  ``marks``: {signal: [(x, text)]} (e.g. the paper's peak speeds).
    One legend for the figure (the colours are the same in every panel).  17 cm wide."""
    from matplotlib.lines import Line2D
    ncols = min(ncols, len(items))
    nrows = math.ceil(len(items) / ncols)
    H = 4.5 * nrows + 1.9
    fig, axes = journal_figure(H, nrows=nrows, ncols=ncols, squeeze=False)
    used = []
    for ax, (s, labels) in zip(axes.flat, items):
        scale, unit = fine_display((units or {}).get(s, "m"))
        lo = np.inf
        for tag, ls, sname in zip(set_tags, styles, set_names):
            pre = tag + ":" if tag else ""
            for lab in labels:
                c = curves[f"{pre}{s}@{lab}"]
                y = np.array([np.nan if v is None else v for v in c["a"]], float) * scale
                pres = np.array([ch == "1" for ch in c["present"]], bool)
                ax.plot(x, np.where(pres, y, np.nan), ls=ls, lw=0.9, **series_style(lab, len(x)))
                ax.plot(x, y, ls=ls, color="0.75", lw=0.5, zorder=0)
                ax.plot(x[~pres], y[~pres], "o", color="0.6", mfc="none", mec="0.6", ms=2.5, mew=0.5, zorder=1)
                if lab not in used:
                    used.append(lab)
                if np.any(pres):
                    lo = min(lo, np.nanmin(y[pres]))
            if f"{pre}{s}" in tops:
                t = np.array([np.nan if v is None else v for v in tops[f"{pre}{s}"]], float) * scale
                ax.plot(x, t * 10 ** (-within_db / 20), color="0.45", lw=0.6, dashes=_THRESHOLD_DASHES[styles.index(ls)])
                lo = min(lo, np.nanmin(t) * 10 ** (-(within_db + 15) / 20))
        ax.set_yscale("log")
        y0, y1 = ax.get_ylim()
        ax.set_ylim(lo if np.isfinite(lo) else y0, y1 * (y1 / (lo if np.isfinite(lo) else y0)) ** 0.22)
        plain_ticks(ax, "y")
        for xm, text in (marks or {}).get(s, []):
            ax.axvline(xm, color="0.4", lw=0.6, ls=":")
        _panel_tag(ax, f"{symbol(s)} [{unit}]")
        if ax in axes[:, 0]:
            ax.set_ylabel("amplitude")
        ax.grid(alpha=0.3, which="major", lw=0.4)
        ax.set_xlabel(f"{symbol(dim)} [{xunit}]", labelpad=1)
    for ax in list(axes.flat)[len(items):]:
        ax.set_visible(False)
    handles = [Line2D([], [], lw=1.2, label=line_symbol(lab), **series_style(lab, 2)) for lab in used]
    for k, (ls, sname) in enumerate(zip(styles, set_names)):
        handles.append(Line2D([], [], color="0.45", lw=0.8, dashes=_THRESHOLD_DASHES[k],
                              label=f"threshold (−{within_db:g} dB re the largest line)" + (f", {sname}" if sname else "")))
    handles.append(Line2D([], [], color="0.75", lw=0.5, label="all points, as read"))
    handles.append(Line2D([], [], color="0.6", ls="none", marker="o", mfc="none", mec="0.6", ms=3, mew=0.7,
                          label="absent (presence rule)"))
    for ls, sname in zip(styles, set_names):
        if sname:
            handles.append(Line2D([], [], color="k", ls=ls, lw=0.9, label=sname))
    if marks:
        handles.append(Line2D([], [], color="0.4", ls=":", lw=0.8, label="paper's extremum"))
    nc = 4
    fig.legend(handles=handles, loc="lower center", ncol=nc, frameon=False,
               bbox_to_anchor=(0.5, 0.0), handlelength=1.8, columnspacing=1.0)
    fig.subplots_adjust(left=0.1, right=0.99, top=1 - 0.2 / H, bottom=(1.3 + 0.42 * math.ceil(len(handles) / nc)) / H,
                        wspace=0.3, hspace=0.42)
    save_figure(fig, path)
    _plt().close(fig)
    return Path(path)


# ---- order tracking: run-up, order map with the Campbell crossings, order cuts -------------------------

def excitation_orders(params) -> dict[str, float]:
    """The excitation lines as orders of the input shaft (cycles per revolution); f_t is not an order."""
    fr = params.frequencies(60.0)          # f1 = 1 Hz: every line's frequency is its order
    return {"f1": 1.0, "f2": fr["f2"], "f3": fr["f3"], "f4": fr["f4"], "f_m": fr["f_m"]}


def order_map_figure(om, path, params, signal: str, unit: str, campbell=None, orders: dict | None = None,
                     range_db: float = 80.0, omin: float = 0.5, marks: dict | None = None):
    """Left: the order map (input speed against order, log, dB re its largest, ``log_rows``), the
    excitation orders marked at both edges and labelled, the natural frequencies as the curves
    order = 60 f_n / n (dotted) and the crossings of ``campbell`` (the one linearised along the run's
    operating points) marked.  Right: the order cuts, the crossing speeds of each order marked; ``marks``:
    {order label: [speeds]} further speeds to mark (the steady-state resonances).  17 cm wide."""
    from hgrbs.analysis import order_cuts
    orders = orders if orders is not None else excitation_orders(params)
    scale, dunit = fine_display(unit)
    H = 8.0
    fig, (axm, axc) = journal_figure(H, ncols=2, gridspec_kw={"width_ratios": [1.2, 1]})
    A = om.amplitude
    top = np.nanmax(A[:, om.orders >= omin])
    L = 20 * np.log10(np.maximum(A, top * 1e-12) / top)
    sp = om.speed
    se = np.r_[sp[0] - 0.5 * (sp[1] - sp[0]), 0.5 * (sp[1:] + sp[:-1]), sp[-1] + 0.5 * (sp[-1] - sp[-2])]
    keep = om.orders >= omin
    oe, Lrow = log_rows(om.orders[keep], L[:, keep], omin, om.orders[-1], rows=300)
    mesh = axm.pcolormesh(se, oe, Lrow.T, cmap="Greys", vmin=-range_db, vmax=0, shading="flat", rasterized=True)
    axm.set_yscale("log")
    axm.set_ylim(omin, om.orders[-1])
    for lab, k in orders.items():
        for x0, x1 in ((se[0], se[0] + 0.03 * (se[-1] - se[0])), (se[-1] - 0.03 * (se[-1] - se[0]), se[-1])):
            axm.plot([x0, x1], [k, k], color=_color(lab), lw=2.0, solid_capstyle="butt")
        axm.annotate(line_symbol(lab), (1.0, k), xycoords=("axes fraction", "data"), xytext=(3, 0),
                     textcoords="offset points", va="center", fontsize=8, color=_color(lab), annotation_clip=False)
    if campbell is not None:
        nn = np.linspace(se[0], se[-1], 100)
        for j in range(campbell.natural.shape[1]):
            fn = np.interp(nn, campbell.speeds, campbell.natural[:, j])
            axm.plot(nn, 60.0 * fn / nn, color="#00a0a0", lw=0.5, ls=":",
                     label="natural frequency (order 60 $f_n$/$n_1$)" if j == 0 else None)
        cr = [c for c in campbell.crossings if c.excitation in orders and se[0] <= c.n_in <= se[-1]]
        axm.plot([c.n_in for c in cr], [orders[c.excitation] for c in cr], "o", mfc="none", mec="#D55E00", ms=5,
                 mew=0.9, label="crossing (Campbell along the run)")
        axm.legend(loc="lower left", bbox_to_anchor=(-0.02, 1.0), frameon=False, borderaxespad=0.2, ncol=1,
                   handlelength=1.5)
    axm.set_xlim(se[0], se[-1])
    axm.set_xlabel(f"{symbol('n_in')} [r/min]")
    axm.set_ylabel("order of the input shaft")
    plain_ticks(axm, "y")
    cb = fig.colorbar(mesh, ax=axm, pad=0.09)
    cb.set_label(f"dB re {top * scale:.3g} {dunit}")
    cuts = order_cuts(om, list(orders.values()))
    for lab, k in orders.items():
        axc.semilogy(sp, cuts[float(k)] * scale, lw=0.9, label=line_symbol(lab), **series_style(lab, sp.size))
        if campbell is not None:
            for c in campbell.crossings:
                if c.excitation == lab and sp[0] <= c.n_in <= sp[-1]:
                    axc.axvline(c.n_in, color=_color(lab), lw=0.5, ls=":")
        for m in (marks or {}).get(lab, []):
            axc.plot([m], [np.interp(m, sp, cuts[float(k)]) * scale], "v", color=_color(lab), ms=4)
    axc.set_xlabel(f"{symbol('n_in')} [r/min]")
    axc.set_ylabel(f"{symbol(signal)} order amplitude [{dunit}]")
    plain_ticks(axc, "y")
    axc.grid(alpha=0.3, which="major", lw=0.4)
    axc.legend(ncol=5, loc="upper center", bbox_to_anchor=(0.5, 1.13), frameon=False, handlelength=1.2,
               columnspacing=0.8)
    fig.subplots_adjust(left=0.08, right=0.99, top=0.84, bottom=0.16, wspace=0.42)
    save_figure(fig, path)
    _plt().close(fig)
    return Path(path), cuts
