"""Sweeps on dask.distributed: a small sweep on a LocalCluster gives a dataset with the right coordinates
and physics in it; a resumed sweep computes nothing twice; a failed case is reported and the rest go on."""
from pathlib import Path

import numpy as np
import pytest

from hgrbs import ParameterError, Parameters
from hgrbs_tools.common.values import parse_values
from hgrbs_tools.studies.sweep import SweepSpec, open_sweep, run_sweep

distributed = pytest.importorskip("distributed", reason="dask.distributed is needed for the sweeps")

SHORT = dict(t_end=0.25, t_skip=0.05, signals=("gear1.theta", "gear1.y", "mesh.F"))


@pytest.fixture(scope="module")
def client():
    from hgrbs_tools.common.cluster import local_cluster
    cluster = local_cluster(2)            # on the host's import path, as the tools' own clusters
    c = distributed.Client(cluster)
    yield c
    c.close()
    cluster.close()


def test_sweep_dataset_coordinates_and_resume(client, tmp_path):
    path = tmp_path / "speed.nc"
    speeds = [400.0, 450.0, 500.0]
    spec = SweepSpec({"n_in": speeds}, **SHORT)
    ds = run_sweep(spec, path, client=client, progress=False)
    assert ds.attrs["computed"] == 3 and ds.attrs["failed"] == 0
    ds = open_sweep(path)
    assert list(ds["n_in"].values) == speeds
    assert ds["n_in"].attrs["units"] == "rpm"
    assert list(ds["signal"].values) == list(SHORT["signals"])
    assert ds["spectrum"].dims == ("n_in", "signal", "frequency")
    assert ds["frequency"].attrs["units"] == "Hz" and ds["frequency"].values[-1] <= 1000.0
    assert np.all(ds["status"].values == 1)
    assert np.all(ds["p2p"].values > 0)
    # physics in the data: the torsion's strongest line above 600 Hz is the mesh line z1 n / 60
    f = ds["frequency"].values
    band = (f > 600) & (f < 1000)
    df = f[1] - f[0]
    for n in speeds:
        a = ds["spectrum"].sel(n_in=n, signal="gear1.theta").values
        f_peak = f[band][np.argmax(a[band])]
        assert abs(f_peak - Parameters().frequencies(n)["f_m"]) <= df
    # the mean line-of-action force balances the input torque: T_in / r_b1
    r_b1 = Parameters().base_radius(1)
    assert ds["mean"].sel(signal="mesh.F").values == pytest.approx(Parameters()["T_in"] / r_b1, rel=0.03)
    wall = ds["wall_time"].values.copy()

    # rerun: nothing computed, the stored cases untouched
    again = run_sweep(spec, path, client=client, progress=False)
    assert again.attrs["computed"] == 0 and again.attrs["skipped"] == 3
    assert np.array_equal(open_sweep(path)["wall_time"].values, wall)

    # a larger sweep into the same file computes only the new case
    spec2 = SweepSpec({"n_in": speeds + [550.0]}, **SHORT)
    more = run_sweep(spec2, path, client=client, progress=False)
    assert more.attrs["computed"] == 1 and more.attrs["skipped"] == 3
    ds2 = open_sweep(path)
    assert list(ds2["n_in"].values) == speeds + [550.0]
    assert np.array_equal(ds2["wall_time"].values[:3], wall)
    assert np.array_equal(ds2["spectrum"].values[:3], ds["spectrum"].values)

    # other settings for the same file are refused, naming the setting
    with pytest.raises(ParameterError, match="t_end"):
        run_sweep(SweepSpec({"n_in": speeds}, **{**SHORT, "t_end": 0.3}), path, client=client, progress=False)


def test_grid_with_alias_and_a_failed_case(client, tmp_path):
    """Two swept names make a grid; a case whose integration blows up is reported, the rest go on."""
    path = tmp_path / "grid.nc"
    # mesh.k 1e4 x stiffer puts the mesh mode far past the RK4 stability limit at a fixed h = 2e-5 s (the
    # automatic step, solver.h = 0, would shrink to it)
    spec = SweepSpec({"mesh.k": [4.29e9, 4.29e13], "gamma_0": [3e-5, 6e-5]}, h=2e-5, **SHORT)
    logged = []
    ds = run_sweep(spec, path, client=client, progress=False, log=logged.append)
    assert ds.attrs["computed"] == 2 and ds.attrs["failed"] == 2
    ds = open_sweep(path)
    assert ds["status"].dims == ("mesh.k", "gamma_0")
    assert ds["gamma_0"].attrs["units"] == "m" and "bearing4.gamma_0" in ds["gamma_0"].attrs["description"]
    assert list(ds["status"].sel({"mesh.k": 4.29e9}).values) == [1, 1]
    assert list(ds["status"].sel({"mesh.k": 4.29e13}).values) == [-1, -1]
    assert all("IntegrationError" in str(e) for e in ds["error"].sel({"mesh.k": 4.29e13}).values)
    assert sum(m.startswith("case mesh.k = 4.29e+13") and "failed" in m for m in logged) == 2
    # clearance acts (clearance_model 0): the two good cases differ
    a, b = ds["p2p"].sel({"mesh.k": 4.29e9}).values
    assert not np.allclose(a, b)
    # a rerun retries only the failed cases
    again = run_sweep(spec, path, client=client, progress=False, log=logged.append)
    assert again.attrs["skipped"] == 2 and again.attrs["failed"] == 2


def test_own_local_cluster(tmp_path):
    """Without a client, run_sweep starts (and closes) its own LocalCluster."""
    ds = run_sweep(SweepSpec({"rho": [0.0]}, **SHORT), tmp_path / "one.nc", n_workers=1, progress=False)
    assert ds.attrs["computed"] == 1 and float(ds["rho"][0]) == 0.0


def test_bad_sweeps_are_refused_naming_the_value():
    with pytest.raises(ParameterError, match="gear9.m"):
        SweepSpec({"gear9.m": [1.0]})
    with pytest.raises(ParameterError, match="n_in"):
        SweepSpec({"n_in": [500.0, -5.0]})
    with pytest.raises(ParameterError, match="rho_1"):
        SweepSpec({"rho": [2e-3]})
    with pytest.raises(ParameterError, match="t_end"):
        SweepSpec({"n_in": [500.0]}, t_end=0.5, t_skip=0.5)
    with pytest.raises(ParameterError, match="solver.h"):
        SweepSpec({"n_in": [500.0]}, h=-1e-5)
    with pytest.raises(ParameterError, match="signals"):
        SweepSpec({"n_in": [500.0]}, signals=("gear3.x",))


def test_parse_values():
    assert parse_values("300,500,700") == [300.0, 500.0, 700.0]
    assert parse_values("300:900:100") == [300.0, 400.0, 500.0, 600.0, 700.0, 800.0, 900.0]
    assert parse_values("0:1e-4:11j") == pytest.approx(list(np.linspace(0, 1e-4, 11)))
    for bad in ("1:2", "a,b", "5:1:1", "0:1:0"):
        with pytest.raises(ParameterError, match="values"):
            parse_values(bad)


def test_clearance_is_inert_as_printed_and_acts_as_a_gap(client, tmp_path):
    """The paper's finding 'clearance hardly matters' holds for clearance_model 1 (Eqs. 14-16 as printed)
    and not for the physical radial gap (clearance_model 0)."""
    spec = SweepSpec({"clearance_model": [0, 1], "gamma_0": [3e-5, 9e-5]}, t_end=0.6, t_skip=0.2,
                     signals=("gear1.y", "bearing1.y", "bearing3.x"))
    ds = run_sweep(spec, tmp_path / "cl.nc", client=client, progress=False)
    assert ds.attrs["computed"] == 4
    p2p = ds["p2p"]
    for s in ("gear1.y", "bearing1.y"):
        printed = p2p.sel(clearance_model=1, signal=s).values
        physical = p2p.sel(clearance_model=0, signal=s).values
        d_printed, d_physical = abs(printed[1] / printed[0] - 1), abs(physical[1] / physical[0] - 1)
        print(f"{s}: p-p change 30 -> 90 um, printed {d_printed:.2e}, physical gap {d_physical:.2e}")
        assert d_printed < 2e-3, s
        # a physical gap changes the response more than the printed reading does (after the ball-orbit mend
        # of bearings 3-4: gear1.y 28x, bearing1.y 3.2x; the mean deflection below is the sharper test)
        assert d_physical > 2.0 * d_printed, s
    # the mean bearing deflection moves with a physical gap (the shaft sinks into it), not as printed
    m = ds["mean"]
    assert np.ptp(m.sel(clearance_model=1, signal="bearing3.x").values) < 1e-7
    assert np.ptp(m.sel(clearance_model=0, signal="bearing3.x").values) > 1e-6


def test_eccentricity_lines_scale_with_rho(client, tmp_path):
    """From 50 to 100 um the eccentricity-driven f1 line doubles; the torque line f_t does not move."""
    from hgrbs.analysis import hann_line
    spec = SweepSpec({"rho": [5e-5, 1e-4]}, t_end=1.0, t_skip=0.5, signals=("gear1.theta", "gear1.y"))
    ds = run_sweep(spec, tmp_path / "ecc.nc", client=client, progress=False)
    f = ds["frequency"].values
    fr = Parameters().frequencies(500.0)
    amp = {(r, lab): hann_line(f, ds["spectrum"].sel(rho=r, signal="gear1.theta").values.astype(float), fr[lab])[0]
           for r in (5e-5, 1e-4) for lab in ("f1", "f_t")}
    assert amp[(1e-4, "f1")] / amp[(5e-5, "f1")] == pytest.approx(2.0, rel=0.03)
    assert amp[(1e-4, "f_t")] / amp[(5e-5, "f_t")] == pytest.approx(1.0, rel=0.01)


def test_default_frequency_range_follows_the_highest_mesh_frequency():
    """A fixed 1000 Hz cut f_m off above 600 r/min: the default keeps the highest speed's f_m (+10 %)."""
    spec = SweepSpec({"n_in": [300.0, 900.0]}, t_end=0.25, t_skip=0.05)
    f_m = Parameters().frequencies(900.0)["f_m"]
    assert spec.fmax >= 1.1 * f_m and spec.frequencies()[-1] >= f_m
    assert SweepSpec({"n_in": [300.0, 900.0]}, t_end=0.25, t_skip=0.05, fmax=800.0).fmax == 800.0


def test_cases_hold_the_interval_statistics_of_the_window(client, tmp_path):
    """Each case stores the interval statistics of (t_skip, t_end] at every internal step: the largest mesh
    force is at least the largest recorded sample, and the rms lies between the mean and the maximum."""
    from hgrbs_tools.studies.sweep import STAT_NAMES
    spec = SweepSpec({"n_in": [500.0]}, t_end=0.25, t_skip=0.05, signals=("mesh.F", "bearing1.F_y"))
    ds = run_sweep(spec, tmp_path / "st.nc", client=client, progress=False)
    st = ds["statistics"].sel(n_in=500.0)
    assert list(ds["statistic"].values) == list(STAT_NAMES)
    f_max, f_min, f_rms = (float(st.sel(statistic=n)) for n in ("mesh.F_max", "mesh.F_min", "mesh.F_rms"))
    mean = float(ds["mean"].sel(n_in=500.0, signal="mesh.F"))
    p2p = float(ds["p2p"].sel(n_in=500.0, signal="mesh.F"))
    assert f_max - f_min >= p2p * (1 - 1e-9)            # the internal steps see at least the samples' range
    assert f_min < mean < f_rms < f_max
    assert float(st.sel(statistic="bearing1.n_loaded")) >= 1


def test_workers_start_on_the_hosts_import_path(tmp_path):
    """pythonfmu leaves each loaded FMU's resources folder first on sys.path; workers spawned then would import
    the physics from the FMU's copy (cold JIT cache).  The tools' clusters start them without those folders,
    and the process's own path is given back."""
    import sys
    from hgrbs_tools.common.cluster import host_import_path
    res = tmp_path / "resources"
    res.mkdir()
    (res / "slavemodule.txt").write_text("HelicalGearStage")
    sys.path.insert(0, str(res))
    try:
        before = list(sys.path)
        with host_import_path():
            assert str(res) not in sys.path
            assert not any((Path(p or ".") / "slavemodule.txt").is_file() for p in sys.path)
            assert [p for p in before if p not in sys.path and p != str(res)] == \
                [p for p in before if (Path(p or ".") / "slavemodule.txt").is_file() and p != str(res)]
        assert sys.path == before
    finally:
        sys.path.remove(str(res))
