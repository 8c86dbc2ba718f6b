"""The wind turbine around the gear stage, as physics (no FMI): each turbine FMU's slave wraps one of these classes.

- ``iec61400``: IEC 61400-1's classes, turbulence model, Kaimal spectrum, EOG, wind distribution, design life;
- ``parameters``: the components' parameter tables (``parameters.csv``) and their checks;
- ``wind``: the wind at the rotor (mean, pyconturb turbulence, EOG);
- ``rotor``: the rotor, its low-speed shaft, upstream stages and pitch loop (class ``Rotor``);
- ``rotor_model``: the rotor's compiled right-hand side, its packed parameters and Cp table;
- ``generator``: the generator's torque lag and efficiency;
- ``plain``: the turbine closed through a rigid stage without FMI.

The names below are also reachable as ``hgrbs.turbine.NAME`` (loaded on first use, so that importing the
package compiles and imports nothing: the integrators import ``rotor_model`` alone).
"""
from __future__ import annotations

import importlib

_WHERE = {
    "iec61400": ("ntm_sigma", "kaimal_length", "kaimal_psd", "eog_magnitude", "eog_shape", "rayleigh", "weibull_cdf",
                 "turbine_class", "V_REF", "I_REF", "DESIGN_YEARS", "DLC12_SEEDS", "RECORD", "EOG_T"),
    "parameters": ("WIND_PARAMS", "ROTOR_PARAMS", "GENERATOR_PARAMS", "COMPONENTS", "check_params", "stage_ratio"),
    "wind": ("Wind",),
    "rotor": ("Rotor", "cp", "optimal_tsr", "k_optimal", "SPEED_COUPLING", "ANGLE_COUPLING"),
    "generator": ("Generator",),
    "plain": ("RigidStage", "simulate_plain"),
    "hgrbs.units": ("RPM",),
}
_MODULE_OF = {name: mod for mod, names in _WHERE.items() for name in names}


def __getattr__(name: str):
    mod = _MODULE_OF.get(name)
    if mod is None:
        raise AttributeError(f"module 'hgrbs.turbine' has no attribute {name!r}")
    return getattr(importlib.import_module(mod if mod.startswith("hgrbs.") else f"{__name__}.{mod}"), name)


def __dir__():
    return sorted(_MODULE_OF)
