"""Plot helpers shared by the tools (matplotlib, Agg, no display) and the plots of a
:class:`hgrbs.results.Result`: ``plot_waveforms(res, names, path)``, ``plot_spectra(res, names, path)``."""
from __future__ import annotations

from pathlib import Path

def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    plt.rcParams["axes.unicode_minus"] = False     # an ASCII minus survives the small fonts and the palette
    return plt


def save_png(fig, path, dpi: int = 80, colors: int = 128) -> Path:
    """Save and shrink: the PNG is re-encoded with an adaptive 128-colour palette (Pillow, which
    matplotlib already depends on), a 3-4x smaller file for line plots at no visible loss, so the committed
    figures stay under 300 kB."""
    from PIL import Image
    path = Path(path)
    fig.savefig(path, dpi=dpi)
    with Image.open(path) as im:
        q = im.convert("RGB").quantize(colors=colors, method=Image.Quantize.MEDIANCUT)
    q.save(path, optimize=True)
    return path


def display(unit: str):
    """Display scale and unit for SI signals (um, mrad, kN)."""
    return {"m": (1e6, "µm"), "rad": (1e3, "mrad"), "N": (1e-3, "kN")}.get(unit, (1.0, unit))


def coord_display(name: str, unit: str):
    if unit == "m":
        return 1e6, "µm"
    if unit == "rpm":
        return 1.0, "r/min"
    return 1.0, unit


# ---- plots of one Result ----------------------------------------------------------------------------
def plot_waveforms(res, names, path: str | Path, t_skip: float = 0.5, title: str = ""):
    w = res.window(t_skip)
    fig, axes = _stack(len(names))
    for ax, n in zip(axes, names):
        scale, unit = display(res.unit(n))
        ax.plot(w.t, w[n] * scale, lw=0.6)
        ax.set_ylabel(f"{n}\n[{unit}]", fontsize=8)
        ax.grid(alpha=0.3)
    return _save(fig, axes, "time [s]", title, path)


def plot_spectra(res, names, path: str | Path, t_skip: float = 0.5, fmax: float = 1000.0,
                 lines: dict[str, float] | None = None, title: str = ""):
    fig, axes = _stack(len(names))
    for ax, n in zip(axes, names):
        f, a = res.spectrum(n, t_skip)
        keep = (f > 0) & (f <= fmax)
        scale, unit = display(res.unit(n))
        ax.semilogy(f[keep], a[keep] * scale, lw=0.6)
        ax.set_ylabel(f"{n}\n[{unit}]", fontsize=8)
        ax.grid(alpha=0.3, which="both")
        for lab, fl in (lines or {}).items():
            if 0 < fl <= fmax:
                ax.axvline(fl, color="C3", lw=0.5, alpha=0.5)
                ax.text(fl, ax.get_ylim()[1], lab, fontsize=6, color="C3", rotation=90, va="top")
    return _save(fig, axes, "frequency [Hz]", title, path)


def _stack(n):
    """n axes stacked over a shared x axis (matplotlib without a display)."""
    fig, axes = _plt().subplots(n, 1, figsize=(9, 1.9 * n + 0.6), sharex=True, squeeze=False)
    return fig, list(axes[:, 0])


def _save(fig, axes, xlabel, title, path):
    import matplotlib.pyplot as plt
    axes[-1].set_xlabel(xlabel)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)


# ---- shared by the figure set -----------------------------------------------------------------------

def fine_display(unit: str):
    """Display scale and unit for vibration amplitudes (um, urad, kN): the lines of interest are 0.01-100."""
    return {"m": (1e6, "µm"), "rad": (1e6, "µrad"), "N": (1e-3, "kN")}.get(unit, (1.0, unit))


def spread(values, gap: float, lo: float = -float("inf"), hi: float = float("inf")):
    """Positions for labels wanted at ``values`` (1-D, any order) moved apart so that neighbours are at
    least ``gap`` apart, each as close to its wish as the others allow, kept in [lo, hi] where room allows
    (a 1-D least-displacement packing: clusters of overlapping labels are centred on their wishes)."""
    import numpy as np
    v = np.asarray(values, dtype=float)
    order = np.argsort(v)
    want = v[order]
    # clusters: each a run of labels packed at the gap, centred on the mean of its wishes
    clusters = [[w] for w in want]
    starts = [w for w in want]
    changed = True
    while changed:
        changed = False
        k = 0
        while k < len(clusters) - 1:
            end_k = starts[k] + gap * (len(clusters[k]) - 1)
            if end_k + gap > starts[k + 1] + 1e-12:
                merged = clusters[k] + clusters[k + 1]
                n = len(merged)
                centre = float(np.mean(merged))
                clusters[k] = merged
                starts[k] = centre - gap * (n - 1) / 2
                del clusters[k + 1], starts[k + 1]
                changed = True
            else:
                k += 1
    pos = np.concatenate([s + gap * np.arange(len(c)) for s, c in zip(starts, clusters)]) if clusters else want
    if pos.size:
        if pos[0] < lo:
            pos = pos + (lo - pos[0])
        if pos[-1] > hi:
            pos = pos - min(pos[-1] - hi, max(0.0, pos[0] - lo))
    out = np.empty_like(pos)
    out[order] = pos
    return out


# ---- the journal standard: one style, one symbol table, one save ---------------------------------------

WIDTH_CM = {"double": 17.0, "single": 8.5}     # a journal's two printed widths
FONT_PT = 8.0                                   # smallest text at the printed size
DPI = 300                                       # recorded in every PNG (pHYs), so its printed size is known
MANIFEST = "figures_manifest.json"              # per folder: name -> printed size, dpi, smallest font

# the paper's symbols for the code names (mathtext); the one table every figure reads
SYMBOLS = {
    **{f"gear{j}.{d}": f"${d}_{j}$" for j in (1, 2) for d in "xyz"},
    "gear1.theta": r"$\theta_1$", "gear2.theta": r"$\theta_2$", "input.theta": r"$\theta_d$",
    "load.theta": r"$\theta_l$",
    **{f"bearing{j}.{d}": f"${d}_{{b{j}}}$" for j in (1, 2, 3, 4) for d in "xyz"},
    **{f"bearing{j}.F_{d}": f"$F_{{{d}b{j}}}$" for j in (1, 2, 3, 4) for d in "xyz"},
    "shaft1.twist": r"$\theta_d-\theta_1$", "shaft2.twist": r"$\theta_2-\theta_l$",
    "mesh.DTE": r"$r_{b1}\theta_1-r_{b2}\theta_2$", "mesh.F": r"$F_m$", "mesh.delta": r"$\delta$",
    "n_in": r"$n_1$", "n_out": r"$n_2$", "rho": r"$\rho_1=\rho_2$", "gamma_0": r"$\gamma_0$",
    "T_in": r"$T_1$", "T_out": r"$T_l$",
}


def symbol(name: str) -> str:
    """The paper's symbol of a signal or swept parameter (its code name when the paper has none)."""
    return SYMBOLS.get(name, name)


def line_symbol(label: str) -> str:
    """A line label as the paper writes it: 'f2-f1' -> $f_2-f_1$, 'f_t' -> $f_t$, '|f_t-3f3|' -> $|f_t-3f_3|$."""
    import re
    if label.startswith(("peak", "fn=")) or label == "p-p":
        return label
    s = re.sub(r"f(\d)", r"f_\1", label)
    return "$" + s.replace("-", "-") + "$"


def apply_style():
    """rcParams of the journal standard (every text FONT_PT, thin lines), returns pyplot."""
    plt = _plt()
    plt.rcParams.update({
        "font.size": FONT_PT, "axes.labelsize": FONT_PT, "axes.titlesize": FONT_PT, "xtick.labelsize": FONT_PT,
        "ytick.labelsize": FONT_PT, "legend.fontsize": FONT_PT, "figure.titlesize": FONT_PT,
        "lines.linewidth": 0.8, "axes.linewidth": 0.6, "xtick.major.width": 0.6, "ytick.major.width": 0.6,
        "xtick.major.size": 2.5, "ytick.major.size": 2.5, "xtick.minor.size": 1.5, "ytick.minor.size": 1.5,
        "legend.frameon": False, "axes.formatter.useoffset": False, "mathtext.default": "regular",
        "savefig.dpi": DPI, "figure.dpi": 100,
    })
    return plt


def journal_figure(height_cm: float, width: str = "double", **subplots_kw):
    """``plt.subplots`` at a journal width (17 cm or 8.5 cm) and ``height_cm``."""
    plt = apply_style()
    w = WIDTH_CM[width]
    return plt.subplots(figsize=(w / 2.54, height_cm / 2.54), **subplots_kw)


def plain_ticks(ax, axis: str = "y"):
    """Plain tick labels (0.01, 1, 100: no 10^k, no 7.225x10^2) on a log or linear axis, no minor labels."""
    from matplotlib.ticker import FuncFormatter, NullFormatter
    import numpy as np

    def fmt(v, _pos=None):
        if v == 0:
            return "0"
        return np.format_float_positional(float(v), precision=3, fractional=False, trim="-")
    for a in ((ax.xaxis,) if axis == "x" else (ax.yaxis,) if axis == "y" else (ax.xaxis, ax.yaxis)):
        a.set_major_formatter(FuncFormatter(fmt))
        a.set_minor_formatter(NullFormatter())


def text_sizes(fig) -> list[float]:
    """Font sizes [pt] of every visible, non-empty text of a drawn figure (tick labels included)."""
    from matplotlib.text import Text
    out = []
    for t in fig.findobj(Text):
        if t.get_visible() and t.get_text().strip() and (t.axes is None or t.axes.get_visible()):
            out.append(float(t.get_fontsize()))
    return out


def save_figure(fig, path, colors: int = 256, pdf: bool = False) -> Path:
    """Save at ``DPI`` with the resolution recorded in the PNG, after checking the journal standard: the
    width is one of ``WIDTH_CM``, no text is below ``FONT_PT`` and ``style_findings`` finds nothing (a
    ValueError names the figure and the findings otherwise; with the environment variable
    ``HGRBS_STYLE_CHECK=report`` the findings are only recorded, to measure figures drawn elsewhere).
    The PNG is re-encoded with an adaptive palette (Pillow) to keep the committed files small; the figure's
    printed size, dpi and smallest font go to the folder's ``MANIFEST``.  ``pdf``: a vector copy beside it."""
    import json
    from PIL import Image
    path = Path(path)
    w_cm = fig.get_figwidth() * 2.54
    if not any(abs(w_cm - v) < 0.05 for v in WIDTH_CM.values()):
        raise ValueError(f"figure {path.name}: width {w_cm:.2f} cm; allowed: {sorted(WIDTH_CM.values())} cm")
    fig.savefig(path, dpi=DPI)             # draws: every tick label exists now
    sizes = text_sizes(fig)
    if sizes and min(sizes) < FONT_PT - 1e-6:
        raise ValueError(f"figure {path.name}: a text of {min(sizes):g} pt; allowed: >= {FONT_PT:g} pt at "
                         f"the printed size")
    import os
    findings = style_findings(fig)
    if findings and os.environ.get(STYLE_CHECK_ENV) != "report":
        path.unlink(missing_ok=True)
        raise ValueError(f"figure {path.name}: {len(findings)} style finding(s) (plotting.style_findings): "
                         + "; ".join(findings[:12]) + ("; ..." if len(findings) > 12 else ""))
    if pdf:
        fig.savefig(path.with_suffix(".pdf"))
    with Image.open(path) as im:
        q = im.convert("RGB").quantize(colors=colors, method=Image.Quantize.MEDIANCUT)
    q.save(path, optimize=True, dpi=(DPI, DPI))
    man = path.parent / MANIFEST
    data = json.loads(man.read_text()) if man.exists() else {}
    data[path.name] = {"width_cm": round(w_cm, 2), "height_cm": round(fig.get_figheight() * 2.54, 2), "dpi": DPI,
                       "min_font_pt": round(min(sizes), 2) if sizes else None, "texts": len(sizes),
                       "style_findings": findings}
    man.write_text(json.dumps(dict(sorted(data.items())), indent=1) + "\n")
    return path


# ---- the style, checked when drawn ---------------------------------------------------------------------

GREY_DL = 30.0          # two series whose colours differ by less luminance (0-255) need another line style/marker
STYLE_CHECK_ENV = "HGRBS_STYLE_CHECK"   # "report": findings go to the manifest only (to measure old figures)


def luminance(color) -> float:
    """Greyscale luminance (0-255, ITU-R 601) of a matplotlib colour: what a greyscale print shows."""
    from matplotlib.colors import to_rgb
    r, g, b = to_rgb(color)
    return 255.0 * (0.299 * r + 0.587 * g + 0.114 * b)


def _drawn_texts(fig, renderer):
    """(text, owner axes or None) of every text the figure draws: tick labels in view, axis labels, titles,
    texts and annotations (an annotation is skipped where matplotlib would not draw it), legend texts."""
    from matplotlib.text import Annotation
    out = []

    def add(t, ax):
        if t is None or not t.get_visible() or not t.get_text().strip():
            return
        if isinstance(t, Annotation) and not t._check_xy(renderer):
            return
        out.append((t, ax))
    for ax in fig.axes:
        if not ax.get_visible():
            continue
        axes3 = [ax.xaxis, ax.yaxis] + ([ax.zaxis] if hasattr(ax, "zaxis") else [])
        for a in axes3:
            if not a.get_visible():
                continue
            for t in _tick_labels(a):
                add(t, ax)
            add(a.label, ax)
            add(a.get_offset_text(), ax)
        for t in (ax.title, ax._left_title, ax._right_title):
            add(t, ax)
        for t in ax.texts:
            add(t, ax)
        leg = ax.get_legend()
        if leg is not None and leg.get_visible():
            for t in leg.get_texts():
                add(t, None)
    for t in fig.texts:
        add(t, None)
    for leg in fig.legends:
        for t in leg.get_texts():
            add(t, None)
    return out


def _tick_labels(a):
    """The tick labels an axis drew at its last draw.  A 3-D axis positions them while drawing, and
    ``get_ticklabels`` would move them back to 2-D places: its drawn ticks are read without touching them."""
    if a.__class__.__module__.startswith("mpl_toolkits"):
        lo, hi = sorted(a.get_view_interval())
        n = len(a.get_majorticklocs())
        return [t.label1 for t in a.majorTicks[:n] if lo <= t.get_loc() <= hi and t.label1.get_visible()]
    return [lab for t in a._update_ticks() for lab in (t.label1, t.label2) if lab.get_visible()]


def _extent(t, renderer):
    from matplotlib.text import Text
    from matplotlib.transforms import Bbox
    bb = Text.get_window_extent(t, renderer)     # the text itself (an annotation's arrow is not text)
    patch = t.get_bbox_patch()
    if patch is not None:
        bb = Bbox.union([bb, patch.get_window_extent(renderer)])
    return bb


def _style_key(line):
    """What tells a line from another in greyscale besides its colour: dash pattern and marker."""
    ls = line.get_linestyle()
    dash = tuple(round(float(v), 1) for v in (line._unscaled_dash_pattern[1] or ())) if ls not in ("None", "") else ()
    mk = line.get_marker()
    return ("none" if ls in ("None", "", " ") else dash or "solid", "none" if mk in (None, "None", "", " ") else str(mk))


def _series_color(line):
    """A line's colour as printed: its line's, or its markers' edge colour where it draws no line."""
    if line.get_linestyle() in ("None", "", " "):
        mec = line.get_markeredgecolor()
        return mec if str(mec) != "none" else line.get_markerfacecolor()
    return line.get_color()


def style_findings(fig) -> list[str]:
    """The journal style, checked on the drawn figure (matplotlib's renderer gives every text's extent):

    - no two texts overlap (a text's box, its background patch included);
    - no text leaves the figure, none is clipped by its axes (clip box), and a text anchored inside its axes
      stays inside it (a panel tag does not run into the next panel);
    - in every panel, two series (lines of 3 points or more, or bar series) whose colours differ have a
      different line style or marker (bars: hatch) unless their greyscale luminances differ by ``GREY_DL``;
    - every legend entry shows what its series shows (a line, or its marker) and, where a figure has a
      legend, every series' colour and style is in it or labelled on the plot by a text of its colour;
    - every panel shows tick labels on each of its axes that has ticks.
    Returns one sentence per finding (empty: the figure passes)."""
    import numpy as np
    from matplotlib.colors import to_rgb
    from matplotlib.lines import Line2D
    fig.canvas.draw()
    r = fig.canvas.get_renderer()
    out = []
    texts = _drawn_texts(fig, r)
    boxes = [_extent(t, r) for t, _ in texts]

    def name(t):
        s = t.get_text().replace("\n", " ")
        return repr(s if len(s) < 40 else s[:37] + "...")
    tol = 0.5
    fb = fig.bbox
    for (t, ax), bb in zip(texts, boxes):
        if bb.x0 < fb.x0 - tol or bb.y0 < fb.y0 - tol or bb.x1 > fb.x1 + tol or bb.y1 > fb.y1 + tol:
            out.append(f"text {name(t)} leaves the figure")
        cb = t.get_clip_box() if t.get_clip_on() else None
        if cb is not None and (bb.x0 < cb.x0 - tol or bb.x1 > cb.x1 + tol or bb.y0 < cb.y0 - tol or bb.y1 > cb.y1 + tol):
            out.append(f"text {name(t)} is clipped by its axes")
        if ax is not None and t in ax.texts and not hasattr(ax, "zaxis"):
            x, y = (t._get_xy(r, t.xyann, t.anncoords) if hasattr(t, "xyann")
                    else t.get_transform().transform(t.get_position()))
            ab = ax.bbox
            if ab.x0 <= x <= ab.x1 and ab.y0 <= y <= ab.y1 and (bb.x0 < ab.x0 - tol or bb.x1 > ab.x1 + tol
                                                                or bb.y0 < ab.y0 - tol or bb.y1 > ab.y1 + tol):
                out.append(f"text {name(t)} runs over its panel's frame")
    if boxes:
        B = np.array([[b.x0, b.y0, b.x1, b.y1] for b in boxes])
        w = np.minimum(B[:, None, 2], B[None, :, 2]) - np.maximum(B[:, None, 0], B[None, :, 0])
        h = np.minimum(B[:, None, 3], B[None, :, 3]) - np.maximum(B[:, None, 1], B[None, :, 1])
        ii, jj = np.nonzero(np.triu((w > tol) & (h > tol), 1))
        for i, j in zip(ii, jj):
            out.append(f"texts {name(texts[i][0])} and {name(texts[j][0])} overlap")
    legends = [ax.get_legend() for ax in fig.axes if ax.get_legend() is not None] + list(fig.legends)
    # every line a legend draws (an errorbar's entry is a collection holding one): its colours and styles
    handles = [h for leg in legends for h in leg.findobj(Line2D)]
    h_cols = {tuple(np.round(to_rgb(h.get_color()), 2)) for h in handles if isinstance(h, Line2D)}
    h_cols |= {tuple(np.round(to_rgb(h.get_markeredgecolor()), 2)) for h in handles if isinstance(h, Line2D)}
    h_keys = {_style_key(h) for h in handles if isinstance(h, Line2D)}
    h_dash, h_mark = {k[0] for k in h_keys}, {k[1] for k in h_keys} | {"none"}
    for leg in legends:
        lb = leg.get_window_extent(r)
        if lb.x0 < fb.x0 - tol or lb.y0 < fb.y0 - tol or lb.x1 > fb.x1 + tol or lb.y1 > fb.y1 + tol:
            out.append("a legend (its markers or lines) leaves the figure")
        for h, t in zip(leg.legend_handles, leg.get_texts()):
            if isinstance(h, Line2D):
                k = _style_key(h)
                if k == ("none", "none"):
                    out.append(f"legend entry {name(t)} shows neither a line nor a marker")
                src = [ln for ax in fig.axes for ln in ax.get_lines() if ln.get_label() == t.get_text()]
                if src and _style_key(src[0])[1] != "none" and k[1] == "none":
                    out.append(f"legend entry {name(t)} lacks its series' marker")
                if k[1] != "none" and (h.get_markersize() < 2 or (str(h.get_markerfacecolor()) == "none"
                                                                   and h.get_markeredgewidth() <= 0)):
                    out.append(f"legend entry {name(t)}: its marker does not show")
    for ax in fig.axes:
        if not ax.get_visible():
            continue
        series = [ln for ln in ax.get_lines() if ln.get_visible() and len(np.atleast_1d(ln.get_xdata())) >= 3]
        for i, a in enumerate(series):
            for b in series[i + 1:]:
                ca, cb_ = np.array(to_rgb(_series_color(a))), np.array(to_rgb(_series_color(b)))
                if np.abs(ca - cb_).max() > 0.02 and _style_key(a) == _style_key(b) \
                        and abs(luminance(ca) - luminance(cb_)) < GREY_DL:
                    out.append(f"panel {fig.axes.index(ax)}: two series differ by colour only (greyscale "
                               f"{luminance(ca):.0f} vs {luminance(cb_):.0f}, style {_style_key(a)})")
        # bar series (one container each: a colour, a hatch) are series too
        from matplotlib.container import BarContainer
        bars = [c for c in ax.containers if isinstance(c, BarContainer) and len(c.patches)]
        for i, a in enumerate(bars):
            for b in bars[i + 1:]:
                ca = np.array(to_rgb(a.patches[0].get_facecolor()))
                cb_ = np.array(to_rgb(b.patches[0].get_facecolor()))
                if np.abs(ca - cb_).max() > 0.02 and a.patches[0].get_hatch() == b.patches[0].get_hatch() \
                        and abs(luminance(ca) - luminance(cb_)) < GREY_DL:
                    out.append(f"panel {fig.axes.index(ax)}: two bar series differ by colour only (greyscale "
                               f"{luminance(ca):.0f} vs {luminance(cb_):.0f})")
        if legends:
            tcols = {tuple(np.round(to_rgb(t.get_color()), 2)) for t, owner in texts if owner is ax}
            for a in series:
                col = tuple(np.round(to_rgb(_series_color(a)), 2))
                if col in tcols:
                    continue
                if col not in h_cols or _style_key(a)[0] not in h_dash or _style_key(a)[1] not in h_mark:
                    out.append(f"panel {fig.axes.index(ax)}: a series ({_series_color(a)}, {_style_key(a)}) is not "
                               "in the legend")
        axs = [("x", ax.xaxis), ("y", ax.yaxis)] + ([("z", ax.zaxis)] if hasattr(ax, "zaxis") else [])
        for nm, a in axs:
            if not a.get_visible() or len(a.get_ticklocs()) == 0 or not a.get_major_ticks():
                continue
            lo, hi = sorted(a.get_view_interval())
            inview = [v for v in a.get_ticklocs() if lo - 1e-9 * abs(hi - lo) <= v <= hi + 1e-9 * abs(hi - lo)]
            if not inview:
                continue
            if not any(t.get_visible() and t.get_text().strip() for t in _tick_labels(a)):
                out.append(f"panel {fig.axes.index(ax)}: no {nm} tick labels")
    # one sentence per distinct finding (an overlap pair named once)
    return list(dict.fromkeys(out))
