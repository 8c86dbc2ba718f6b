"""Run-up with order tracking: the drivetrain variant of the stage driven from 300 to 900 r/min by a torque
surplus over a speed-dependent load, a study the paper does not have (``hgrbs runup``).

The load is a generator torque law on the output terminal: ``T_load = k n_out^2`` up to rated torque
(T_in0 / i at n_in = 500 r/min, 1.5 MW) and ``P_rated / omega_out`` above (rated power).  The input torque is
that load referred to the input plus a constant surplus, ``T_in = i T_load + J_tot alpha``, so the chain
accelerates at ``alpha`` (the speed rises linearly: 300 -> 900 r/min in ``t_ramp``).  Both torques are
updated every ``host_step`` from the speeds the stage reports, as a co-simulation master would.

Outputs are recorded every ``dt_out`` (0.2 ms: the z1 order reaches 1.5 kHz at 900 r/min), resampled to the
input terminal's angle integrated from ``n_in`` and turned into order maps and order cuts
(``hgrbs.analysis.order_map``/``order_cuts``) of the mesh force, a bearing load and the dynamic transmission
error, with the natural frequencies' crossings from the Campbell diagram marked (the variant's modes are the
base model's).
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

RPM = math.pi / 30.0
SIGNALS = (("mesh.F", "N"), ("bearing3.F_z", "N"), ("mesh.DTE", "m"))


def load_torque(n_out: float, T_rated: float, n_rated_out: float, P_rated: float) -> float:
    """Generator torque law on the output terminal [N.m] at output speed n_out [rpm]."""
    if n_out <= n_rated_out:
        return T_rated * (max(n_out, 0.0) / n_rated_out) ** 2
    return P_rated / (n_out * RPM)


def run_up(params=None, n0: float = 300.0, n1: float = 900.0, t_ramp: float = 20.0, t_hold: float = 0.5,
           dt_out: float = 2e-4, host_step: float = 1e-3, n_rated: float = 500.0, solver=None, progress=None):
    """Run the drivetrain variant up; returns (hgrbs.results.Result, info dict).  The Result's names are the
    variant's outputs (``hgrbs.dofs.DRIVETRAIN_OUTPUTS``) plus ``T_in`` and ``T_load`` as applied."""
    from hgrbs import Parameters
    from hgrbs.dofs import DRIVETRAIN_OUTPUTS
    from hgrbs import GearStageDrivetrain
    from hgrbs.results import Result

    p = params if params is not None else Parameters()
    m = GearStageDrivetrain(p, solver)
    i = p.ratio
    T_in0 = float(p["T_in"])                        # 1.5 MW at 500 r/min (Table 1)
    P_rated = T_in0 * n_rated * RPM
    T_rated = T_in0 / i                             # on the output terminal
    n_rated_out = n_rated * i
    J_tot = p["input.J"] + p["gear1.J"] + i * i * (p["gear2.J"] + p["load.J"])
    alpha = (n1 - n0) * RPM / t_ramp
    surplus = J_tot * alpha

    def torques(n_in, n_out, t):
        T_load = load_torque(n_out, T_rated, n_rated_out, P_rated)
        return i * T_load + (surplus if t >= t_hold else 0.0), T_load

    # start: balanced at n0 (the base static equilibrium at that torque, the chain turning at n0)
    T_in, T_load = torques(n0, n0 * i, 0.0)
    u = m.inputs(T_in=T_in, T_load=T_load)
    y = m.start(n0, u)
    names = [o.name for o in DRIVETRAIN_OUTPUTS]
    k_in, k_out = names.index("n_in"), names.index("n_out")
    t_end = t_hold + t_ramp
    n_host = int(round(t_end / host_step))
    per = int(round(host_step / dt_out))
    if abs(per * dt_out - host_step) > 1e-12 * host_step:
        raise ValueError(f"host_step = {host_step!r} s must be a whole number of dt_out = {dt_out!r} s")
    rows = np.empty((n_host * per + 1, len(names) + 2))
    out = m.outputs(0.0, y, u)
    rows[0, :-2], rows[0, -2:] = out, (u[0], u[1])
    t = 0.0
    k = 1
    for c in range(n_host):
        T_in, T_load = torques(out[k_in], out[k_out], t)
        u = m.inputs(T_in=T_in, T_load=T_load)
        for _ in range(per):
            t_next = (k) * dt_out
            y = m.advance(y, t, t_next, u)
            t = t_next
            out = m.outputs(t, y, u)
            rows[k, :-2], rows[k, -2:] = out, (u[0], u[1])
            k += 1
        if progress is not None and c % 1000 == 0:
            progress(c, n_host)
    times = dt_out * np.arange(rows.shape[0])
    res = Result(times, rows, tuple(names) + ("T_in", "T_load"), p, u, y_final=y)
    info = {"n0": n0, "n1": n1, "t_ramp": t_ramp, "t_hold": t_hold, "dt_out": dt_out, "host_step": host_step,
            "J_tot": J_tot, "alpha": alpha, "surplus": surplus, "P_rated": P_rated, "T_rated_out": T_rated,
            "n_end": float(res["n_in"][-1])}
    return res, info


def order_maps(res, info, samples_per_rev: int = 512, revs_per_window: float = 8.0, overlap: float = 0.75,
               max_order: float = 160.0):
    """{signal: OrderMap} over the ramp (the hold at n0 left out), resampled to the input angle from n_in."""
    from hgrbs.analysis import order_map
    keep = res.t >= info["t_hold"]
    spd = res["n_in"][keep]
    return {s: order_map(res.t[keep], res[s][keep], spd, samples_per_rev=samples_per_rev,
                         revs_per_window=revs_per_window, overlap=overlap, max_order=max_order)
            for s, _ in SIGNALS}


def make(out_dir, params=None, t_ramp: float = 20.0, log=print, campbell=None) -> dict:
    """The run-up figures (one order map + cuts per signal) and their numbers; returns the numbers.
    ``campbell``: a Campbell diagram to mark (default: one over the run-up's speeds, every 25 r/min)."""
    from hgrbs import Parameters
    from hgrbs_tools.campbell import campbell as make_campbell
    from hgrbs_tools.figures import excitation_orders, order_map_figure

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    p = params if params is not None else Parameters()
    res, info = run_up(p, t_ramp=t_ramp)
    log(f"run-up: {info['n0']:g} -> {res['n_in'][-1]:.1f} r/min in {t_ramp:g} s "
        f"(surplus {info['surplus']:.0f} N.m on J_tot {info['J_tot']:.1f} kg.m2)")
    camp = campbell if campbell is not None else make_campbell(np.arange(info["n0"], info["n1"] + 1, 25.0), p,
                                                               fmax=2500.0)
    maps = order_maps(res, info)
    orders = excitation_orders(p)
    numbers = {"info": {k: float(v) for k, v in info.items()}, "signals": {}}
    part = mesh_participation(p, camp, set(orders))
    for s, unit in SIGNALS:
        path = out / f"runup_order_map_{s.replace('.', '_')}.png"
        _, cuts = order_map_figure(maps[s], path, p, s, unit, campbell=camp, orders=orders,
                                   title=f"Run-up {info['n0']:g} -> {info['n1']:g} r/min in {t_ramp:g} s "
                                         f"(drivetrain variant, generator torque law, surplus "
                                         f"{info['surplus']:.0f} N.m): order tracking of {s}")
        per = {}
        for lab, k in orders.items():
            c = cuts[float(k)]
            j = int(np.nanargmax(c))
            at = float(maps[s].speed[j])
            crs = [cr for cr in camp.crossings if cr.excitation == lab and info["n0"] <= cr.n_in <= info["n1"]]
            per[lab] = {"order": float(k), "max": float(c[j]), "at_rpm": at,
                        "crossings_rpm": [round(cr.n_in, 1) for cr in crs],
                        # is the largest value of the cut a resonance? the ratio of the cut's largest value to
                        # the median of the cut (a line that only grows with speed has its largest at the end)
                        "peak_over_median": float(c[j] / np.nanmedian(c))}
            if crs:
                near = min(crs, key=lambda cr: abs(cr.n_in - at))
                per[lab]["nearest_crossing"] = {"rpm": round(near.n_in, 1), **part[f"{near.excitation}@{near.n_in:.0f}"]}
        numbers["signals"][s] = per
        log(f"  {path}")
    fm = [v for k, v in part.items() if k.startswith("f_m@")]
    numbers["fm_crossings"] = {"count": len(fm), "participation_max": max(v["participation"] for v in fm) if fm else 0.0,
                               "modes_hz": ", ".join(f"{v['mode_hz']:.0f}" for v in fm),
                               "mesh_mode_hz": part["mesh_mode"]["mode_hz"]}
    return numbers


def mesh_participation(params, camp, excitations) -> dict:
    """How much each mode that an excitation line crosses moves the mesh: |d(delta)/dq . phi_k| of its
    mass-normalised shape, relative to the largest over all modes (the mesh mode).  A mode the mesh hardly
    deflects is hardly forced by the transmission error and shows no peak in mesh.F when f_m crosses it."""
    from hgrbs import GearStage
    from hgrbs.dofs import DOF
    from hgrbs.layout import P_CPSI, P_SPSI, P_TB
    m = GearStage(params)
    modes = m.linearize()
    P = m.P
    g = np.zeros(len(DOF))
    g[DOF["gear1.theta"]], g[DOF["gear2.theta"]] = params.base_radius(1), -params.base_radius(2)
    g[DOF["gear1.x"]], g[DOF["gear2.x"]] = P[P_CPSI], -P[P_CPSI]
    g[DOF["gear1.y"]], g[DOF["gear2.y"]] = P[P_SPSI], -P[P_SPSI]
    g[DOF["gear1.z"]], g[DOF["gear2.z"]] = P[P_TB], -P[P_TB]
    part = np.abs(g @ modes.shapes)
    part = part / part.max()
    out = {}
    for c in camp.crossings:
        if c.excitation not in excitations:
            continue
        k = int(np.argmin(np.abs(modes.frequencies - c.frequency)))
        out[f"{c.excitation}@{c.n_in:.0f}"] = {"mode_hz": float(modes.frequencies[k]), "participation": float(part[k]),
                                               "dofs": ", ".join(modes.dominant_dofs(k))}
    k_mesh = int(np.argmax(part))
    out["mesh_mode"] = {"mode_hz": float(modes.frequencies[k_mesh]), "participation": 1.0,
                        "dofs": ", ".join(modes.dominant_dofs(k_mesh))}
    return out
