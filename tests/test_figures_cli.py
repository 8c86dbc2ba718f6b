"""The figure set and the study subcommands through the CLI (tiny runs)."""
import json
import shutil
import subprocess
import sys

import pytest
from PIL import Image

from hgrbs.cli import main

pytest.importorskip("distributed", reason="dask.distributed is needed for the sweeps behind the figures")

FIGS = ["fig05_500rpm_gear1", "fig06_500rpm_gear2", "fig07_500rpm_torsion", "fig08_700rpm_gear1",
        "fig09_700rpm_gear2", "fig10_700rpm_torsion", "fig11_waterfall_speed_lateral",
        "fig12_waterfall_speed_torsion", "fig13_rho100_gear1", "fig14_rho100_gear2", "fig15_rho100_torsion",
        "fig16_waterfall_eccentricity_lateral", "fig17_waterfall_eccentricity_torsion",
        "fig18_waterfall_clearance_lateral", "fig19_waterfall_clearance_torsion", "campbell"]


@pytest.fixture(scope="module")
def figure_set(tmp_path_factory):
    out = tmp_path_factory.mktemp("figs")
    rc = main(["figures", str(out), "--t-end", "0.25", "--t-skip", "0.05", "--speeds", "400,500",
               "--rho", "5e-5,1e-4", "--gamma", "3e-5,6e-5", "--workers", "1", "--no-progress"])
    assert rc == 0
    return out


def test_figures_are_produced(figure_set):
    for name in FIGS:
        p = figure_set / f"{name}.png"
        assert p.exists(), name
        assert 5_000 < p.stat().st_size < 300_000, name
        with Image.open(p) as im:
            assert im.format == "PNG" and im.size[0] > 500 and im.size[1] > 250
    numbers = json.loads((figure_set / "numbers.json").read_text())
    assert numbers["speed_sweep"]["cases"] == 2 and numbers["clearance_sweep"]["cases"] == 4
    assert set(numbers["runs"]) == {"500", "700", "500_rho100"}
    assert "f_m" in numbers["runs"]["500"]["gear1.theta"]["lines"]
    assert (figure_set / "campbell_crossings.txt").read_text().count("\n") > 3


def test_waterfall_subcommand(figure_set, tmp_path, capsys):
    data = figure_set / "data" / "clearance.nc"
    out = tmp_path / "w.png"
    assert main(["waterfall", str(data), "--signal", "gear1.y", "--dim", "gamma_0", "--side-by-side",
                 "clearance_model", "-o", str(out)]) == 0
    assert out.stat().st_size > 5_000
    out2 = tmp_path / "w2.png"
    assert main(["waterfall", str(figure_set / "data" / "speed.nc"), "--signal", "gear1.y", "--signal",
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
