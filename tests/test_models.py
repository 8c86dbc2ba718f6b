"""Every model folder (fmu_src/models/<Id>/): stable value references and the committed reference result.

- value references are append-only: every row of the model folder's ``value_references.csv`` keeps its number
  and causality in the slave's table and in the BUILT model description; new variables come after them;
- each BUILT FMU (built once per session) reproduces its committed ``reference.csv`` within
  ``hgrbs_tools.models.references.RTOL`` of each column's peak-to-peak: the gate that catches physics regressions
  (test_fmu_built compares with a library run in the same process, which a kernel regression would pass).
  A deliberate change of the response: ``python -m hgrbs_tools.models.references`` and a commit of the CSVs alone.
"""
from __future__ import annotations

import pytest

pytest.importorskip("fmpy", reason="fmpy is not installed: no FMU host to run the built FMUs")
pytest.importorskip("pythonfmu", reason="pythonfmu is not installed: the FMUs cannot be built")

from hgrbs_fmi import Var  # noqa: E402
from hgrbs_fmi import value_references as base  # noqa: E402
from hgrbs_tools.models import references  # noqa: E402
from hgrbs_tools.build.fmus import MODELS, load_variables, model_dir, model_script  # noqa: E402

IDS = list(MODELS)


@pytest.fixture(scope="module")
def built(built_packages):
    return {m: built_packages / f"{m}.fmu" for m in MODELS}


# ---- the folders -------------------------------------------------------------------------------------------
@pytest.mark.parametrize("model", IDS)
def test_model_folder_holds_script_readme_reference_and_committed_references(model):
    """One folder a model: the script, model.json (experiment, reference case), the committed value
    references, the README and the reference result; the build finds the folder."""
    d = model_dir(model)
    assert model_script(model).is_file() and (d / "model.json").is_file()
    assert (d / "value_references.csv").is_file()
    # (an FMU of the model loaded earlier in this process registers its own resources folder instead)
    assert base._read(d / "value_references.csv") == base.read_committed(model)
    readme = (d / "README.md").read_text(encoding="utf-8")
    assert model in readme and "numpy" in readme and "reference.csv" in readme
    assert references.reference_path(model).is_file()
    assert base.committed_path(model).is_file()
    assert model in references.CASES


# ---- value references ------------------------------------------------------------------------------------
@pytest.mark.parametrize("model", IDS)
def test_committed_value_references_are_kept_by_the_table(model):
    committed = base.read_committed(model)
    table = load_variables(model_script(model))
    assert committed, "no committed value references"
    assert len(table) >= len(committed)
    for r in committed:                        # value reference = index in the table (registration order)
        v = table[r["valueReference"]]
        assert (v.name, v.causality) == (r["name"], r["causality"]), r
    assert len({v.name for v in table}) == len(table)


@pytest.mark.parametrize("model", IDS)
def test_committed_value_references_are_kept_by_the_built_model_description(built, model):
    from fmpy import read_model_description
    md = read_model_description(str(built[model]))
    vr = {v.name: (v.valueReference, v.causality) for v in md.modelVariables}
    committed = base.read_committed(model)
    for r in committed:
        assert vr[r["name"]] == (r["valueReference"], r["causality"]), r["name"]
    names = {r["name"] for r in committed}
    new = [(n, ref) for n, (ref, _) in vr.items() if n not in names]
    assert all(ref >= len(committed) for _, ref in new), new          # new variables come after
    assert sorted(ref for ref, _ in vr.values()) == list(range(len(vr)))


def test_a_new_row_is_appended_whatever_its_place_in_the_table(tmp_path, monkeypatch):
    monkeypatch.setitem(base._FOLDERS, "Toy", tmp_path)
    rows = [Var("a", "input", start=0.0, unit="1"), Var("b", "output", unit="1"), Var("c", "output", unit="1")]
    base.write_committed("Toy", rows)
    grown = rows[:1] + [Var("new", "output", unit="1")] + rows[1:]      # e.g. a kernel output added mid-list
    ordered = base.committed_order("Toy", grown)
    assert [v.name for v in ordered] == ["a", "b", "c", "new"]
    base.write_committed("Toy", ordered)                              # committing appends it
    assert [r["name"] for r in base.read_committed("Toy")] == ["a", "b", "c", "new"]
    with pytest.raises(ValueError, match="append-only"):
        base.committed_order("Toy", rows)                             # a committed row cannot disappear
    with pytest.raises(ValueError, match="committed value reference"):
        base.write_committed("Toy", grown)                            # nor be renumbered


def test_gear_stage_kernel_slices_may_be_split(monkeypatch, tmp_path):
    """The kernel's inputs/outputs need not be one contiguous slice: gathered/scattered by index, the slave
    gives the same outputs with its table in another order."""
    import sys
    import numpy as np
    from hgrbs import OUTPUT_NAMES
    sys.path.insert(0, str(model_dir("HelicalGearStage")))
    try:
        import HelicalGearStage as gs
    finally:
        sys.path.remove(str(model_dir("HelicalGearStage")))
    from hgrbs_tools.build.fmus import SRC

    def run(table):
        monkeypatch.setattr(gs.HelicalGearStage, "_TABLE", table)
        s = gs.HelicalGearStage(instance_name="x", resources=str(SRC))
        s.setup_experiment(0.0)
        s.enter_initialization_mode()
        s.exit_initialization_mode()
        vrs = [s.vr(n) for n in OUTPUT_NAMES]
        out = [s.get_real(vrs)]
        for k in range(5):
            assert s.do_step(k * 1e-4, 1e-4), s.log_queue
            out.append(s.get_real(vrs))
        return s, np.array(out)

    table = list(gs.VARIABLES)
    s1, a = run(table)
    i = next(k for k, v in enumerate(table) if v.name == OUTPUT_NAMES[10])
    shuffled = table[:i] + table[-3:] + table[i:-3]                  # rows pushed into the middle of the outputs
    s2, b = run(shuffled)
    # the committed order holds the appended outputs (shaft1.T, shaft2.T, mesh.DTE) after the settings: split
    assert not isinstance(s1._out_ix, slice) and not isinstance(s2._out_ix, slice)
    assert s1._out_ix.tolist() != s2._out_ix.tolist()
    np.testing.assert_array_equal(a, b)


# ---- reference results ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("model", IDS)
def test_built_fmu_reproduces_its_committed_reference(built, model):
    cols, data = references.simulate(model, built[model])
    dev = references.compare(model, cols, data)
    worst = max(dev, key=dev.get)
    assert dev[worst] <= references.RTOL, (
        f"{model}: {worst} deviates {dev[worst]:.3g} of its peak-to-peak from fmu_src/models/{model}/"
        "reference.csv; if the change is intended: python -m hgrbs_tools.models.references, then commit the CSVs")


# ---- the shipped READMEs cannot go stale -------------------------------------------------------------------
@pytest.mark.parametrize("model_id", IDS)
def test_readme_states_what_the_code_has(model_id):
    """The generated part (every variable, the default experiment, the reference case) equals what the code
    gives, and every variable-like dotted name in the prose is a variable of the model."""
    from hgrbs_tools.models import readmes
    assert readmes.check(model_id) == []


def test_a_stale_readme_is_caught(tmp_path, monkeypatch):
    from hgrbs_tools.models import readmes
    p = tmp_path / "README.md"
    text = readmes.readme_path("HelicalGearStage").read_text()
    monkeypatch.setattr(readmes, "readme_path", lambda m: p)
    p.write_text(text.replace("| solver.ramp |", "| solver.ramp |").replace("0.2 |", "0.3 |", 1))
    assert any("differs from the code" in e for e in readmes.check("HelicalGearStage"))
    p.write_text(text.replace("## Limits", "## Limits\n\n- `solver.rampp` and `bearingJ.F_x/F_q`\n", 1))
    bad = readmes.check("HelicalGearStage")
    assert any("`solver.rampp`" in e for e in bad) and any("`bearingJ.F_x/F_q`" in e for e in bad), bad
    assert not any("differs" in e for e in bad)


# ---- the FMU's cache key: over what an FMU can load --------------------------------------------------------
_LOADED = """
import sys
from fmpy import simulate_fmu
simulate_fmu(sys.argv[1], stop_time=0.002, output_interval=1e-3)
print(sorted(m for m in sys.modules if m == "hgrbs" or m.startswith("hgrbs.")))
"""


@pytest.mark.parametrize("model", IDS)
def test_no_fmu_loads_what_its_cache_key_leaves_out(built, model):
    """The content key of the FMU's stable cache leaves out hgrbs_fmi.physics.NOT_LOADED_BY_FMUS (spectra and
    results): run in a fresh process, the FMU loads none of them, so an edit of one cannot change what it runs."""
    import subprocess
    import sys
    from hgrbs_fmi.physics import NOT_LOADED_BY_FMUS
    r = subprocess.run([sys.executable, "-c", _LOADED, str(built[model])], capture_output=True, text=True,
                       timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    loaded = eval(r.stdout.strip().splitlines()[-1])
    assert "hgrbs.kernel" in loaded, loaded                      # the run did load the physics
    left_out = {"hgrbs." + f[:-3].replace("/", ".") for f in NOT_LOADED_BY_FMUS}
    assert not left_out & set(loaded), (model, sorted(left_out & set(loaded)))
