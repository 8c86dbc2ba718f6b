"""Run-up with order tracking: the drivetrain variant of the stage driven from 300 to 900 r/min by a torque
surplus over a speed-dependent load, a study the paper does not have (``hgrbs runup``).

The load is a smooth generator torque law on the output terminal (``load_torque``): ``k n_out^2`` at low speed
and ``P_rated / omega_out`` (rated power, 1.5 MW) at high speed, blended without a corner (a switch between the
two at 500 r/min left a stripe across every order map: the torque, and with it the bearings' contact stiffness,
changed slope there).  The input torque is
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

from pathlib import Path

import numpy as np

from hgrbs.units import RPM
SIGNALS = (("mesh.F", "N"), ("bearing3.F_z", "N"), ("mesh.DTE", "m"), ("bearing3.x", "m"), ("gear2.z", "m"))
BLEND = 4.0         # sharpness of the load law's blend


def load_torque(n_out: float, T_rated: float, n_rated_out: float, P_rated: float) -> float:
    """Generator torque law on the output terminal [N.m] at output speed n_out [rpm]:
    ``T_rated r^2 / (1 + r^(3p))^(1/p)`` with r = n_out / n_rated_out and p = ``BLEND``: ``T_rated r^2``
    (k n^2) well below rated speed, ``P_rated / omega_out`` well above (T_rated = P_rated / omega_rated),
    smooth in between (0.84 T_rated at rated speed)."""
    r = max(n_out, 0.0) / n_rated_out
    return T_rated * r * r / (1.0 + r ** (3 * BLEND)) ** (1.0 / BLEND)


def operating_torque(params, info) -> "callable":
    """n_in [r/min] -> the input torque the run-up applies at that speed (load law referred to the input plus
    the surplus): the operating point the Campbell diagram along the run linearises at."""
    i = params.ratio
    return lambda n: i * load_torque(n * i, info["T_rated_out"], info["n_rated"] * i, info["P_rated"]) + info["surplus"]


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
            "n_rated": n_rated,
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
    ``campbell``: a Campbell diagram to mark (default: one linearised along the run's operating points, the
    torque of ``operating_torque`` at each speed, every 25 r/min); the reference-torque diagram's crossings
    are kept beside it (``crossings_ref``) to show how far the load moves them."""
    from hgrbs import Parameters
    from hgrbs_tools.studies.campbell import campbell as make_campbell
    from hgrbs_tools.studies.figures import excitation_orders, order_map_figure

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    p = params if params is not None else Parameters()
    res, info = run_up(p, t_ramp=t_ramp)
    log(f"run-up: {info['n0']:g} -> {res['n_in'][-1]:.1f} r/min in {t_ramp:g} s "
        f"(surplus {info['surplus']:.0f} N.m on J_tot {info['J_tot']:.1f} kg.m2)")
    grid = np.arange(info["n0"], info["n1"] + 1, 25.0)
    T_op = operating_torque(p, info)
    camp = campbell if campbell is not None else make_campbell(grid, p, fmax=2500.0, torque=T_op)
    camp_ref = make_campbell(grid, p, fmax=2500.0)
    maps = order_maps(res, info)
    orders = excitation_orders(p)
    numbers = {"info": {k: float(v) for k, v in info.items()}, "signals": {},
               "T_op": {f"{n:g}": round(T_op(n), 1) for n in (300.0, 500.0, 700.0, 900.0)},
               "crossings": [{"excitation": c.excitation, "n_in": round(c.n_in, 1), "frequency": round(c.frequency, 1)}
                             for c in camp.crossings if c.excitation in orders],
               "crossings_ref": [{"excitation": c.excitation, "n_in": round(c.n_in, 1), "frequency": round(c.frequency, 1)}
                                 for c in camp_ref.crossings if c.excitation in orders]}
    part = mesh_participation(p, camp, set(orders))
    for s, unit in SIGNALS:
        path = out / f"runup_order_map_{s.replace('.', '_')}.png"
        _, cuts = order_map_figure(maps[s], path, p, s, unit, campbell=camp, orders=orders)
        per = {"speed": [round(float(v), 1) for v in maps[s].speed]}
        for lab, k in orders.items():
            c = cuts[float(k)]
            j = int(np.nanargmax(c))
            at = float(maps[s].speed[j])
            crs = [cr for cr in camp.crossings if cr.excitation == lab and info["n0"] <= cr.n_in <= info["n1"]]
            per[lab] = {"order": float(k), "max": float(c[j]), "at_rpm": at, "cut": [float(v) for v in c],
                        "crossings_rpm": [round(cr.n_in, 1) for cr in crs],
                        # is the largest value of the cut a resonance? the ratio of the cut's largest value to
                        # the median of the cut (a line that only grows with speed has its largest at the end)
                        "peak_over_median": float(c[j] / np.nanmedian(c))}
            if crs:
                near = min(crs, key=lambda cr: abs(cr.n_in - at))
                key = f"{near.excitation}@{near.n_in:.0f}"
                per[lab]["nearest_crossing"] = {"rpm": round(near.n_in, 1), **part.get(key, {})}
        numbers["signals"][s] = per
        log(f"  {path}")
    fm = [v for k, v in part.items() if k.startswith("f_m@")]
    numbers["fm_crossings"] = {"count": len(fm), "participation_max": max(v["participation"] for v in fm) if fm else 0.0,
                               "modes_hz": ", ".join(f"{v['mode_hz']:.0f}" for v in fm),
                               "mesh_mode_hz": part["mesh_mode"]["mode_hz"]}
    return numbers


def cuts_table(R: dict) -> str:
    """Markdown: per signal and order the cut's largest value, where, its ratio to the cut's median and the
    nearest crossing of the Campbell diagram along the run."""
    rows = ["| signal | order | largest at [r/min] | × cut median | nearest crossing along the run [r/min] |",
            "|---|---|---|---|---|"]
    for s, per in R["signals"].items():
        for lab, v in per.items():
            if lab == "speed":
                continue
            cr = v["crossings_rpm"]
            near = min(cr, key=lambda c: abs(c - v["at_rpm"])) if cr else None
            rows.append(f"| {s} | {lab} | {v['at_rpm']:.0f} | {v['peak_over_median']:.1f} | "
                        f"{'—' if near is None else f'{near:.0f}'} |")
    return "\n".join(rows)


def steady_state_check(N: dict, window: float = 30.0) -> dict:
    """Every steady-state resonance the report confirms (a present f3/f4 maximum of the speed sweep at
    least 3x its median in bearing3.x and gear2.z, the fine scan's gear2.z f4 peak) looked for in the run-up:
    the run-up's cut of that signal and order near the crossing the Campbell diagram along the run puts
    nearest; found when the cut has a local maximum within ``window`` r/min of it at least 2x the cut's
    median.  Returns {"rows": [...], "table": markdown}."""
    R = N["runup"]
    rows = []
    cands = []
    for s in ("bearing3.x", "gear2.z"):
        for lab in ("f3", "f4"):
            c = N["speed"]["curves"].get(f"{s}@{lab}")
            if c is None:
                continue
            n = np.array(N["speed"]["n_in"])
            y = np.array([np.nan if v is None else v for v in c["a"]], float)
            pres = np.array([ch == "1" for ch in c["present"]])
            if pres.sum() < 3:
                continue
            med = np.nanmedian(y[pres])
            for k in range(1, n.size - 1):
                if pres[k] and y[k] >= y[k - 1] and y[k] >= y[k + 1] and y[k] > 3 * med:
                    cands.append((s, lab, float(n[k]), float(y[k] / med)))
    sc = N.get("f4scan")
    if sc:
        cands.append(("gear2.z", "f4", float(sc["n_peak"]), float("nan")))
    for s, lab, n_ss, strength in cands:
        sig = R["signals"].get(s, {})
        if lab not in sig:
            continue
        sp = np.array(sig["speed"])
        cut = np.array(sig[lab]["cut"])
        op = [c for c in R["crossings"] if c["excitation"] == lab]
        ref = [c for c in R["crossings_ref"] if c["excitation"] == lab]
        near_ref = min(ref, key=lambda c: abs(c["n_in"] - n_ss), default=None)
        # the same mode along the run: the operating-point crossing nearest the reference one
        near_op = (min(op, key=lambda c: abs(c["n_in"] - near_ref["n_in"]), default=None) if near_ref else None)
        target = near_op["n_in"] if near_op else n_ss
        m = (sp >= target - window) & (sp <= target + window)
        med = float(np.median(cut))
        found, at, ratio = False, float("nan"), float("nan")
        if m.any():
            k = int(np.argmax(np.where(m, cut, -np.inf)))
            at, ratio = float(sp[k]), float(cut[k] / med)
            found = 0 < k < sp.size - 1 and cut[k] >= cut[k - 1] and cut[k] >= cut[k + 1] and ratio >= 2.0
        if found:
            cause = (f"the crossing moves from {near_ref['n_in']:.0f} (reference torque) to {target:.0f} r/min along "
                     f"the run" if near_ref and near_op and abs(near_ref["n_in"] - target) > 5 else "on its crossing")
        elif near_op is None:
            cause = "no crossing of this order along the run's operating points: the mode has moved away"
        else:
            cause = (f"no peak within {window:g} r/min of the crossing along the run ({target:.0f} r/min); "
                     f"the run sweeps through it at {R['info']['alpha']:.2f} rad/s² and its largest there is "
                     f"{ratio:.1f}x the cut's median")
        rows.append({"signal": s, "order": lab, "steady_rpm": n_ss, "steady_strength": strength,
                     "crossing_ref": near_ref["n_in"] if near_ref else None,
                     "crossing_run": target if near_op else None, "found": bool(found),
                     "runup_rpm": at, "runup_over_median": ratio, "cause": cause})
    tab = ["| signal | order | steady-state resonance [r/min] | crossing, reference torque | crossing along the run | "
           "run-up | largest near it [r/min] (× cut median) | why |", "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        tab.append(f"| {r['signal']} | {r['order']} | {r['steady_rpm']:g}"
                   + (f" ({r['steady_strength']:.0f}× median)" if r['steady_strength'] == r['steady_strength']
                      else " (fine scan)")
                   + f" | {r['crossing_ref'] if r['crossing_ref'] is not None else '—'} | "
                   f"{r['crossing_run'] if r['crossing_run'] is not None else '—'} | "
                   f"{'found' if r['found'] else 'not found'} | {r['runup_rpm']:.0f} ({r['runup_over_median']:.1f}×) | "
                   f"{r['cause']} |")
    return {"rows": rows, "table": "\n".join(tab), "found": sum(r["found"] for r in rows), "count": len(rows)}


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
