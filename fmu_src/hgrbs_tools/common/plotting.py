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
    width is one of ``WIDTH_CM`` and no text is below ``FONT_PT`` (a ValueError names the figure otherwise).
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
    if pdf:
        fig.savefig(path.with_suffix(".pdf"))
    with Image.open(path) as im:
        q = im.convert("RGB").quantize(colors=colors, method=Image.Quantize.MEDIANCUT)
    q.save(path, optimize=True, dpi=(DPI, DPI))
    man = path.parent / MANIFEST
    data = json.loads(man.read_text()) if man.exists() else {}
    data[path.name] = {"width_cm": round(w_cm, 2), "height_cm": round(fig.get_figheight() * 2.54, 2), "dpi": DPI,
                       "min_font_pt": round(min(sizes), 2) if sizes else None, "texts": len(sizes)}
    man.write_text(json.dumps(dict(sorted(data.items())), indent=1) + "\n")
    return path
