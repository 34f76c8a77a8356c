"""Why a grasp trial failed, measured: the trial run again with the plant's contact results read
as it goes (`grasp.run_grasp_trial`'s monitor, every `period` s of simulated time).

Each sample holds, per hand, the squeeze φ_wc measures (Σ f·n, N) and the contact force (N) on the
box from each hand link touching it (ContactResults: hydroelastic and point contacts), the box's
height above its resting height and its position in each palm's frame. `failure_cause` reads a
trace for the stage that failed: for φ_cg, the moment the slip passed `SLIP_MAX`, the squeeze
then and its least, and the links that touched the box when the grasp closed but not then.
"""

from __future__ import annotations

import math

import numpy as np

from dexter_drake.dexter.grasp_geometry import box_half_extents
from dexter_drake.dexter.scenario import TABLE_TOP_Z
from dexter_drake.phases.grasp import SLIP_MAX, run_grasp_trial, scenario_for

SIDES = ("left", "right")


def link_forces(plant, inspector, contacts, box_index, side_of_instance) -> dict[str, float]:
    """‖f‖ (N) of the contact force between the box and each hand link touching it, summed over
    the link's contacts, keyed "side/link"."""
    out: dict[str, float] = {}

    def add(body_a, body_b, f_W) -> None:
        other = body_b if body_a.index() == box_index else body_a if body_b.index() == box_index else None
        side = side_of_instance.get(other.model_instance()) if other is not None else None
        if side is not None:
            key = f"{side}/{other.name()}"
            out[key] = out.get(key, 0.0) + float(np.linalg.norm(f_W))

    def body_of(geometry_id):
        return plant.GetBodyFromFrameId(inspector.GetFrameId(geometry_id))
    for i in range(contacts.num_hydroelastic_contacts()):
        info = contacts.hydroelastic_contact_info(i)
        surface = info.contact_surface()
        add(body_of(surface.id_M()), body_of(surface.id_N()), info.F_Ac_W().translational())
    for i in range(contacts.num_point_pair_contacts()):
        info = contacts.point_pair_contact_info(i)
        add(plant.get_body(info.bodyA_index()), plant.get_body(info.bodyB_index()), info.contact_force())
    return out


def contact_trace(x: float, y: float, yaw: float, cg_duration: float = 2.0, period: float = 0.02,
                  scenario_path: str | None = None) -> dict:
    """The grasp trial at (x, y, yaw) (`run_grasp_trial`, the true pose) with a sample every
    `period` s, in the scenario read from `scenario_path` (None: the built-in one): plain data
    {"trial": held, reason, reach_time, closure_time, max_slip_m, lift_m; "samples": [{t,
    squeeze_N {side}, residual_N, residual_Nm, moment_bound_Nm, closed and in_contact (both
    hands; φ_wc's), links_N {"side/link"}, lift_m, p_PO {side}}]}, "bounds": φ_wc's ρ_f bound and
    its one-hand ρ_m bound (N, N·m)}."""
    samples: list[dict] = []
    cache: dict = {}

    def monitor(cs, context) -> None:
        t = context.get_time()
        if samples and t < samples[-1]["t"] + period - 1e-9:
            return
        plant, station = cs.plant, cs.station
        plant_context = cs.plant_context(context)
        if not cache:
            wc = cs.primitives["wc"]
            cache["bounds"] = [wc.residual_bound_N, wc.residual_bound_Nm]
            cache["inspector"] = plant.get_geometry_query_input_port().Eval(plant_context).inspector()
            cache["sides"] = {station.indices.hand(s): s for s in SIDES}
            cache["palms"] = {s: plant.GetFrameByName("palm_surface", station.indices.hand(s)) for s in SIDES}
            cache["rest_z"] = TABLE_TOP_Z + box_half_extents(station)[2]
        contacts = plant.get_contact_results_output_port().Eval(plant_context)
        g = cs.primitives["wc"].grasp_state(context)
        X_WO = plant.EvalBodyPoseInWorld(plant_context, station.box)
        p_PO = {s: (P.CalcPoseInWorld(plant_context).inverse() @ X_WO).translation().tolist()
                for s, P in cache["palms"].items()}
        samples.append({"t": t, "squeeze_N": dict(g.squeeze_N), "residual_N": g.residual_N,
                        "residual_Nm": g.residual_Nm, "moment_bound_Nm": g.moment_bound_Nm,
                        "closed": bool(g.closed),
                        "in_contact": bool(all(g.in_contact.values())),
                        "links_N": link_forces(plant, cache["inspector"], contacts, station.box.index(),
                                               cache["sides"]),
                        "lift_m": float(X_WO.translation()[2] - cache["rest_z"]), "p_PO": p_PO})

    trial = run_grasp_trial(scenario_for(x, y, yaw, scenario_path), cg_duration=cg_duration,
                            monitor=monitor)
    keep = ("held", "reason", "reach_time", "closure_time", "max_slip_m", "lift_m", "min_squeeze_N")
    return {"pose": [x, y, yaw], "trial": {k: getattr(trial, k) for k in keep}, "samples": samples,
            "bounds": cache.get("bounds")}


def failure_cause(trace: dict, touching_N: float = 0.5) -> dict:
    """What the trace shows of the failure, as plain data: for a trial that reached closure, the
    first time (s after closure) the box had moved `SLIP_MAX` in a palm, the squeeze then and its
    least after closure per hand, and the links pressing more than `touching_N` at closure but not
    then ("lost"); for one that did not close, at the end: the squeeze, the residuals beside φ_wc's
    bounds, the touching links, and over φ_wc with both hands in contact the least and median
    residual moment and the fraction of samples above its bound, and the longest run of samples
    φ_wc reported closed (s)."""
    trial, samples = trace["trial"], trace["samples"]
    if not samples:
        return {"stage": "reach", "note": "no samples"}
    closure = trial["closure_time"]
    if closure is None or not math.isfinite(closure):
        last = samples[-1]
        reach = trial["reach_time"]
        under_wc = [s for s in samples if reach is not None and math.isfinite(reach) and s["t"] >= reach]
        bound_N, fixed_Nm = trace.get("bounds") or (math.nan, math.nan)
        pressing = [s for s in under_wc if s.get("in_contact")]
        excess = [s["residual_Nm"] - s.get("moment_bound_Nm", fixed_Nm) for s in pressing]
        longest = run = 0.0
        for before, s in zip(under_wc, under_wc[1:], strict=False):
            run = run + s["t"] - before["t"] if s.get("closed") and before.get("closed") else 0.0
            longest = max(longest, run)
        return {"stage": "wc" if under_wc else "reach", "t_s": last["t"], "squeeze_N": last["squeeze_N"],
                "residual_N": last.get("residual_N"), "residual_Nm": last.get("residual_Nm"),
                "bounds": [bound_N, last.get("moment_bound_Nm", fixed_Nm)],
                "least_residual_Nm": min((s["residual_Nm"] for s in pressing), default=None),
                "median_residual_Nm": (float(np.median([s["residual_Nm"] for s in pressing]))
                                       if pressing else None),
                "above_bound": float(np.mean(np.array(excess) > 0)) if pressing else None,
                "longest_closed_s": longest,
                "touching": sorted(k for k, f in last["links_N"].items() if f > touching_N)}
    after = [s for s in samples if s["t"] >= closure - 1e-9]
    start = after[0]
    slip_of = [max(float(np.linalg.norm(np.subtract(s["p_PO"][side], start["p_PO"][side]))) for side in SIDES)
               for s in after]
    moved = next((k for k, d in enumerate(slip_of) if d >= SLIP_MAX), None)
    at = after[moved] if moved is not None else after[-1]
    touching0 = {k for k, f in start["links_N"].items() if f > touching_N}
    touching = {k for k, f in at["links_N"].items() if f > touching_N}
    return {"stage": "cg", "slip_at_s": None if moved is None else at["t"] - closure,
            "slip_m": slip_of[moved if moved is not None else -1], "lift_m": at["lift_m"],
            "squeeze_at_N": at["squeeze_N"],
            "least_squeeze_N": {side: min(s["squeeze_N"][side] for s in after) for side in SIDES},
            "lost": sorted(touching0 - touching), "gained": sorted(touching - touching0),
            "touching_at_closure": sorted(touching0)}
