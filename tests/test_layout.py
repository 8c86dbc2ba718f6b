"""The house: what each package holds and imports, what an FMU carries, what its JIT cache key hashes.

- ``hgrbs`` (physics) imports none of the FMI, host, plotting or study libraries, not even inside a
  function, and ``import hgrbs`` in a fresh interpreter loads none of them;
- ``hgrbs_fmi`` (the glue inside FMUs) imports no host, plotting or study library and never ``hgrbs_tools``;
- no import cycle anywhere in ``fmu_src`` (module level and function level alike);
- the tools stand in rooms by capability (``ROOMS``, lowest first), each room's docstring lists its modules,
  and a room imports only the rooms below it;
- a built FMU carries the physics package, the glue and its own slave script, nothing of the tools;
- the FMU's cache key hashes what an FMU can load of the physics package only, so an edit of a study, the CLI
  or the spectra (``hgrbs.analysis``, loaded by no FMU) keeps it.
"""
from __future__ import annotations

import ast
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "fmu_src"
HOST_LIBS = ("pythonfmu", "fmpy", "matplotlib", "dask", "distributed", "xarray", "libcosimpy", "tqdm", "PIL")
PACKAGES = ("hgrbs", "hgrbs_fmi", "hgrbs_tools")


def _modules():
    """{dotted module name: path} of the three packages and the model scripts."""
    out = {}
    for pkg in PACKAGES:
        for f in sorted((SRC / pkg).rglob("*.py")):
            parts = f.relative_to(SRC).with_suffix("").parts
            name = ".".join(parts[:-1]) if parts[-1] == "__init__" else ".".join(parts)
            out[name] = f
    for f in sorted((SRC / "models").glob("*/*.py")):
        out[f.stem] = f
    return out


MODULES = _modules()


def _imports(name: str, path: Path) -> set[str]:
    """Every module ``name`` imports, at any depth (function bodies included), as absolute dotted names."""
    is_pkg = path.name == "__init__.py"
    package = name if is_pkg else name.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[:len(base) - (node.level - 1)]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module
            subs = [f"{mod}.{a.name}" for a in node.names if f"{mod}.{a.name}" in MODULES]
            found.update(subs)                    # "from pkg import submodule" imports the submodule;
            if len(subs) < len(node.names):       # the package's own names need its __init__
                found.add(mod)
    return found


def _top(mod: str) -> str:
    return mod.split(".")[0]


@pytest.mark.parametrize("name", [m for m in MODULES if _top(m) == "hgrbs"])
def test_physics_imports_no_host_or_study_library(name):
    # rosco: the controller (a compiled library with Fortran state) is wrapped by the slave glue, never the physics
    bad = sorted(m for m in _imports(name, MODULES[name])
                 if _top(m) in HOST_LIBS + ("hgrbs_fmi", "hgrbs_tools", "rosco"))
    assert not bad, f"{name} imports {bad}: the physics package holds physics only"


@pytest.mark.parametrize("name", [m for m in MODULES if _top(m) == "hgrbs_fmi" or "." not in m and m not in PACKAGES])
def test_slave_glue_imports_no_tool(name):
    allowed_fmi = ("pythonfmu",)
    bad = sorted(m for m in _imports(name, MODULES[name])
                 if _top(m) in tuple(h for h in HOST_LIBS if h not in allowed_fmi) + ("hgrbs_tools",))
    assert not bad, f"{name} imports {bad}: the glue inside an FMU must not need the tools"


def test_no_import_cycle_in_fmu_src():
    graph = {n: {m for m in _imports(n, p) if m in MODULES and m != n} for n, p in MODULES.items()}
    index, low, on, stack, cycles, counter = {}, {}, set(), [], [], [0]

    def strong(v):                       # Tarjan's strongly connected components
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in index:
                strong(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                cycles.append(sorted(comp))

    for v in graph:
        if v not in index:
            strong(v)
    assert not cycles, f"import cycles: {cycles}"


# What the physics package may import from outside the standard library, as README states it; pyconturb (the
# IEC turbulence, and pandas, the format of its grid) only in the turbine's wind, whose FMU declares pyconturb in
# its requirements.txt (model.json; pandas is pyconturb's own dependency), and lxml
# only in the SSV reader (no FMU loads it).
PHYSICS_DEPENDENCIES = {"numpy", "scipy", "numba"}
PHYSICS_ONLY_IN = {"pyconturb": ("hgrbs.turbine.wind",), "pandas": ("hgrbs.turbine.wind",), "lxml": ("hgrbs.ssv",)}


def test_the_physics_package_imports_what_readme_says_and_nothing_else():
    std = set(sys.stdlib_module_names)
    found = {}
    for name, path in MODULES.items():
        if _top(name) != "hgrbs":
            continue
        for m in _imports(name, path):
            top = _top(m)
            if top not in std and top != "hgrbs":
                found.setdefault(top, set()).add(name)
    extra = {t: sorted(ms) for t, ms in found.items() if t not in PHYSICS_DEPENDENCIES
             and not set(ms) <= set(PHYSICS_ONLY_IN.get(t, ()))}
    assert not extra, f"the physics package imports {extra}, which README does not say"
    readme = (SRC.parent / "README.md").read_text()
    row = next(line for line in readme.splitlines() if line.startswith("| physics | `fmu_src/hgrbs/` |"))
    for lib in (*PHYSICS_DEPENDENCIES, *PHYSICS_ONLY_IN):
        assert lib in row, f"README's physics row does not name {lib}"
    for lib, where in PHYSICS_ONLY_IN.items():
        assert found.get(lib, set()) <= set(where)
        assert f"`{where[0].split('.', 1)[1].replace('.', '/')}.py`" in row


def test_the_stage_core_knows_no_turbine():
    """The gear stage's modules import nothing of the turbine's room; the one integrator of every model is the
    one exception, for the rotor's compiled right-hand side alone (numba caches no integrator that takes the
    model as a compiled-function argument: turbine/rotor_model.py)."""
    stage = [m for m in MODULES if _top(m) == "hgrbs" and not m.startswith("hgrbs.turbine") and m != "hgrbs"]
    for name in stage:
        turbine = sorted(m for m in _imports(name, MODULES[name]) if m.startswith("hgrbs.turbine"))
        allowed = ["hgrbs.turbine.rotor_model"] if name == "hgrbs.integrators" else []
        assert turbine == allowed, f"{name} imports {turbine} of the turbine"


# The tools' rooms, lowest first: a room imports only rooms below it (and itself), never one above or beside.
ROOMS = ("common", "build", "hosts", "models", "turbine", "systems", "loads", "studies", "cli")


def _room(mod: str) -> str | None:
    parts = mod.split(".")
    return parts[1] if parts[0] == "hgrbs_tools" and len(parts) > 1 else None


def test_tools_stand_in_rooms_listed_by_their_docstrings():
    """Every tool module lives in a room (no flat drawer), each room a package whose docstring names each of its
    modules, and the tools' own docstring names each room."""
    tools = SRC / "hgrbs_tools"
    loose = sorted(f.name for f in tools.glob("*.py") if f.name != "__init__.py")
    assert not loose, f"modules outside a room: {loose}"
    rooms = sorted(d.name for d in tools.iterdir() if d.is_dir() and (d / "__init__.py").exists())
    assert sorted(ROOMS) == rooms, rooms
    top = ast.get_docstring(ast.parse((tools / "__init__.py").read_text()))
    for room in ROOMS:
        assert f"``{room}``" in top, f"hgrbs_tools' docstring does not name the room {room}"
        doc = ast.get_docstring(ast.parse((tools / room / "__init__.py").read_text())) or ""
        members = sorted({f.stem for f in (tools / room).glob("*.py") if f.stem != "__init__"}
                         | {d.name for d in (tools / room).iterdir() if (d / "__init__.py").exists()})
        missing = [m for m in members if f"``{m}``" not in doc]
        assert not missing, f"hgrbs_tools.{room}'s docstring does not list {missing}"


@pytest.mark.parametrize("name", [m for m in MODULES if _room(m)])
def test_a_room_imports_only_the_rooms_below_it(name):
    own = _room(name)
    assert own in ROOMS, f"{name} is in no room"
    bad = sorted(m for m in _imports(name, MODULES[name])
                 if _room(m) and _room(m) != own and ROOMS.index(_room(m)) > ROOMS.index(own))
    side = sorted(m for m in _imports(name, MODULES[name])
                  if _room(m) and _room(m) != own and ROOMS.index(_room(m)) == ROOMS.index(own))
    assert not bad and not side, f"{name} (room {own}) imports {bad + side}, at or above its own floor"


def test_import_hgrbs_in_a_fresh_interpreter_loads_no_host_library():
    mods = [m for m in MODULES if _top(m) == "hgrbs"]
    code = ("import importlib, sys\n"
            f"for m in {mods!r}: importlib.import_module(m)\n"
            f"print(sorted(k for k in sys.modules if k.split('.')[0] in {HOST_LIBS!r}))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=SRC,
                       env={"PYTHONPATH": str(SRC), "PATH": "/usr/bin:/bin", "HOME": str(Path.home())})
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "[]", f"importing the physics package loaded {r.stdout.strip()}"


@pytest.fixture(scope="module")
def built(built_packages):
    from hgrbs_tools.build.fmus import MODELS
    return {m: built_packages / f"{m}.fmu" for m in MODELS}


def test_fmus_carry_only_physics_glue_and_their_own_script(built):
    from hgrbs_tools.build.fmus import MODEL_RESOURCES, SHIPPED
    shipped = {p.name for p in SHIPPED}
    for model_id, fmu in built.items():
        # a model's own data, declared in the build (the controller's DISCON.IN and rotor table), and only that
        extra = {p.name for p in MODEL_RESOURCES.get(model_id, ())}
        with zipfile.ZipFile(fmu) as z:
            names = z.namelist()
        res = [n[len("resources/"):] for n in names if n.startswith("resources/") and not n.endswith("/")]
        top = {r.split("/")[0] for r in res}
        # pythonfmu embeds its own runtime package; requirements.txt and slavemodule.txt are its too; the
        # model's own committed value references ship beside its script
        assert top == shipped | extra | {f"{model_id}.py", "value_references.csv", "pythonfmu", "requirements.txt",
                                         "slavemodule.txt"}, (model_id, top)
        with zipfile.ZipFile(fmu) as z:
            assert z.read("resources/value_references.csv") == (
                SRC / "models" / model_id / "value_references.csv").read_bytes()
        for folder in MODEL_RESOURCES.get(model_id, ()):
            have = {r for r in res if r.startswith(folder.name + "/")}
            want = {f"{folder.name}/{f.relative_to(folder).as_posix()}" for f in folder.rglob("*") if f.is_file()}
            assert have == want, (model_id, folder, sorted(have ^ want))
        docs = {n[len("documentation/"):] for n in names if n.startswith("documentation/") and not n.endswith("/")}
        assert docs == {"README.md", "model.md", "hosts.md"}, (model_id, docs)   # the model's readme, the docs
        with zipfile.ZipFile(fmu) as z:
            assert z.read("documentation/README.md") == (SRC / "models" / model_id / "README.md").read_bytes()
        for pkg in shipped:
            have = {r for r in res if r.startswith(pkg + "/")}
            want = {f"{pkg}/{f.relative_to(SRC / pkg).as_posix()}" for f in (SRC / pkg).rglob("*")
                    if f.is_file() and "__pycache__" not in f.parts}
            assert have == want, (model_id, pkg, sorted(have ^ want))


def test_cache_key_hashes_the_physics_only(tmp_path):
    """The stable cache folder of an FMU is keyed by the content of its packaged hgrbs: a copy of fmu_src
    with a figure, CLI, sweep or builder module edited keeps the key; an edit of the kernel changes it."""
    import shutil
    from hgrbs_fmi.physics import content_key
    copy = tmp_path / "fmu_src"
    shutil.copytree(SRC, copy, ignore=shutil.ignore_patterns("__pycache__"))
    key = content_key(copy / "hgrbs")
    assert key == content_key(SRC / "hgrbs")
    for f in ("hgrbs_tools/studies/figures.py", "hgrbs_tools/cli/__init__.py", "hgrbs_tools/studies/sweep.py", "hgrbs_tools/build/fmus.py",
              "hgrbs/analysis.py", "hgrbs/results.py"):        # the spectra and results no FMU loads: key kept
        (copy / f).write_text((copy / f).read_text() + "\n# edited\n")
        assert content_key(copy / "hgrbs") == key, f
    (copy / "hgrbs/kernel.py").write_text((copy / "hgrbs/kernel.py").read_text() + "\n# edited\n")
    assert content_key(copy / "hgrbs") != key
