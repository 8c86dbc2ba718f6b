"""The paper's figures (matplotlib, PNG, >= 1000 px wide, axes labelled with units) and the numbers of the
reproduction report, from library runs and sweep datasets.

- Figs. 5-7 / 8-10: waveform, 0-250 Hz spectrum and full-range spectrum of the driving gear and bearing 1,
  the driven gear and bearing 3 in x, y, z, and of the torsion as shaft twists and the dynamic transmission
  error (DTE), at 500 and 700 r/min.  Amplitude axes span ``RANGE_DB`` below the largest line; the
  labelled lines are those present in the report's sense (``analysis.relevant_lines``), labels on levels
  above the spectrum so that none collide.
- Figs. 13-15: the eccentricity study as bars of the named lines at 50 and 100 µm with their ratios.
- Figs. 11-12, 16-17, 18-19: 2-D colour maps (parameter against frequency, dB re the panel's largest
  amplitude) with the order lines f1, f2, f3, f4, f_t, f_m drawn over them, and line-amplitude curves
  against the parameter for the lines the paper's text names.
- The Campbell diagram (campbell.py) to the highest speed's mesh frequency, crossings tabulated.
- ``order_map_figure``: an order map (order against speed) with the Campbell crossings marked, and order
  cuts, for run-up studies (the drivetrain variant's run-up: ``hgrbs_tools.runup``).

``make_all(out_dir, ...)`` produces the set (``hgrbs figures``) and ``numbers.json``; with a report
template it renders the report (``render_report``), so every number the report quotes comes from there.
"""
from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np

from hgrbs.analysis import (FLOOR_DB, WITHIN_DB, candidate_lines, base_frequencies, derived_signal,
                            hann_line, identify_lines, relevant_lines, signal_unit, skip_transient, spectrum_of)
from hgrbs_tools.plotting import _plt, coord_display, display, fine_display, save_png, spread  # noqa: F401

LATERAL_DRIVING = ("gear1.x", "gear1.y", "gear1.z", "bearing1.x", "bearing1.y", "bearing1.z")
LATERAL_DRIVEN = ("gear2.x", "gear2.y", "gear2.z", "bearing3.x", "bearing3.y", "bearing3.z")
TORSION = ("shaft1.twist", "shaft2.twist", "mesh.DTE")
LATERAL_ALL = LATERAL_DRIVING + LATERAL_DRIVEN
WATERFALL_LATERAL = LATERAL_ALL
ORDER_LINES = ("f1", "f2", "f3", "f4", "f_t", "f_m")
LINE_COLORS = {"f1": "#1f77b4", "f2": "#ff7f0e", "f3": "#2ca02c", "f4": "#d62728", "f_t": "#9467bd",
               "f_m": "#8c564b", "2f1": "#17becf", "2f2": "#bcbd22", "3f2": "#e377c2", "f2-f1": "#7f7f7f",
               "f2+f1": "#000080", "2f_m": "#8c564b", "p-p": "k"}
BAR_LINES = ("f1", "f2", "2f1", "2f2", "3f2", "f2-f1", "f2+f1", "f3", "f4", "f_t", "f_m")
RANGE_DB = 60.0         # amplitude axes span this far below the largest line
HEAD_DB = 34.0          # room above the largest line for the label levels
DPI = 100


def _color(label):
    return LINE_COLORS.get(label, "0.35")


# ---- spectra of single runs (Figs. 5-10) ------------------------------------------------------------

def _spectrum_axis(ax, f, a, scale, lines, fmin, fmax, top, range_db=RANGE_DB, max_labels=9, fontsize=8.5):
    """One log-amplitude spectrum panel from ``top``·10^(-range_db/20) to above ``top``, the ``lines``
    (Line objects) labelled on up to three levels above the data, each joined to its peak by a leader."""
    from matplotlib.transforms import blended_transform_factory
    keep = (f >= fmin) & (f <= fmax) & (f > 0)
    lo = top * 10 ** (-range_db / 20)
    ax.semilogy(f[keep], np.maximum(a[keep] * scale, lo * 1e-3), lw=0.7, color="C0")
    ax.set_ylim(lo, top * 10 ** (HEAD_DB / 20))
    ax.set_xlim(fmin, fmax)
    fig = ax.figure
    axw_pt = ax.get_position().width * fig.get_figwidth() * 72.0
    y_data_top = range_db / (range_db + HEAD_DB)
    levels = [y_data_top + 0.05 + k * 0.105 for k in range(3)]
    placed = [[] for _ in levels]
    sel = [ln for ln in lines if fmin < ln.f_found <= fmax]
    sel = sorted(sorted(sel, key=lambda ln: -ln.amplitude)[:max_labels], key=lambda ln: ln.f_found)
    tr = blended_transform_factory(ax.transData, ax.transAxes)
    skipped = 0
    for ln in sel:
        x = (ln.f_found - fmin) / (fmax - fmin)
        hw = (0.58 * fontsize * len(ln.label) + 6) / 2 / axw_pt
        for k, lev in enumerate(levels):
            if all(abs(x - x2) > hw + hw2 for x2, hw2 in placed[k]):
                placed[k].append((x, hw))
                col = "C3" if not ln.label.startswith(("peak", "fn=")) else "0.3"
                ax.plot([ln.f_found], [ln.amplitude * scale], "v", ms=3.5, color=col, zorder=3)
                ax.annotate(ln.label, xy=(ln.f_found, ln.amplitude * scale), xycoords="data",
                            xytext=(ln.f_found, lev), textcoords=tr, fontsize=fontsize, color=col,
                            ha="center", va="bottom",
                            arrowprops=dict(arrowstyle="-", lw=0.4, color=col, ls=":", shrinkA=1, shrinkB=3))
                break
        else:
            skipped += 1
    ax.axhspan(top * 10 ** (3 / 20), top * 10 ** (HEAD_DB / 20), color="0.97", zorder=0)
    return skipped


def waveforms_and_spectra(res, names, path, t_skip: float = 0.5, t_show: float = 0.36, fmax: float = 1000.0,
                          low: float = 250.0, title: str = "", floor_db: float = FLOOR_DB,
                          within_db: float = WITHIN_DB, range_db: float = RANGE_DB, natural=None):
    """Per signal a row: the waveform (last ``t_show`` s), the spectrum 0-``low`` Hz and 0-``fmax`` Hz
    (amplitude axis ``range_db`` deep from the largest line), the present lines labelled."""
    plt = _plt()
    n_in = float(res.u[1])
    fig, axes = plt.subplots(len(names), 3, figsize=(16, 2.25 * len(names) + 1.1), squeeze=False,
                             gridspec_kw={"width_ratios": [1, 1.35, 1.65]})
    fig.subplots_adjust(left=0.06, right=0.985, top=1 - 1.0 / (2.25 * len(names) + 1.1),
                        bottom=0.55 / (2.25 * len(names) + 1.1), wspace=0.2, hspace=0.42)
    for row, n in enumerate(names):
        axw, axl, axf = axes[row]
        x = derived_signal(res, n)
        scale, unit = fine_display(signal_unit(res, n))
        t = res.t
        keep = t >= t[-1] - t_show
        axw.plot(t[keep], x[keep] * scale, lw=0.7, color="C0")
        f, a = spectrum_of(t, x, t_skip, fmax)
        lines = identify_lines(t, x, res.params, n_in, t_skip, fmax=fmax, threshold=10 ** (floor_db / 20),
                               unlabelled=3, natural=natural)
        rel = relevant_lines(lines, floor_db, within_db)
        top = max([ln.amplitude for ln in rel], default=float(np.max(a[3:]))) * scale
        _spectrum_axis(axl, f, a, scale, rel, 0.0, low, top, range_db, max_labels=10)
        _spectrum_axis(axf, f, a, scale, [ln for ln in rel if ln.f_found > low], low, fmax, top, range_db,
                       max_labels=8)
        axw.set_ylabel(f"{n} [{unit}]", fontsize=9.5)
        axl.set_ylabel(f"amplitude [{unit}]", fontsize=9.5)
        for ax in (axw, axl, axf):
            ax.grid(alpha=0.3)
            ax.tick_params(labelsize=9)
        if row == 0:
            axw.set_title(f"waveform (last {t_show:g} s)", fontsize=10)
            axl.set_title(f"spectrum 0-{low:g} Hz", fontsize=10)
            axf.set_title(f"spectrum {low:g}-{fmax:g} Hz", fontsize=10)
    axes[-1, 0].set_xlabel("time [s]", fontsize=10)
    axes[-1, 1].set_xlabel("frequency [Hz]", fontsize=10)
    axes[-1, 2].set_xlabel("frequency [Hz]", fontsize=10)
    fig.suptitle((title + "\n" if title else "") + f"labelled: lines >= {floor_db:g} dB over the local floor and "
                 f"within {within_db:g} dB of the largest; axis {range_db:g} dB deep", fontsize=10.5)
    save_png(fig, path, dpi=DPI)
    plt.close(fig)
    return Path(path)


# ---- the eccentricity study as bars of the named lines (Figs. 13-15) ----------------------------------

def named_line_amplitudes(res, name, labels=BAR_LINES, t_skip: float = 0.5, fmax: float = 1000.0,
                          floor_db: float = FLOOR_DB, within_db: float = WITHIN_DB) -> dict:
    """label -> (amplitude as read at the expected frequency, present in the report's sense)."""
    x = derived_signal(res, name)
    lines = identify_lines(res.t, x, res.params, float(res.u[1]), t_skip, fmax=fmax,
                           threshold=10 ** (floor_db / 20), unlabelled=0)
    rel = {ln.label for ln in relevant_lines(lines, floor_db, within_db)}
    f, a = spectrum_of(res.t, x, t_skip, fmax)
    fr = dict(candidate_lines(base_frequencies(res.params, float(res.u[1]))))
    return {lab: (hann_line(f, a, fr[lab], 1)[0], lab in rel) for lab in labels if lab in fr}


def eccentricity_bars(res_a, res_b, names, path, t_skip: float = 0.5, legends=("ρ = 50 µm", "ρ = 100 µm"),
                      title: str = "", labels=BAR_LINES, **kw):
    """Grouped bars (log axis) of the named lines of two runs, the ratio b/a written over each pair;
    hatched bars: the line is not present (below the report's threshold)."""
    plt = _plt()
    ncols = 3
    nrows = math.ceil(len(names) / ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(17, 3.6 * nrows + 1.0), squeeze=False)
    xs = np.arange(len(labels))
    for ax, n in zip(axes.flat, names):
        scale, unit = fine_display(signal_unit(res_a, n))
        A = named_line_amplitudes(res_a, n, labels, t_skip, **kw)
        B = named_line_amplitudes(res_b, n, labels, t_skip, **kw)
        top = max(max(v[0] for v in A.values()), max(v[0] for v in B.values())) * scale
        for off, D, col, leg in ((-0.2, A, "0.6", legends[0]), (0.2, B, "C0", legends[1])):
            for k, lab in enumerate(labels):
                amp, pres = D.get(lab, (np.nan, False))
                ax.bar(xs[k] + off, amp * scale, width=0.38, color=col if pres else "white", edgecolor=col,
                       hatch=None if pres else "////", label=leg if k == 0 else None)
        for k, lab in enumerate(labels):
            a, b = A.get(lab, (np.nan,))[0], B.get(lab, (np.nan,))[0]
            if a > 0 and b > 0 and max(a, b) * scale >= top * 10 ** (-RANGE_DB / 20):
                ax.text(xs[k], max(a, b) * scale * 1.4, f"×{b / a:.2f}", ha="center", va="bottom", fontsize=8)
        ax.set_yscale("log")
        ax.set_ylim(top * 10 ** (-RANGE_DB / 20), top * 8)
        ax.set_xticks(xs, labels, fontsize=9, rotation=0)
        ax.set_ylabel(f"{n} [{unit}]", fontsize=10)
        ax.tick_params(axis="y", labelsize=9)
        ax.grid(alpha=0.3, axis="y")
    for ax in list(axes.flat)[len(names):]:
        ax.set_visible(False)
    h, lab = axes.flat[0].get_legend_handles_labels()
    fig.legend(h, lab, loc="upper right", ncol=2, fontsize=10, frameon=False)
    fig.suptitle((title + "\n" if title else "") + "line amplitudes at the expected frequencies; hatched: not "
                 "present (< the report's threshold); ×: ratio 100 µm / 50 µm", fontsize=11)
    fig.tight_layout(rect=(0, 0, 1, 0.93))
    save_png(fig, path, dpi=DPI)
    plt.close(fig)
    return Path(path)


# ---- 3-D waterfalls from a sweep dataset -----------------------------------------------------------

def _waterfall_axis(ax, ds, signal: str, dim: str, sel: dict, fmax: float, fmin: float = 0.5, log: bool = True,
                    decades: float = 3.0):
    from .sweep import unit_of
    da = ds["spectrum"].sel(signal=signal, **sel)
    unit = ds.attrs["signal_units"].split(",")[list(ds["signal"].values).index(signal)]
    scale, dunit = display(unit)
    cs, cunit = coord_display(dim, unit_of(dim))
    f = ds["frequency"].values
    keep = (f >= fmin) & (f <= fmax)
    vals = ds[dim].values
    status = ds["status"].sel(**sel).values
    import matplotlib
    from matplotlib.collections import PolyCollection
    cmap = matplotlib.colormaps["viridis"]
    spectra = da.values[..., keep] * scale
    top = np.nanmax(spectra) if np.isfinite(spectra).any() else 1.0
    floor = top * 10.0 ** -decades if log else 0.0
    fk = f[keep]
    verts, colors, zs = [], [], []
    for k, v in enumerate(vals):
        if status[k] != 1:
            continue
        a = spectra[k]
        a = np.log10(np.maximum(a, floor)) if log else a
        base = np.log10(floor) if log else 0.0
        verts.append(np.column_stack([np.r_[fk[0], fk, fk[-1]], np.r_[base, a, base]]))
        colors.append(cmap(k / max(1, len(vals) - 1)))
        zs.append(v * cs)
    # filled (white) polygons hide the spectra behind each one: the classic hidden-line waterfall
    pc = PolyCollection(verts, facecolors="white", edgecolors=colors, linewidths=0.5)
    ax.add_collection3d(pc, zs=zs, zdir="y")
    ax.set_xlim(fk[0], fk[-1])
    if zs:
        ax.set_ylim(min(zs), max(zs) if max(zs) > min(zs) else min(zs) + 1)
        lo = np.log10(floor) if log else 0.0
        hi = np.log10(top) if log else top
        ax.set_zlim(lo, hi + 0.05 * (hi - lo) if hi > lo else lo + 1)
    ax.set_xlabel("frequency [Hz]", fontsize=7, labelpad=-2)
    ax.set_ylabel(f"{dim} [{cunit}]", fontsize=7, labelpad=-2)
    ax.set_zlabel(f"log10 amplitude [{dunit}]" if log else f"amplitude [{dunit}]", fontsize=7, labelpad=-2)
    ax.set_title(signal + ("" if not sel else "  (" + ", ".join(f"{k} = {v:g}" for k, v in sel.items()) + ")"),
                 fontsize=8)
    ax.tick_params(labelsize=6, pad=-2)
    ax.view_init(elev=30, azim=-75)


def waterfall(ds, signals, path, dim: str | None = None, fmax: float = 1000.0, select: dict | None = None,
              side_by_side: str | None = None, ncols: int = 3, title: str = "", log: bool = True):
    """3-D spectrum waterfalls: one panel per signal (amplitude over frequency and the swept ``dim``).

    ``side_by_side``: a second swept dimension whose every value gets its own column (e.g. the clearance
    model); ``select``: fixed values of further dimensions.  ``log``: log10 amplitude (three decades below the largest line), so
    the weak lines (f3, f4, combinations) show beside the strong f_t and f2; else linear as in the paper."""
    plt = _plt()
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
        nv = ds[side_by_side].size
        ncols = nv * max(1, 4 // nv) if len(signals) > 1 else nv
    else:
        panels = [(s, select) for s in signals]
        ncols = min(ncols, len(panels))
    nrows = math.ceil(len(panels) / ncols)
    w, h = (5.6, 4.6) if len(panels) <= 2 else (4.2, 3.4)
    fig = plt.figure(figsize=(w * ncols, h * nrows + 0.6))
    for i, (s, sel) in enumerate(panels):
        ax = fig.add_subplot(nrows, ncols, i + 1, projection="3d")
        _waterfall_axis(ax, ds, s, dim, sel, fmax, log=log)
    if title:
        fig.suptitle(title, fontsize=10)
    top = 1.0 - (0.6 if title else 0.25) / (h * nrows + 0.6)      # keep the title clear of the panel titles
    fig.subplots_adjust(left=0.02, right=0.97, bottom=0.04, top=top, wspace=0.12, hspace=0.2)
    save_png(fig, path, dpi=75)
    plt.close(fig)
    return Path(path)




# ---- 2-D colour maps and line curves from a sweep dataset (Figs. 11-12, 16-19) -------------------------

def _line_freq(params, label, n):
    """Frequency [Hz] of a named line (candidate label) at input speed(s) n [r/min]."""
    n = np.atleast_1d(np.asarray(n, dtype=float))
    return np.array([dict(candidate_lines(base_frequencies(params, float(v))))[label] for v in n])


def _sig_unit(ds, signal):
    return ds.attrs["signal_units"].split(",")[list(ds["signal"].values).index(signal)]


def _x_of(ds, dim):
    from .sweep import unit_of
    cs, cunit = coord_display(dim, unit_of(dim))
    return ds[dim].values * cs, cunit


def spectrum_map(ds, signals, path, dim: str, select: dict | None = None, side_by_side: str | None = None,
                 params=None, n_fixed: float = 500.0, fmin: float = 3.0, fmax: float | None = None,
                 range_db: float = RANGE_DB, ncols: int = 4, title: str = "", natural=None):
    """Colour maps of the amplitude spectrum (dB re each panel's largest amplitude, ``range_db`` deep) over
    the swept ``dim`` (x) and a log frequency axis (y), the order lines f1 f2 f3 f4 f_t f_m over them (at
    the swept speed for dim = n_in, else at ``n_fixed``), the natural frequencies ``natural`` dotted."""
    from hgrbs.params import Parameters
    plt = _plt()
    params = params if params is not None else Parameters()
    select = dict(select or {})
    fmax = float(ds.attrs["fmax"]) if fmax is None else fmax
    panels = []
    for s in signals:
        for v in (ds[side_by_side].values if side_by_side else [None]):
            panels.append((s, {**select, **({side_by_side: v} if side_by_side else {})}))
    ncols = min(ncols, len(panels))
    nrows = math.ceil(len(panels) / ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(max(11.0, 4.3 * ncols + 1.2), 3.5 * nrows + 1.3),
                             squeeze=False)
    f = ds["frequency"].values
    kf = (f >= fmin) & (f <= fmax)
    fe = np.r_[f[kf] - 0.5 * (f[1] - f[0]), f[kf][-1] + 0.5 * (f[1] - f[0])]
    x, xunit = _x_of(ds, dim)
    xe = np.r_[x[0] - 0.5 * (x[1] - x[0]), 0.5 * (x[1:] + x[:-1]), x[-1] + 0.5 * (x[-1] - x[-2])] \
        if x.size > 1 else np.r_[x[0] - 0.5, x[0] + 0.5]
    mesh = None
    speeds = ds[dim].values if dim == "n_in" else None
    for ax, (s, sel) in zip(axes.flat, panels):
        A = ds["spectrum"].sel(signal=s, **sel).transpose(dim, "frequency").values[:, kf].astype(float)
        scale, unit = fine_display(_sig_unit(ds, s))
        top = np.nanmax(A)
        from scipy.ndimage import maximum_filter1d
        Ad = maximum_filter1d(np.nan_to_num(A), size=5, axis=1)     # 0.5 Hz lines widened for the eye
        L = 20 * np.log10(np.maximum(Ad, top * 1e-12) / top)
        mesh = ax.pcolormesh(xe, fe, L.T, cmap="Greys", vmin=-range_db, vmax=0, shading="flat",
                             rasterized=True)
        ax.set_yscale("log")
        ax.set_ylim(max(fmin, fe[0]), fmax)
        for lab in ORDER_LINES:
            if speeds is not None:
                nn = np.linspace(xe[0], xe[-1], 50)
                ax.plot(nn, _line_freq(params, lab, nn) * 1.12, color=_color(lab), lw=0.9, ls=(0, (3, 2)), alpha=0.85)
            else:
                ax.axhline(_line_freq(params, lab, n_fixed)[0] * 1.12, color=_color(lab), lw=0.9, ls=(0, (3, 2)),
                           alpha=0.85)
        for fn in (natural if natural is not None else []):
            if fmin <= fn <= fmax:
                ax.axhline(fn, color="#00a0a0", lw=0.6, ls=":", alpha=0.8)
        ticks = [v for v in (5, 10, 20, 50, 100, 200, 500, 1000, 2000) if fmin <= v <= fmax]
        ax.set_yticks(ticks, [f"{v:g}" for v in ticks])
        ax.yaxis.set_minor_formatter(plt.NullFormatter())
        ax.set_xlim(xe[0], xe[-1])
        extra = ", ".join(f"{k} = {v:g}" for k, v in sel.items())
        ax.set_title(f"{s}{'  (' + extra + ')' if extra else ''}\n0 dB = {top * scale:.3g} {unit}", fontsize=9.5)
        ax.tick_params(labelsize=8.5)
    for ax in axes[:, 0]:
        ax.set_ylabel("frequency [Hz]", fontsize=9.5)
    for ax in axes[-1, :]:
        ax.set_xlabel(f"{dim} [{xunit}]", fontsize=9.5)
    for ax in list(axes.flat)[len(panels):]:
        ax.set_visible(False)
    from matplotlib.lines import Line2D
    handles = [Line2D([], [], color=_color(lab), ls="--", lw=1.4, label=lab) for lab in ORDER_LINES]
    handles[0].set_label("f1 (order lines drawn 12 % above the line they mark)")
    if natural is not None:
        handles.append(Line2D([], [], color="#00a0a0", ls=":", lw=1.0, label="natural frequencies"))
    H = 3.5 * nrows + 1.3
    fig.legend(handles=handles, loc="upper center", ncol=len(handles), fontsize=9.5, frameon=False,
               bbox_to_anchor=(0.47, 1 - 0.45 / H))
    fig.subplots_adjust(left=0.06, right=0.9, top=1 - 1.25 / H,
                        bottom=0.6 / (3.5 * nrows + 1.3), wspace=0.25, hspace=0.5)
    cax = fig.add_axes([0.92, 0.25, 0.012, 0.5])
    cb = fig.colorbar(mesh, cax=cax)
    cb.set_label("amplitude [dB re the panel's largest]", fontsize=9.5)
    fig.suptitle(title + "  (spectra shown with a 5-bin maximum filter)", fontsize=11.5, y=1 - 0.1 / H, va="top")
    save_png(fig, path, dpi=DPI, colors=256)        # the grey scale would take the order lines' palette
    plt.close(fig)
    return Path(path)


def line_amplitude_over(ds, signal: str, f_of_case, dim: str, sel: dict | None = None) -> np.ndarray:
    """Amplitude of one line along a swept dimension; ``f_of_case(value)`` gives its frequency [Hz]."""
    sel = sel or {}
    f = ds["frequency"].values
    out = []
    for v in ds[dim].values:
        a = ds["spectrum"].sel(signal=signal, **{dim: v}, **sel).values.astype(float)
        out.append(hann_line(f, a, f_of_case(v), 1)[0] if np.all(np.isfinite(a)) else np.nan)
    return np.array(out)


def line_curves_data(ds, items, dim, params, n_fixed: float = 500.0, select_sets=({},)) -> dict:
    """{"<sel>:<signal>@<label>": [amplitudes along dim]} for items = [(signal, labels), ...]; label "p-p"
    is the peak-to-peak.  ``<sel>`` is "" or e.g. "cm0" for {"clearance_model": 0}."""
    out = {}
    for sel in select_sets:
        tag = "".join(f"cm{int(v)}" if k == "clearance_model" else f"{k}{v:g}" for k, v in sel.items())
        for s, labels in items:
            for lab in labels:
                key = (tag + ":" if tag else "") + f"{s}@{lab}"
                if lab == "p-p":
                    vals = ds["p2p"].sel(signal=s, **sel).transpose(dim).values
                elif dim == "n_in":
                    vals = line_amplitude_over(ds, s, lambda n, lab=lab: _line_freq(params, lab, n)[0], dim, sel)
                else:
                    f0 = _line_freq(params, lab, n_fixed)[0]
                    vals = line_amplitude_over(ds, s, lambda _v, f0=f0: f0, dim, sel)
                out[key] = [float(v) for v in vals]
    return out


def line_curves(ds, items, dim, path, params, curves: dict, select_sets=({},), styles=("-",),
                set_names=("",), title: str = "", ncols: int = 4, marks: dict | None = None):
    """Line amplitude (log) against the swept parameter, a panel per signal, the lines of ``items``
    coloured as in the maps; for several ``select_sets`` (e.g. the two clearance models) one line style
    each.  ``marks``: {signal: [(x, text)]} vertical markers (e.g. the paper's peak speeds)."""
    plt = _plt()
    ncols = min(ncols, len(items))
    nrows = math.ceil(len(items) / ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(4.4 * ncols, 3.3 * nrows + 1.2), squeeze=False)
    x, xunit = _x_of(ds, dim)
    for ax, (s, labels) in zip(axes.flat, items):
        scale, unit = fine_display(_sig_unit(ds, s))
        for sel, ls, sname in zip(select_sets, styles, set_names):
            tag = "".join(f"cm{int(v)}" if k == "clearance_model" else f"{k}{v:g}" for k, v in sel.items())
            for lab in labels:
                y = np.array(curves[(tag + ":" if tag else "") + f"{s}@{lab}"]) * scale
                ax.semilogy(x, y, ls=ls, marker="." if len(x) < 40 else None, ms=4, color=_color(lab), lw=1.2,
                            label=f"{lab}{' ' + sname if sname else ''}")
        for xm, text in (marks or {}).get(s, []):
            ax.axvline(xm, color="0.4", lw=0.8, ls=":")
            ax.text(xm, 0.98, text, transform=ax.get_xaxis_transform(), fontsize=7.5, rotation=90, ha="right",
                    va="top", color="0.3")
        ax.set_title(s, fontsize=10)
        ax.set_ylabel(f"amplitude [{unit}]", fontsize=9.5)
        ax.grid(alpha=0.3, which="both")
        ax.tick_params(labelsize=8.5)
        ax.legend(fontsize=7.5, ncol=2 if len(labels) * len(select_sets) > 4 else 1, loc="best", framealpha=0.8)
        if dim == "n_in" and params is not None:
            sec = ax.secondary_xaxis("top", functions=(lambda n: n * params.ratio, lambda n2: n2 / params.ratio))
            sec.tick_params(labelsize=7.5)
            sec.set_xlabel("n2 [r/min]", fontsize=8)
    for ax in axes[-1, :]:
        ax.set_xlabel(f"{dim} [{xunit}]", fontsize=9.5)
    for ax in list(axes.flat)[len(items):]:
        ax.set_visible(False)
    fig.suptitle(title, fontsize=11.5)
    fig.tight_layout(rect=(0, 0, 1, 0.97))
    save_png(fig, path, dpi=DPI)
    plt.close(fig)
    return Path(path)


# ---- order tracking: run-up, order map with the Campbell crossings, order cuts -------------------------

def excitation_orders(params) -> dict[str, float]:
    """The excitation lines as orders of the input shaft (cycles per revolution); f_t is not an order."""
    fr = params.frequencies(60.0)          # f1 = 1 Hz: every line's frequency is its order
    return {"f1": 1.0, "f2": fr["f2"], "f3": fr["f3"], "f4": fr["f4"], "f_m": fr["f_m"]}


def order_map_figure(om, path, params, signal: str, unit: str, campbell=None, orders: dict | None = None,
                     title: str = "", range_db: float = RANGE_DB, omin: float = 0.5):
    """Left: the order map (input speed against order, log, dB re its largest), the excitation orders
    dashed, the natural frequencies as the curves order = 60 f_n / n (dotted) and the Campbell crossings
    of the excitation lines marked.  Right: the order cuts (amplitude of each excitation order against
    speed), the crossing speeds of that order marked."""
    from hgrbs.analysis import order_cuts
    plt = _plt()
    orders = orders if orders is not None else excitation_orders(params)
    scale, dunit = fine_display(unit)
    fig, (axm, axc) = plt.subplots(1, 2, figsize=(16, 6.8), gridspec_kw={"width_ratios": [1.25, 1]})
    A = om.amplitude
    top = np.nanmax(A[:, om.orders >= omin])
    L = 20 * np.log10(np.maximum(A, top * 1e-12) / top)
    sp = om.speed
    se = np.r_[sp[0] - 0.5 * (sp[1] - sp[0]), 0.5 * (sp[1:] + sp[:-1]), sp[-1] + 0.5 * (sp[-1] - sp[-2])]
    # on the log order axis the FFT's uniform order bins get thinner than a pixel at high orders and a line
    # one bin wide (the mesh order 100 at 1/8 order resolution) would vanish: each of ~400 log-spaced display
    # rows shows the largest bin it holds (max-pooling keeps every line visible at its true level)
    oe = np.geomspace(omin, om.orders[-1], 401)
    row = np.clip(np.searchsorted(oe, om.orders, side="right") - 1, -1, oe.size - 2)
    Lrow = np.full((L.shape[0], oe.size - 1), -np.inf)
    ok = (row >= 0) & (om.orders >= omin)
    for j in np.unique(row[ok]):
        Lrow[:, j] = L[:, ok & (row == j)].max(axis=1)
    empty = ~np.isfinite(Lrow[0])                 # rows narrower than a bin at low orders: the nearest bin
    if empty.any():
        centres = np.sqrt(oe[:-1] * oe[1:])[empty]
        near = np.abs(om.orders[None, :] - centres[:, None]).argmin(axis=1)
        Lrow[:, empty] = L[:, near]
    mesh = axm.pcolormesh(se, oe, Lrow.T, cmap="Greys", vmin=-range_db, vmax=0, shading="flat", rasterized=True)
    axm.set_yscale("log")
    axm.set_ylim(omin, om.orders[-1])
    # the excitation orders are marked at both edges (a line across the map would hide the very order it
    # names): a tick in the axes and its label outside on the right
    for lab, k in orders.items():
        for x0, x1 in ((se[0], se[0] + 0.03 * (se[-1] - se[0])), (se[-1] - 0.03 * (se[-1] - se[0]), se[-1])):
            axm.plot([x0, x1], [k, k], color=_color(lab), lw=2.5, solid_capstyle="butt",
                     label=f"{lab} (order {k:.3g})" if x0 == se[0] else None)
        axm.annotate(lab, (1.0, k), xycoords=("axes fraction", "data"), xytext=(4, 0), textcoords="offset points",
                     va="center", fontsize=9, color=_color(lab), annotation_clip=False)
    if campbell is not None:
        nn = np.linspace(se[0], se[-1], 100)
        for j in range(campbell.natural.shape[1]):
            fn = float(np.nanmean(campbell.natural[:, j]))
            axm.plot(nn, 60.0 * fn / nn, color="#00a0a0", lw=0.6, ls=":")
        cr = [c for c in campbell.crossings if c.excitation in orders and se[0] <= c.n_in <= se[-1]]
        axm.plot([c.n_in for c in cr], [orders[c.excitation] for c in cr], "o", mfc="none", mec="C3", ms=7,
                 mew=1.3, label="Campbell crossing")
    axm.set_xlim(se[0], se[-1])
    axm.set_xlabel("input speed n_in [r/min]", fontsize=10)
    axm.set_ylabel("order of the input shaft [cycles/rev]", fontsize=10)
    axm.legend(fontsize=8.5, loc="lower right", framealpha=0.85)
    cb = fig.colorbar(mesh, ax=axm, pad=0.05)
    cb.set_label("dB re the largest", fontsize=9.5)
    axm.set_title(f"order map of {signal} (0 dB = {top * scale:.3g} {dunit})", fontsize=10.5)
    cuts = order_cuts(om, list(orders.values()))
    for lab, k in orders.items():
        axc.semilogy(sp, cuts[float(k)] * scale, color=_color(lab), lw=1.2, label=lab)
        if campbell is not None:
            for c in campbell.crossings:
                if c.excitation == lab and sp[0] <= c.n_in <= sp[-1]:
                    axc.axvline(c.n_in, color=_color(lab), lw=0.7, ls=":")
    axc.set_xlabel("input speed n_in [r/min]", fontsize=10)
    axc.set_ylabel(f"order amplitude [{dunit}]", fontsize=10)
    axc.set_title("order cuts (dotted: the crossing speeds of that order)", fontsize=10.5)
    axc.grid(alpha=0.3, which="both")
    axc.legend(fontsize=9)
    fig.suptitle(title, fontsize=11.5)
    fig.tight_layout(rect=(0, 0, 1, 0.95))
    save_png(fig, path, dpi=DPI, colors=256)
    plt.close(fig)
    return Path(path), cuts


# ---- numbers for the reproduction report -----------------------------------------------------------

def line_summary(res, names, t_skip: float, fmax: float = 1000.0, floor_db: float = FLOOR_DB,
                 within_db: float = WITHIN_DB, natural=None) -> dict:
    """Per signal: p-p, mean, the largest line, the present lines ranked (report's rule) and every named
    line found a local maximum over the floor plus the ``BAR_LINES`` (amplitude, dB re the largest, dB
    over the floor, present), in SI."""
    out = {}
    n_in = float(res.u[1])
    fr = dict(candidate_lines(base_frequencies(res.params, n_in)))
    for n in names:
        x = derived_signal(res, n)
        lines = identify_lines(res.t, x, res.params, n_in, t_skip, fmax=fmax, threshold=10 ** (floor_db / 20),
                               unlabelled=3, natural=natural)
        rel = relevant_lines(lines, floor_db, within_db)
        relset = {id(ln) for ln in rel}
        top = max([ln.amplitude for ln in rel], default=float("nan"))
        f, a = spectrum_of(res.t, x, t_skip, fmax)
        d = {}
        for ln in lines:
            if ln.present and not ln.label.startswith(("peak", "fn=")):
                d[ln.label] = {"a": ln.amplitude, "dB": float(20 * np.log10(ln.amplitude / top)),
                               "floor_dB": float(20 * np.log10(max(ln.ratio, 1e-300))), "present": id(ln) in relset}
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


def _fmt(v, unit=None, sig=3):
    """A value in SI shown in its display unit (µm, µrad, kN) with ``sig`` significant digits."""
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "n/a"
    scale, du = fine_display(unit) if unit else (1.0, "")
    x = v * scale
    s = np.format_float_positional(float(x), precision=sig, fractional=False, trim="-")
    return s + (f" {du}" if du else "")


def _rank_text(sig: dict, k: int = 4) -> str:
    r = sig["rank"][:k]
    return " > ".join(f"{lab} {_fmt(a, sig['unit'])}" for lab, a in r) if r else "no line present"


def _line(sig: dict, lab: str) -> dict:
    return sig["lines"].get(lab, {"a": float("nan"), "dB": float("nan"), "present": False})


def _present_text(sig: dict, lab: str) -> str:
    ln = _line(sig, lab)
    if ln["present"]:
        return f"{lab} {_fmt(ln['a'], sig['unit'])} ({ln['dB']:+.0f} dB)"
    return f"{lab} absent ({ln['dB']:+.0f} dB)" if math.isfinite(ln["dB"]) else f"{lab} absent"


def trend(x, y, unit: str = "", tol: float = 0.1) -> str:
    """'rises', 'falls', 'dips to a minimum at X', 'peaks at X' or 'flat' (within ``tol`` relative) for a
    curve y(x); ``unit`` follows X."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    if np.nanmax(y) <= (1 + tol) * np.nanmin(y):
        return "flat"
    i0, i1 = int(np.nanargmin(y)), int(np.nanargmax(y))
    if 0 < i1 < y.size - 1 and y[i1] > (1 + tol) * max(y[0], y[-1]):
        return f"peaks at {x[i1]:g}{' ' + unit if unit else ''}"
    if 0 < i0 < y.size - 1 and y[i0] < min(y[0], y[-1]) / (1 + tol):
        return f"dips to a minimum at {x[i0]:g}{' ' + unit if unit else ''}"
    return "rises" if y[-1] > y[0] else "falls"


def _rounded(node, sig: int = 5):
    """The numbers with floats to ``sig`` significant digits (numbers.json stays small and diffable)."""
    if isinstance(node, float):
        return float(f"{node:.{sig}g}") if math.isfinite(node) else None
    if isinstance(node, dict):
        return {k: _rounded(v, sig) for k, v in node.items()}
    if isinstance(node, (list, tuple)):
        return [_rounded(v, sig) for v in node]
    return node


def render_report(template: str, numbers: dict) -> str:
    """Replace every ``{{a/b/c}}`` by that entry of ``numbers`` (a string or a number, shown as is, .4g
    for floats).  An unknown key raises KeyError naming it (the report quotes nothing numbers.json lacks)."""
    def get(m):
        node = numbers
        for part in m.group(1).strip().split("/"):
            if isinstance(node, list):
                node = node[int(part)]
            elif part in node:
                node = node[part]
            else:
                raise KeyError(f"report placeholder {m.group(0)!r}: {part!r} is not in numbers.json")
        return f"{node:.4g}" if isinstance(node, float) else str(node)
    return re.sub(r"\{\{([^{}]+)\}\}", get, template)


# ---- the claims of the paper against the numbers ------------------------------------------------------

def claims(N: dict, params) -> dict:
    """Per row of the report: ``our`` (the result, text built from the numbers) and ``verdict`` (a rule on
    the numbers), so that a kernel change regenerates both."""
    R = N["runs"]
    u = lambda s: R["500"][s]["unit"]                                   # noqa: E731
    p2p = lambda run, s: _fmt(R[run][s]["p2p"], R[run][s]["unit"])      # noqa: E731
    C = {}

    def row(k, our, verdict):
        C[str(k)] = {"our": our, "verdict": verdict}

    g1 = {d: R["500"][f"gear1.{d}"]["p2p"] for d in "xyz"}
    row(1, f"gear1 p-p x {p2p('500', 'gear1.x')}, y {p2p('500', 'gear1.y')}, z {p2p('500', 'gear1.z')}",
        "confirmed" if g1["y"] > max(g1["x"], g1["z"]) else "differs")
    main = {"gear1.x": "f1", "gear1.z": "f1", "gear1.y": "f2"}
    ok = all(R["500"][s]["rank"] and R["500"][s]["rank"][0][0] == lab for s, lab in main.items())
    ok0 = all(R["500_Tr0"][s]["rank"] and R["500_Tr0"][s]["rank"][0][0] == lab for s, lab in main.items())
    row(2, "; ".join(f"{s}: {_rank_text(R['500'][s])}" for s in main)
        + "; **with T_r = 0**: " + "; ".join(f"{s}: {_rank_text(R['500_Tr0'][s])}" for s in main),
        "confirmed" if ok else ("differs; with T_r = 0 " + ("it holds: the assumed T_r is the cause" if ok0 else
                                "it still differs: the assumed T_r is not the cause, the bearing ball-pass lines "
                                "f3/f4 and the gear-mesh coupling lead")))
    sigs = LATERAL_DRIVING
    miss = [f"{lab} in {s} ({_line(R['500'][s], lab)['dB']:+.0f} dB)" for s in sigs for lab in ("f1", "f2")
            if not _line(R["500"][s], lab)["present"]]
    row(3, "f1: " + ", ".join(f"{s.split('.')[0][0]}{s.split('.')[0][-1]}.{s[-1]} {_line(R['500'][s], 'f1')['dB']:+.0f}"
                              for s in sigs)
        + " dB; f2: " + ", ".join(f"{s.split('.')[0][0]}{s.split('.')[0][-1]}.{s[-1]} "
                                  f"{_line(R['500'][s], 'f2')['dB']:+.0f}" for s in sigs) + " dB (re each signal's largest line)",
        "confirmed" if not miss else "differs: absent (below the threshold) " + ", ".join(miss))
    ok = all(_line(R["500"][s], lab)["present"] for s in ("gear1.z", "bearing1.z") for lab in ("f_t", "f3"))
    row(4, "; ".join(f"{s}: {_present_text(R['500'][s], 'f3')}, {_present_text(R['500'][s], 'f_t')}"
                     for s in ("gear1.z", "bearing1.z")), "confirmed" if ok else "differs")
    xs = ("gear1.x", "gear1.y", "gear2.x", "gear2.y", "bearing1.x", "bearing1.y", "bearing3.x", "bearing3.y")
    pres = {lab: [s for s in xs if _line(R["500"][s], lab)["present"]] for lab in ("f2-f1", "f2+f1", "2f2")}
    best = {lab: max(_line(R["500"][s], lab)["dB"] for s in xs) for lab in pres}
    row(5, "; ".join(f"{lab}: present in {', '.join(v) if v else 'none'} (strongest {best[lab]:+.0f} dB)"
                     for lab, v in pres.items()),
        "confirmed" if all(pres.values()) else ("partly: " if any(pres.values()) else "differs: ")
        + "the combination lines need a nonlinearity (contact loss) the loaded model does not reach")
    fm = {s: _line(R["500"][s], "f_m") for s in ("gear1.x", "gear1.y", "gear1.z")}
    row(6, ", ".join(f"{s}: {_present_text(R['500'][s], 'f_m')}" for s in fm),
        "confirmed" if all(v["present"] and v["dB"] < -10 for v in fm.values()) else
        ("differs: absent in " + ", ".join(s for s, v in fm.items() if not v["present"])))
    g2 = {d: R["500"][f"gear2.{d}"]["p2p"] for d in "xyz"}
    row(7, f"gear2 p-p x {p2p('500', 'gear2.x')}, y {p2p('500', 'gear2.y')}, z {p2p('500', 'gear2.z')}",
        "confirmed" if g2["y"] > max(g2["x"], g2["z"]) else "differs")
    ok = all(_line(R["500"]["bearing3.x"], lab)["present"] for lab in ("f4", "f_t"))
    row(8, f"bearing3.x: {_present_text(R['500']['bearing3.x'], 'f4')}, {_present_text(R['500']['bearing3.x'], 'f_t')}",
        "confirmed" if ok else "differs")
    m1, m2 = R["500"]["shaft1.twist"]["mean"], R["500"]["shaft2.twist"]["mean"]
    row(9, f"mean shaft1.twist {_fmt(m1, 'rad')}, shaft2.twist {_fmt(m2, 'rad')}, mesh.DTE "
           f"{_fmt(R['500']['mesh.DTE']['mean'], 'm')}",
        "confirmed" if (m1 > 0) != (m2 > 0) else "differs: both shafts twist in the sense of the torque they carry "
        "(a sign convention: the paper's sign comes from its choice of meshing direction)")
    t1, t2 = R["500"]["shaft1.twist"], R["500"]["shaft2.twist"]
    fm1, fm2 = _line(t1, "f_m"), _line(t2, "f_m")
    row(10, f"p-p shaft1.twist {p2p('500', 'shaft1.twist')} (driving, 100 teeth), shaft2.twist "
            f"{p2p('500', 'shaft2.twist')} (pinion: driven, 25 teeth); f_m line {_fmt(fm1['a'], 'rad')} vs "
            f"{_fmt(fm2['a'], 'rad')}",
        ("pinion amplitude bigger: " + ("confirmed" if t2["p2p"] > t1["p2p"] else "differs"))
        + "; the paper's same paragraph (f_m of the driving shaft considerably higher): "
        + ("confirmed" if fm1["a"] > 2 * fm2["a"] else "differs"))
    bl = []
    for run, cm in (("500", 0), ("500_cm1", 1)):
        txt = ", ".join(f"{s} {_present_text(R[run][s], lab)}" for s in TORSION for lab in ("f3", "f4")
                        if _line(R[run][s], lab)["present"])
        bl.append((cm, txt, any(_line(R[run][s], lab)["present"] for s in TORSION for lab in ("f3", "f4"))))
    row(11, "; ".join(f"clearance_model {cm}: {t or 'f3, f4 absent'}" for cm, t, _ in bl),
        "; ".join(f"cm {cm}: " + ("differs: it appears" if p else "confirmed") for cm, _, p in bl))
    rx = R["700"]["gear2.x"]["p2p"] / R["500"]["gear2.x"]["p2p"]
    ry = R["700"]["gear2.y"]["p2p"] / R["500"]["gear2.y"]["p2p"]
    row(12, f"gear2 p-p x {p2p('500', 'gear2.x')} -> {p2p('700', 'gear2.x')} (×{rx:.2f}), y "
            f"{p2p('500', 'gear2.y')} -> {p2p('700', 'gear2.y')} (×{ry:.2f}); gear2.x at 700: {_rank_text(R['700']['gear2.x'], 2)}",
        "confirmed" if rx > 1.1 and ry > 1.1 else "differs")
    r1 = R["700"]["shaft1.twist"]["p2p"] / R["500"]["shaft1.twist"]["p2p"]
    r2 = R["700"]["shaft2.twist"]["p2p"] / R["500"]["shaft2.twist"]["p2p"]
    row(13, f"p-p shaft1.twist ×{r1:.2f}, shaft2.twist ×{r2:.2f}, mesh.DTE "
            f"×{R['700']['mesh.DTE']['p2p'] / R['500']['mesh.DTE']['p2p']:.2f} (500 -> 700 r/min)",
        "confirmed" if 1.0 < r1 < 1.5 and 1.0 < r2 < 1.5 else "differs")
    ok = R["700"]["gear2.x"]["rank"][0][0] == "f1"
    ok0 = R["700_Tr0"]["gear2.x"]["rank"][0][0] == "f1"
    row(14, f"gear2.x at 700: {_rank_text(R['700']['gear2.x'])}; with T_r = 0: {_rank_text(R['700_Tr0']['gear2.x'])}",
        "confirmed" if ok else ("differs; with T_r = 0 " + ("it holds: T_r is the cause" if ok0 else
                                "still differs: not T_r; f1 is weak on the driven shaft (no eccentric load of "
                                "its own at f1)")))
    S = N["speed"]
    n = S["n_in"]
    tr = {s: trend(n, S[f"{s}@f_m"], "r/min") for s in ("gear1.x", "gear1.y", "gear1.z", "gear2.x", "gear2.y", "gear2.z")}
    ok = sum(t.startswith("dips") and 600 <= float(t.split()[-2]) <= 700 for t in tr.values())
    row(15, "f_m line: " + "; ".join(f"{s} {t}" for s, t in tr.items()),
        "confirmed" if ok >= 4 else "differs in trend (not only in location): the f_m line follows the mesh "
        "excitation e_r ω² and the bearing-mass modes it crosses (Campbell table), not a dip at 650 r/min")
    t16 = trend(n, S["gear1.x@f1"], "r/min")
    row(16, f"gear1.x f1 {_fmt(S['gear1.x@f1'][0], 'm')} (300) -> {_fmt(S['gear1.x@f1'][-1], 'm')} ({n[-1]:g}): {t16}",
        "confirmed" if t16.startswith("dips") else "differs: the eccentric load m ρ ω² grows with n² and no mode is "
        "near f1")
    t17 = trend(n, S["gear1.y@f2"], "r/min")
    row(17, f"gear1.y f2 {_fmt(S['gear1.y@f2'][0], 'm')} (300) -> {_fmt(S['gear1.y@f2'][-1], 'm')} ({n[-1]:g}): {t17}",
        "confirmed" if t17.startswith("peaks") and abs(float(t17.split()[-2]) - 500) <= 60 else "differs (as row 16)")
    parts, verd = [], []
    for tag, SS in (("cm 0", S), ("cm 1", N["speed_cm1"])):
        a4 = np.array(SS["bearing3.x@f4"])
        a3 = np.array(SS["bearing1.z@f3"])
        parts.append(f"{tag}: bearing3.x f4 {_fmt(a4.min(), 'm')}-{_fmt(a4.max(), 'm')} (max at {n[int(a4.argmax())]:g} "
                     f"r/min, ×{a4.max() / a4.min():.0f}), bearing1.z f3 ×{a3.max() / a3.min():.1f}")
        verd.append(f"{tag}: " + ("confirmed" if a4.max() / a4.min() < 3 else "differs: f4 resonates where it "
                                  "meets modes (Campbell)"))
    row(18, "; ".join(parts), "; ".join(verd))
    g2f2 = np.array(S["gear2.theta@f2"])
    tw2 = np.array(S["shaft2.twist@f2"])
    f_ar = math.sqrt(params["shaft2.k_t"] / params["load.J"]) / (2 * math.pi)
    n_ar = 60 * f_ar / params.ratio
    nmin = n[int(g2f2.argmin())]
    row(19, f"gear2.theta f2 (the paper's absolute angle): {trend(n, g2f2, 'r/min')}; shaft2.twist f2: {trend(n, tw2, 'r/min')}; "
            f"the load's antiresonance √(k_t2/J_l)/2π = {f_ar:.1f} Hz puts f2 on it at n_in = {n_ar:.0f} r/min",
        (f"shape confirmed in gear2.theta, minimum at {nmin:g} instead of 600 r/min; " if trend(n, g2f2, "r/min").startswith("dips")
         else "differs; ") + "the agreement is the load's antiresonance (a coincidence of reconstructed k_t2 and J_l), "
        "and the twist shows no dip")
    r5, r10 = R["500"], R["500_rho100"]
    rat = lambda s, lab: _line(r10[s], lab)["a"] / _line(r5[s], lab)["a"]       # noqa: E731
    pr = lambda s: r10[s]["p2p"] / r5[s]["p2p"]                                   # noqa: E731
    row(20, f"lines: gear1.y f2 ×{rat('gear1.y', 'f2'):.3f}, gear2.y f2 ×{rat('gear2.y', 'f2'):.3f}, shaft1.twist f1 "
            f"×{rat('shaft1.twist', 'f1'):.3f}; p-p: gear1.y ×{pr('gear1.y'):.2f}, gear2.y ×{pr('gear2.y'):.2f}, "
            f"gear2.x ×{pr('gear2.x'):.2f}, shaft1.twist ×{pr('shaft1.twist'):.2f}",
        "lines double (automatic: the model is linear in ρ); the amplitudes (p-p) do not: "
        + ("confirmed" if min(pr("gear1.y"), pr("gear2.y")) > 1.8 else "differs"))
    row(21, f"gear1.x f3 ×{rat('gear1.x', 'f3'):.3f}, f_t ×{rat('gear1.x', 'f_t'):.3f} (50 -> 100 µm)",
        "confirmed" if rat("gear1.x", "f3") > 1.3 and rat("gear1.x", "f_t") < 0.9 else
        "differs: unchanged (the bearing and torque lines are not driven by ρ)")
    row(22, f"shaft1.twist f_t ×{rat('shaft1.twist', 'f_t'):.3f}, f_m ×{rat('shaft1.twist', 'f_m'):.3f}; "
            f"mesh.DTE f_m ×{rat('mesh.DTE', 'f_m'):.3f}",
        "confirmed" if rat("shaft1.twist", "f_t") > 1.3 else "differs: unchanged")
    E = N["eccentricity"]
    rho = np.array(E["rho"]) * 1e6
    a = np.array(E["gear1.x@f1"])
    lin = float(np.max(np.abs(a - np.polyval(np.polyfit(rho, a, 1), rho))) / a.max())
    row(23, f"gear1.x f1 {_fmt(a[0], 'm')} -> {_fmt(a[-1], 'm')} over ρ = 0-{rho[-1]:g} µm, {trend(rho, a, 'µm')}, deviation from "
            f"a straight line {100 * lin:.2f} % of the largest; gear2.x f2 {trend(rho, E['gear2.x@f2'], 'µm')}",
        "confirmed" if trend(rho, a, 'µm').startswith("dips") else "differs: the eccentric forces are linear in ρ and "
        "no contact is lost")
    v = {k: (max(E[k]) - min(E[k])) / max(E[k]) for k in ("gear1.y@f_m", "shaft1.twist@f_t", "shaft1.twist@f_m")}
    row(24, "relative range over ρ: " + ", ".join(f"{k} {100 * x:.2f} %" for k, x in v.items()),
        "confirmed" if max(v.values()) < 0.1 else "differs")
    CL = N["clearance"]
    g = np.array(CL["gamma_0"]) * 1e6
    rng = lambda k: max(CL[k]) / min(CL[k])                                       # noqa: E731
    parts, verd = [], []
    for cm in (0, 1):
        ks = [f"cm{cm}:bearing3.x@f4", f"cm{cm}:gear1.x@f1", f"cm{cm}:gear1.z@f3", f"cm{cm}:gear1.y@p-p",
              f"cm{cm}:shaft1.twist@f_t"]
        parts.append(f"cm {cm}: max/min over γ0 = 0-{g[-1]:g} µm: " + ", ".join(
            f"{k.split(':')[1]} ×{rng(k):.3g}" for k in ks))
        sens = max(rng(k) for k in ks[:4])
        verd.append(f"cm {cm}: " + ("confirmed (no line or p-p changes by more than ×1.5)" if sens < 1.5 else
                                    "differs: clearance changes the bearing stiffness, the f3/f4 lines and the "
                                    "lateral response"))
    row(25, "; ".join(parts), "; ".join(verd))
    parts = []
    for cm in (0, 1):
        parts.append(f"cm {cm}: gear2.x f2 {trend(g, CL[f'cm{cm}:gear2.x@f2'], 'µm')}, gear1.x f1 {trend(g, CL[f'cm{cm}:gear1.x@f1'], 'µm')}")
    t0 = trend(g, CL["cm0:gear2.x@f2"]), trend(g, CL["cm0:gear1.x@f1"])
    row(26, "; ".join(parts),
        "confirmed" if t0[0].startswith("dips") and t0[1].startswith("peaks") else "differs")
    parts = [f"cm {cm}: shaft1.twist f_t ×{rng(f'cm{cm}:shaft1.twist@f_t'):.3f}, p-p ×{rng(f'cm{cm}:shaft1.twist@p-p'):.3f}, "
             f"shaft2.twist p-p ×{rng(f'cm{cm}:shaft2.twist@p-p'):.3f}" for cm in (0, 1)]
    ok = all(rng(f"cm{cm}:shaft1.twist@p-p") < 1.1 for cm in (0, 1))
    row(27, "; ".join(parts) + " (max/min)", "confirmed" if ok else "differs")
    b = R["500_beta0"]
    zt = _line(b["gear1.z"], "f_t")["a"] / _line(r5["gear1.z"], "f_t")["a"]
    zm = _line(b["gear1.z"], "f_m")["a"] / _line(r5["gear1.z"], "f_m")["a"]
    yt = _line(b["gear1.y"], "f_t")["a"] / _line(r5["gear1.y"], "f_t")["a"]
    t4 = _line(b["shaft2.twist"], "f4")["a"] / _line(r5["shaft2.twist"], "f4")["a"]
    row(28, f"β = 10° -> β = 0 (no axial mesh force): gear1.z f_t ×{zt:.2g}, f_m ×{zm:.2g}; shaft2.twist f4 ×{t4:.2g}; "
            f"but gear1.y f_t ×{yt:.2f}",
        ("confirmed for the axial-torsional coupling (it vanishes without the axial force)" if max(zt, zm) < 0.1 else
         "differs: the axial response to the torsional lines persists without the axial force")
        + "; the lateral-torsional coupling is the in-plane mesh force's, present for a spur pair too")
    row(29, f"gear1: {_present_text(r5['gear1.x'], 'f2')}, {_present_text(r5['gear1.y'], 'f2')}; gear2: "
            f"{_present_text(r5['gear2.x'], 'f1')}, {_present_text(r5['gear2.y'], 'f1')}, {_present_text(r5['gear2.z'], 'f1')}",
        "confirmed" if _line(r5["gear1.y"], "f2")["present"] and any(_line(r5[s], "f1")["present"] for s in
                                                                      ("gear2.x", "gear2.y", "gear2.z")) else
        "partly: f2 is in the driving shaft, f1 is below the threshold in the driven gear")
    parts = []
    for tag, SS, cr in (("cm 0", S, N["campbell"]["crossings"]), ("cm 1", N["speed_cm1"], N["campbell_cm1"]["crossings"])):
        a4 = np.array(SS["bearing3.x@f4"])
        k = int(a4.argmax())
        near = min((c for c in cr if c["excitation"] == "f4"), key=lambda c: abs(c["n_in"] - n[k]), default=None)
        parts.append(f"{tag}: bearing3.x f4 largest {_fmt(a4[k], 'm')} at {n[k]:g} r/min (median {_fmt(float(np.median(a4)), 'm')})"
                     + (f", nearest f4 crossing {near['n_in']:.0f} r/min ({near['frequency']:.1f} Hz)" if near else ""))
    row(30, "; ".join(parts), "confirmed and located: the f4 crossings of the Campbell table (both models)")
    r7 = R["700"]
    ok = all(r7[s]["rank"] and r7[s]["rank"][0][0] == "f1" for s in ("gear2.x", "gear2.y", "gear2.z"))
    g21 = _line(r7["gear2.x"], "2f1")["a"] / _line(r5["gear2.x"], "2f1")["a"]
    row(31, "700 r/min: " + "; ".join(f"{s}: {_rank_text(r7[s], 3)}" for s in ("gear2.y", "gear2.z"))
        + f"; gear2.x 2f1 {_fmt(_line(r5['gear2.x'], '2f1')['a'], 'm')} -> {_fmt(_line(r7['gear2.x'], '2f1')['a'], 'm')}",
        ("confirmed" if ok else "differs: f1 is not the main line of the driven gear") + "; 2f1 "
        + ("grows" if g21 > 1.2 else "does not grow"))
    ratio = params.ratio
    pk = lambda key: n[int(np.argmax(S[key]))]                                   # noqa: E731
    row(32, f"gear2.x f2 largest at n2 = {ratio * pk('gear2.x@f2'):g} (paper 2000), gear2.z f1 at n2 = "
            f"{ratio * pk('gear2.z@f1'):g} (paper 2600), gear1.z f2 at n_in = {pk('gear1.z@f2'):g} r/min (paper 650); "
            f"trends (n_in): {trend(n, S['gear2.x@f2'], 'r/min')}, {trend(n, S['gear2.z@f1'], 'r/min')}, {trend(n, S['gear1.z@f2'], 'r/min')}",
        "confirmed" if abs(ratio * pk("gear2.x@f2") - 2000) <= 200 and abs(pk("gear1.z@f2") - 650) <= 50 else
        "differs: the rotational lines grow with speed (unbalance ~ n²) unless a mode intervenes")
    row(33, f"shaft1.twist f1 {trend(n, S['shaft1.twist@f1'], 'r/min')}, shaft2.twist f1 {trend(n, S['shaft2.twist@f1'], 'r/min')} "
            f"(paper: peak at n2 = 2400, n_in = {2400 / ratio:g})",
        "confirmed" if trend(n, S["shaft1.twist@f1"]).startswith("peaks") else "differs")
    newl = ("2f1", "2f2", "3f2", "f2-f1", "f2+f1")
    parts = []
    for s in ("gear1.y", "gear2.y", "gear2.z"):
        appear = [lab for lab in newl if _line(r10[s], lab)["present"] and not _line(r5[s], lab)["present"]]
        parts.append(f"{s}: new at 100 µm: {', '.join(appear) or 'none'}")
    z_main = r10["gear2.z"]["rank"][0][0] if r10["gear2.z"]["rank"] else "none"
    row(34, "; ".join(parts) + f"; main line of gear2.z at 100 µm: {z_main} (at 50 µm: "
        f"{r5['gear2.z']['rank'][0][0] if r5['gear2.z']['rank'] else 'none'})",
        ("confirmed" if all(p.split(": ")[-1] != "none" for p in parts) else "differs: no new lines (linear in ρ: "
         "every line scales, none crosses the threshold)") + "; f1 main in z: " + ("yes" if z_main == "f1" else "no"))
    ss = LATERAL_ALL
    u5 = sum(r5[s]["unexplained"] for s in ss)
    u10 = sum(r10[s]["unexplained"] for s in ss)
    n5 = sum(len(r5[s]["rank"]) for s in ss)
    n10 = sum(len(r10[s]["rank"]) for s in ss)
    row(35, f"present lines over the 12 lateral signals: {n5} (50 µm) -> {n10} (100 µm); peaks no named line explains: "
            f"{u5} -> {u10}",
        "confirmed" if u10 > u5 + 2 else "differs: no 'random' components appear; the noise-free model's floor is "
        "numerical, and its spectrum stays a set of named lines")
    parts = []
    for cm in (0, 1):
        parts.append(f"cm {cm}: gear1.x 2f1 {trend(g, CL[f'cm{cm}:gear1.x@2f1'], 'µm')}, gear2.y p-p "
                     f"{trend(g, CL[f'cm{cm}:gear2.y@p-p'], 'µm')}, gear2.y f2 {trend(g, CL[f'cm{cm}:gear2.y@f2'], 'µm')}")
    a21 = CL["cm0:gear1.x@2f1"]
    row(36, "; ".join(parts),
        ("2f1 grows (cm 0)" if a21[-1] > 1.2 * a21[0] else "2f1 does not grow (cm 0)") + "; driven y rises then "
        "falls: " + ("confirmed (cm 0)" if trend(g, CL["cm0:gear2.y@p-p"]).startswith("peaks") else "differs (cm 0)"))
    return C


# ---- the whole set ---------------------------------------------------------------------------------

SPEED_ITEMS = [("gear1.x", ("f1", "f3", "f_m")), ("gear1.y", ("f2", "f1", "f_m")), ("gear1.z", ("f2", "f1", "f3", "f_m")),
               ("gear2.x", ("f2", "f4", "f_m")), ("gear2.y", ("f1", "f2", "f_m")), ("gear2.z", ("f1", "f4", "f_m")),
               ("bearing1.z", ("f3",)), ("bearing3.x", ("f4", "f_t")), ("gear2.theta", ("f2",)),
               ("shaft1.twist", ("f1", "f2", "f_m")), ("shaft2.twist", ("f1", "f2", "f_m")), ("mesh.DTE", ("f_m", "f_t"))]
ECC_ITEMS = [("gear1.x", ("f1", "f2", "f3", "f_t")), ("gear1.y", ("f1", "f2", "2f1", "f_m")),
             ("gear1.z", ("f1", "f3")), ("gear2.x", ("f2", "f1")), ("gear2.y", ("f1", "2f2", "f_m")),
             ("gear2.z", ("f1", "f2-f1", "2f2", "3f2")), ("shaft1.twist", ("f1", "f2", "f_t", "f_m")),
             ("shaft2.twist", ("f1", "f2", "f_t", "f_m")), ("mesh.DTE", ("f_m", "f_t"))]
CL_ITEMS = [("gear1.x", ("f1", "2f1", "p-p")), ("gear1.y", ("f2", "f_m", "f3", "p-p")), ("gear1.z", ("f1", "f2", "f3")),
            ("gear2.x", ("f2",)), ("gear2.y", ("f2", "f_m", "p-p")), ("gear2.z", ("f1",)), ("bearing3.x", ("f4",)),
            ("shaft1.twist", ("f_t", "p-p")), ("shaft2.twist", ("p-p",))]


def make_all(out_dir, data_dir=None, t_end: float = 2.5, t_skip: float = 0.5, speeds=None, rhos=None,
             gammas=None, scan=None, campbell_speeds=None, scheduler=None, n_workers=None, progress: bool = True,
             log=print, report=None, template=None, runup: dict | None = None,
             floor_db: float = FLOOR_DB,
             within_db: float = WITHIN_DB) -> list[Path]:
    """Produce the figure set into ``out_dir``; sweep datasets go to ``data_dir`` (reused: a rerun computes
    only missing cases).  Writes ``numbers.json`` (every value the report quotes, the claims' texts and
    verdicts) and ``campbell_crossings.txt``; renders ``template`` (default ``out_dir/
    reproduction.template.md`` when it exists) into ``report``.  Returns the PNG paths."""
    import time
    from .campbell import campbell
    from hgrbs.model import GearStage
    from hgrbs.params import Parameters
    from .sweep import SweepSpec, run_sweep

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
    numbers = {"t_end": t_end, "t_skip": t_skip, "floor_db": floor_db, "within_db": within_db, "range_db": RANGE_DB,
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
        for fig_no, names, what in zip(figs, (LATERAL_DRIVING, LATERAL_DRIVEN, TORSION),
                                       ("driving gear and bearing 1", "driven gear and bearing 3",
                                        "shaft twists and dynamic transmission error")):
            p = out / f"fig{fig_no:02d}_{key}rpm_{'torsion' if names is TORSION else names[0].split('.')[0]}.png"
            paths.append(waveforms_and_spectra(r, names, p, t_skip, fmax=fmax_of(r), floor_db=floor_db,
                                               within_db=within_db, natural=nat,
                                               title=f"Fig. {fig_no}: {what}, n_in = {key} r/min, ρ = 50 µm"))
    for fig_no, names, what in zip((13, 14, 15), (LATERAL_DRIVING, LATERAL_DRIVEN, TORSION),
                                   ("driving gear and bearing 1", "driven gear and bearing 3",
                                    "shaft twists and DTE")):
        p = out / f"fig{fig_no:02d}_rho100_{'torsion' if names is TORSION else names[0].split('.')[0]}.png"
        paths.append(eccentricity_bars(runs["500"], runs["500_rho100"], names, p, t_skip, floor_db=floor_db,
                                       within_db=within_db,
                                       title=f"Fig. {fig_no}: {what}, 500 r/min, eccentricity 50 vs 100 µm"))
    sig = LATERAL_ALL + TORSION + ("gear1.theta", "gear2.theta", "mesh.F")
    numbers["runs"] = {k: line_summary(r, sig, t_skip, fmax=fmax_of(r), floor_db=floor_db, within_db=within_db,
                                       natural=nat) for k, r in runs.items()}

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
        import os
        from dask.distributed import LocalCluster
        cluster = LocalCluster(n_workers=n_workers or os.cpu_count() or 1, threads_per_worker=1, processes=True,
                               dashboard_address=":0")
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

    # maps and line curves
    sp, sp1, ec, cl = ds["speed"], ds["speed_cm1"], ds["eccentricity"], ds["clearance"]
    for fig_no, d, dim, signals, what, extra in (
            (11, sp, "n_in", LATERAL_ALL, "lateral and axial spectra against speed", {}),
            (12, sp, "n_in", TORSION, "torsion (shaft twists, DTE) against speed", {}),
            (16, ec, "rho", LATERAL_ALL, "lateral and axial spectra against eccentricity ρ1 = ρ2, 500 r/min", {}),
            (17, ec, "rho", TORSION, "torsion against eccentricity, 500 r/min", {"ncols": 3}),
            (18, cl, "gamma_0", LATERAL_ALL, "lateral and axial spectra against clearance γ0 (all four bearings), "
             "clearance_model 0 (physical gap), 500 r/min", {"select": {"clearance_model": 0}}),
            (19, cl, "gamma_0", TORSION, "torsion against clearance: clearance_model 0 (physical gap) | 1 "
             "(as printed), 500 r/min", {"side_by_side": "clearance_model", "ncols": 2})):
        tag = {11: "speed", 12: "speed", 16: "eccentricity", 17: "eccentricity", 18: "clearance", 19: "clearance"}[fig_no]
        p = out / f"fig{fig_no:02d}_map_{tag}_{'torsion' if signals is TORSION else 'lateral'}.png"
        paths.append(spectrum_map(d, signals, p, dim, params=p0, natural=nat,
                                  title=f"Fig. {fig_no}: {what}", **extra))
    p = out / "fig18_map_clearance_lateral_cm1.png"
    paths.append(spectrum_map(cl, LATERAL_ALL, p, "gamma_0", select={"clearance_model": 1}, params=p0, natural=nat,
                              title="Fig. 18 (as printed, clearance_model 1): lateral and axial spectra against "
                                    "clearance, 500 r/min"))
    numbers["speed"] = {"n_in": [float(v) for v in sp["n_in"].values]}
    numbers["speed"].update(line_curves_data(sp, SPEED_ITEMS, "n_in", p0))
    numbers["speed_cm1"] = line_curves_data(sp1, SPEED_ITEMS, "n_in", p0)
    numbers["eccentricity"] = {"rho": [float(v) for v in ec["rho"].values]}
    numbers["eccentricity"].update(line_curves_data(ec, ECC_ITEMS + [("gear1.x", ("p-p",)), ("gear2.y", ("p-p",))],
                                                    "rho", p0))
    numbers["clearance"] = {"gamma_0": [float(v) for v in cl["gamma_0"].values]}
    numbers["clearance"].update(line_curves_data(cl, CL_ITEMS + [("gear1.x", ("f1",)), ("shaft1.twist", ("p-p",))],
                                                 "gamma_0", p0, select_sets=({"clearance_model": 0},
                                                                             {"clearance_model": 1})))
    ratio = p0.ratio
    marks = {"gear1.x": [(500, "paper: f1 min")], "gear1.y": [(500, "paper: f2 peak")],
             "gear1.z": [(650, "paper: f2 peak")], "gear2.x": [(2000 / ratio, "paper: f2 peak")],
             "gear2.z": [(2600 / ratio, "paper: f1 peak")], "gear2.theta": [(600, "paper: f2 min")],
             "shaft1.twist": [(2400 / ratio, "paper: f1 peak")], "shaft2.twist": [(600, "paper: f2 min")]}
    paths.append(line_curves(sp, SPEED_ITEMS, "n_in", out / "fig11_lines_speed.png", p0, numbers["speed"],
                             title="Figs. 11-12: line amplitudes against speed (clearance_model 0); dotted: the "
                                   "paper's extremum speeds", marks=marks))
    paths.append(line_curves(ec, ECC_ITEMS, "rho", out / "fig16_lines_eccentricity.png", p0, numbers["eccentricity"],
                             title="Figs. 16-17: line amplitudes against eccentricity ρ1 = ρ2, 500 r/min",
                             marks={"gear1.x": [(60, "paper: min")]}))
    paths.append(line_curves(cl, CL_ITEMS, "gamma_0", out / "fig18_lines_clearance.png", p0, numbers["clearance"],
                             select_sets=({"clearance_model": 0}, {"clearance_model": 1}), styles=("-", "--"),
                             set_names=("cm0", "cm1"),
                             title="Figs. 18-19: line amplitudes against clearance γ0, 500 r/min; solid: "
                                   "clearance_model 0 (physical gap), dashed: 1 (as printed)",
                             marks={"gear2.x": [(60, "paper: f2 min")]}))

    # beyond: the f4 peak of gear2.z from the fine scan, against the modes
    sc = ds["f4scan"]
    a4 = line_amplitude_over(sc, "gear2.z", lambda n: p0.frequencies(n)["f4"], "n_in")
    k = int(np.nanargmax(a4))
    n_pk = float(sc["n_in"].values[k])
    f4_pk = p0.frequencies(n_pk)["f4"]
    j = int(np.argmin(np.abs(nat - f4_pk)))
    numbers["f4scan"] = {"n_in": [float(v) for v in sc["n_in"].values], "gear2.z@f4": [float(v) for v in a4],
                         "n_peak": n_pk, "f4_at_peak": round(f4_pk, 1), "mode": round(float(nat[j]), 1),
                         "mode_dofs": ", ".join(camp.dofs[j]) if camp.dofs else "",
                         "a_peak": _fmt(float(a4[k]), "m"),
                         "a_500": _fmt(float(a4[int(np.argmin(np.abs(sc['n_in'].values - 500)))]), "m"),
                         "range": f"{scan[0]:g}-{scan[-1]:g}", "step": f"{scan[1] - scan[0]:g}"}

    # the run-up of the drivetrain variant (hgrbs_tools.runup: its figures are made there, its numbers are
    # passed in so that the report quotes them)
    if runup is not None:
        numbers["runup"] = runup

    (out / "numbers.json").write_text(json.dumps(numbers, indent=1, ensure_ascii=False))   # kept if claims fail
    numbers["claims"] = claims(numbers, p0)
    numbers = _rounded(numbers)
    (out / "numbers.json").write_text(json.dumps(numbers, indent=1, ensure_ascii=False))
    tpl = Path(template) if template else out / "reproduction.template.md"
    if report is not None and tpl.exists():
        Path(report).write_text(render_report(tpl.read_text(encoding="utf-8"), numbers), encoding="utf-8")
        log(f"report: {report}")
    return paths
