"""The figure set and the study subcommands through the CLI (tiny runs)."""
import json
import shutil
import subprocess
import sys

import pytest
from PIL import Image

from hgrbs_tools.cli import main

pytest.importorskip("distributed", reason="dask.distributed is needed for the sweeps behind the figures")

FIGS = ["fig05_500rpm_gear1", "fig06_500rpm_gear2", "fig07_500rpm_torsion", "fig08_700rpm_gear1",
        "fig09_700rpm_gear2", "fig10_700rpm_torsion", "fig11_map_speed_lateral", "fig11_lines_speed",
        "fig12_map_speed_torsion", "fig13_rho100_gear1", "fig14_rho100_gear2", "fig15_rho100_torsion",
        "fig16_map_eccentricity_lateral", "fig17_map_eccentricity_torsion", "fig16_lines_eccentricity",
        "fig18_map_clearance_lateral", "fig18_map_clearance_lateral_cm1", "fig19_map_clearance_torsion",
        "fig18_lines_clearance", "campbell", "runup_order_map_mesh_F", "runup_order_map_bearing3_F_z",
        "runup_order_map_mesh_DTE", "runup_order_map_bearing3_x", "runup_order_map_gear2_z",
        # the paper's own form of Figs. 11, 12, 16-19: 3-D spectra, linear amplitude
        "fig11_3d_speed_lateral", "fig12_3d_speed_torsion", "fig16_3d_eccentricity_lateral",
        "fig17_3d_eccentricity_torsion", "fig18_3d_clearance_lateral", "fig19_3d_clearance_torsion"]
DOCS = __import__("pathlib").Path(__file__).resolve().parents[1] / "docs"


@pytest.fixture(scope="module")
def figure_set(tmp_path_factory):
    out = tmp_path_factory.mktemp("figs")
    shutil.copy(DOCS / "figures" / "reproduction.template.md", out / "reproduction.template.md")
    rc = main(["figures", str(out), "--t-end", "0.25", "--t-skip", "0.05", "--speeds", "400,500,600",
               "--rho", "5e-5,1e-4", "--gamma", "3e-5,6e-5", "--scan", "490,500", "--workers", "1",
               "--no-progress", "--runup-ramp", "1.0", "--report", str(out / "report.md")])
    assert rc == 0
    return out


def test_figures_are_produced(figure_set):
    for name in FIGS:
        p = figure_set / f"{name}.png"
        assert p.exists(), name
        assert 5_000 < p.stat().st_size < 800_000, name
        with Image.open(p) as im:
            assert im.format == "PNG" and im.size[0] >= 1000 and im.size[1] > 400, name
    # the standard, as the figure objects had it when they were drawn (save_figure refuses a smaller font)
    _check_journal_standard(figure_set, FIGS)
    numbers = json.loads((figure_set / "numbers.json").read_text())
    assert numbers["speed_sweep"]["cases"] == 3 and numbers["clearance_sweep"]["cases"] == 4
    assert {"500", "700", "500_rho100", "500_Tr0", "700_Tr0", "500_beta0", "500_cm1"} <= set(numbers["runs"])
    assert "f_m" in numbers["runs"]["500"]["shaft1.twist"]["lines"]
    assert set(numbers["claims"]) == {str(k) for k in range(1, 37)}
    assert all(c["our"] and c["verdict"] and c["signals"] and c["rule"] for c in numbers["claims"].values())
    report = (figure_set / "report.md").read_text()
    assert "{{" not in report and numbers["claims"]["2"]["verdict"] in report
    assert (figure_set / "campbell_crossings.txt").read_text().count("\n") > 3


@pytest.fixture(scope="module")
def tiny_sweeps(tmp_path_factory):
    """The two sweep files the waterfall reads, in miniature (the figure set's are made by the slow tier's
    whole set): a clearance grid with its model, and a speed sweep."""
    from hgrbs_tools.studies.sweep import SweepSpec, run_sweep
    d = tmp_path_factory.mktemp("sweeps")
    short = dict(t_end=0.25, t_skip=0.05, signals=("gear1.y", "gear2.theta"))
    run_sweep(SweepSpec({"clearance_model": [0, 1], "gamma_0": [3e-5, 6e-5]}, **short), d / "clearance.nc",
              n_workers=1, progress=False)
    run_sweep(SweepSpec({"n_in": [400.0, 500.0, 600.0]}, **short), d / "speed.nc", n_workers=1, progress=False)
    return d


def test_waterfall_subcommand(tiny_sweeps, tmp_path, capsys):
    data = tiny_sweeps / "clearance.nc"
    out = tmp_path / "w.png"
    assert main(["waterfall", str(data), "--signal", "gear1.y", "--dim", "gamma_0", "--side-by-side",
                 "clearance_model", "-o", str(out)]) == 0
    assert out.stat().st_size > 5_000
    out2 = tmp_path / "w2.png"
    assert main(["waterfall", str(tiny_sweeps / "speed.nc"), "--signal", "gear1.y", "--signal",
                 "gear2.theta", "--linear", "-o", str(out2)]) == 0
    assert out2.stat().st_size > 5_000
    # a two-dimensional dataset without a choice is refused, naming the argument
    assert main(["waterfall", str(data), "--signal", "gear1.y", "-o", str(tmp_path / "x.png")]) == 2
    assert "dim" in capsys.readouterr().err
    assert main(["waterfall", str(data), "--signal", "gear7.y", "--dim", "gamma_0", "--select",
                 "clearance_model=0", "-o", str(tmp_path / "x.png")]) == 2
    assert "gear7.y" in capsys.readouterr().err


def test_sweep_subcommand_rejects_bad_input(tmp_path, capsys):
    assert main(["sweep", str(tmp_path / "s.nc"), "-p", "gear9.m=1,2"]) == 2
    assert "gear9.m" in capsys.readouterr().err
    assert main(["sweep", str(tmp_path / "s.nc"), "-p", "n_in=1:2"]) == 2
    assert "1:2" in capsys.readouterr().err


def test_campbell_entry_point(tmp_path):
    exe = shutil.which("hgrbs") or str(__import__("pathlib").Path(sys.executable).with_name("hgrbs"))
    if not __import__("os").path.exists(exe):
        pytest.skip("the hgrbs console script is not installed (pip install -e .)")
    out = tmp_path / "c.png"
    r = subprocess.run([exe, "campbell", "--speeds", "300:900:100", "-o", str(out), "--no-progress"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert out.stat().st_size > 10_000
    assert "f4" in r.stdout and "n_in [r/min]" in r.stdout


def test_sweep_subcommand_on_an_existing_scheduler(tmp_path, capsys):
    """hgrbs sweep --scheduler ADDRESS: a grid of two names on a cluster started elsewhere."""
    from hgrbs_tools.studies.sweep import open_sweep
    from hgrbs_tools.common.cluster import local_cluster
    with local_cluster(1) as cluster:
        out = tmp_path / "g.nc"
        argv = ["sweep", str(out), "-p", "n_in=400:500:100", "-p", "rho=0,1e-4", "--t-end", "0.2",
                "--t-skip", "0.05", "--signals", "gear1.y,gear1.theta", "--set", "T_in=20000",
                "--scheduler", cluster.scheduler_address, "--no-progress"]
        assert main(argv) == 0
        ds = open_sweep(out)
        assert ds["status"].dims == ("n_in", "rho") and ds["status"].values.tolist() == [[1, 1], [1, 1]]
        assert list(ds["signal"].values) == ["gear1.y", "gear1.theta"]
        assert "T_in" in ds.attrs["base"]
        # eccentricity drives the f1 line of the torsion: zero without it
        f = ds["frequency"].values
        k = int(round(_f1(500.0) / (f[1] - f[0])))
        a0 = ds["spectrum"].sel(n_in=500.0, rho=0.0, signal="gear1.theta").values
        a1 = ds["spectrum"].sel(n_in=500.0, rho=1e-4, signal="gear1.theta").values
        assert a1[k - 1:k + 2].max() > 10 * a0[k - 1:k + 2].max()
        assert main(argv) == 0                       # rerun: nothing left to compute
        assert "0 computed" in capsys.readouterr().out


def _f1(n):
    from hgrbs import Parameters
    return Parameters().frequencies(n)["f1"]


def test_spread_moves_labels_apart_and_keeps_them_near():
    import numpy as np
    from hgrbs_tools.common.plotting import spread
    want = np.array([5.0, 1.0, 1.1, 1.2, 9.0])
    got = spread(want, 0.5)
    s = np.sort(got)
    assert np.all(np.diff(s) >= 0.5 - 1e-9)
    assert got[0] == 5.0 and got[4] == 9.0            # isolated labels stay put
    assert np.mean(got[1:4]) == pytest.approx(1.1)    # a cluster centres on its wishes
    assert list(np.argsort(got)) == list(np.argsort(want))


def test_committed_report_is_the_template_rendered_with_the_committed_numbers():
    """Every number the report quotes comes from numbers.json: docs/reproduction.md must be exactly
    docs/figures/reproduction.template.md rendered with docs/figures/numbers.json (regenerate both with
    `hgrbs figures docs/figures --report docs/reproduction.md`)."""
    from hgrbs_tools.studies.claims import render_report
    numbers = json.loads((DOCS / "figures" / "numbers.json").read_text(encoding="utf-8"))
    template = (DOCS / "figures" / "reproduction.template.md").read_text(encoding="utf-8")
    assert render_report(template, numbers) == (DOCS / "reproduction.md").read_text(encoding="utf-8")
    # the claims table quotes each row's numbers from numbers.json, one row per claim
    for k in range(1, 37):
        assert f"{{{{claims/{k}/our}}}}" in template and f"{{{{claims/{k}/verdict}}}}" in template
    with pytest.raises(KeyError, match="nope"):
        render_report("{{claims/nope}}", numbers)


def _check_journal_standard(folder, names):
    """Every figure's printed width (17 or 8.5 cm) and resolution (>= 300 dpi) read back from the PNG, and its
    smallest text (>= 8 pt at that size) from the manifest written when the figure objects were drawn."""
    from hgrbs_tools.common.plotting import MANIFEST
    man = json.loads((folder / MANIFEST).read_text())
    for name in names:
        with Image.open(folder / f"{name}.png") as im:
            dpi = im.info.get("dpi")
            assert dpi is not None, f"{name}: no resolution recorded in the PNG"
            assert min(dpi) >= 299.5, (name, dpi)
            w_cm, h_cm = im.size[0] / dpi[0] * 2.54, im.size[1] / dpi[1] * 2.54
        assert min(abs(w_cm - 17.0), abs(w_cm - 8.5)) < 0.1, (name, w_cm)
        m = man[f"{name}.png"]
        assert m["width_cm"] == pytest.approx(w_cm, abs=0.05) and m["height_cm"] == pytest.approx(h_cm, abs=0.05)
        assert m["min_font_pt"] >= 8.0 and m["texts"] > 10, (name, m)
        # the style checks ran when the figure was drawn, and found nothing
        assert m.get("style_findings") == [], (name, m.get("style_findings"))


def test_committed_figures_meet_the_journal_standard():
    _check_journal_standard(DOCS / "figures", FIGS)
    # no stale figure: every committed PNG is one of the set and is shown in the report
    report = (DOCS / "reproduction.md").read_text(encoding="utf-8")
    for p in (DOCS / "figures").glob("*.png"):
        assert p.stem in FIGS, f"{p.name} is not part of the figure set (stale?)"
        assert f"figures/{p.name}" in report, f"{p.name} is not shown in docs/reproduction.md"


def test_save_figure_refuses_a_small_font_or_a_free_width(tmp_path):
    from hgrbs_tools.common.plotting import journal_figure, save_figure
    fig, ax = journal_figure(6.0)
    ax.text(0.5, 0.5, "tiny", fontsize=6)
    with pytest.raises(ValueError, match="6 pt"):
        save_figure(fig, tmp_path / "a.png")
    fig, ax = journal_figure(6.0)
    fig.set_figwidth(5.0)
    with pytest.raises(ValueError, match="width"):
        save_figure(fig, tmp_path / "b.png")


def test_style_checks_catch_each_print_defect(tmp_path):
    """Each rule of ``plotting.style_findings`` on a figure that breaks it (the defects the review listed),
    and ``save_figure`` refuses such a figure."""
    from matplotlib.lines import Line2D
    from hgrbs_tools.common.plotting import journal_figure, save_figure, style_findings
    import numpy as np
    x = np.linspace(0, 1, 20)
    # overlapping labels (fig11's "|f_t − |f_t − 3f3|"), a label under a boxed tag (fig06's f4+f_t)
    fig, ax = journal_figure(6.0)
    ax.plot(x, x, color="k")
    ax.text(0.5, 0.5, "first label", transform=ax.transAxes)
    ax.text(0.52, 0.5, "second label", transform=ax.transAxes)
    assert any("overlap" in f for f in style_findings(fig))
    # a panel tag running into the next panel (fig18's titles), a text leaving the figure
    fig, (a1, a2) = journal_figure(6.0, ncols=2)
    a1.text(0.02, 0.9, "a very long panel tag that runs on and on", transform=a1.transAxes)
    fig.text(0.99, 0.5, "outside the figure")
    got = style_findings(fig)
    assert any("frame" in f for f in got) and any("leaves the figure" in f for f in got)
    # three series told apart by colour only (f2, f_m, f_t: the same grey) and a legend without a series' marker
    fig, ax = journal_figure(6.0)
    for c in ("#E69F00", "#56B4E9", "#CC79A7"):
        ax.plot(x, x + len(c), color=c)
    got = style_findings(fig)
    assert sum("colour only" in f for f in got) >= 2
    fig, ax = journal_figure(6.0)
    ax.plot(x, x, "o-", color="k", label="with marker")
    ax.legend(handles=[Line2D([], [], color="k", label="with marker")])
    assert any("marker" in f for f in style_findings(fig))
    # a dotted series missing from the legend (fig18_lines), a panel without tick labels (fig16_lines)
    fig, (a1, a2) = journal_figure(6.0, ncols=2)
    a1.plot(x, x, color="k", label="solid")
    a1.plot(x, 2 * x, color="0.5", ls=":")
    a1.legend()
    a2.plot(x, x, color="k")
    a2.tick_params(labelbottom=False)
    got = style_findings(fig)
    assert any("not in the legend" in f for f in got) and any("no x tick labels" in f for f in got)
    with pytest.raises(ValueError, match="style finding"):
        save_figure(fig, tmp_path / "bad.png")
    assert not (tmp_path / "bad.png").exists()
    # bar series in the default colours (the old life figure: three at luminance 91-101)
    fig, ax = journal_figure(6.0)
    for k, c in enumerate(("C0", "C2", "C3")):
        ax.bar(np.arange(3) + 0.25 * k, [1, 2, 3], 0.25, color=c)
    assert sum("bar series differ by colour only" in f for f in style_findings(fig)) >= 2
    # a figure that keeps the rules passes
    fig, ax = journal_figure(6.0)
    ax.plot(x, x, color="k", marker="o", label="a")
    ax.plot(x, 2 * x, color="0.5", marker="s", ls="--", label="b")
    ax.legend(loc="upper left")
    assert style_findings(fig) == []
