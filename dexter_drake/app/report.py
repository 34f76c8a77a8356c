"""The text tables and summaries the ``dexter-drake`` commands print, from their reports (plain
dicts and dataclasses). Distances are printed in mm or cm as each header says (the reports hold m),
angles in rad unless a header says deg, times in s. Standard library only."""

from __future__ import annotations

import sys


def fmt(value, scale: float = 1.0, spec: str = ".2f") -> str:
    """`scale * value` formatted with `spec`, "-" for None."""
    return "-" if value is None else format(scale * value, spec)


def mm(value, spec: str = "6.2f") -> str:
    """A length in m printed in mm, "n/a" for None."""
    return "   n/a" if value is None else format(1e3 * value, spec)




def print_hold(report) -> None:
    """`hold`: the model's instances, then the flange drift (mm) and kappa_m of each arm."""
    print("Dexter model")
    print(f"  {'model instance':28s} {'positions':>9s} {'actuators':>9s} {'mass kg':>8s}")
    for m in report.models:
        print(f"  {m.name:28s} {m.positions:9d} {m.actuators:9d} {m.mass_kg:8.3f}")
    print(f"Held the posture for {report.duration_s:.1f} s simulated "
          f"({report.realtime_factor:.2f}x real time)")
    for side in ("left", "right"):
        print(f"  {side:5s} arm: flange drift {1e3 * report.flange_drift_m[side]:.4f} mm, "
              f"kappa_m = sqrt(det(J J^T)) = {report.manipulability[side]:.5f}")
    if report.box_drift_m is not None:
        print(f"  box on the table moved {1e3 * report.box_drift_m:.4f} mm")


def print_table1(report: dict) -> None:
    """`table1`: pixels per period measured vs f*T/Z vs the paper, then the MoL per depth."""
    print("Table I: pixels per period (f = 837 px), measured on rendered images vs f*T/Z vs the paper")
    print(f"  {'T mm':>5s} {'depth m':>7s} {'pattern':>8s} {'measured':>9s} {'f*T/Z':>7s} {'paper':>6s} "
          f"{'meas/pinhole':>12s}")
    for r in report["rows"]:
        ratio = r["px_per_period_measured"] / r["px_per_period_pinhole"] - 1
        print(f"  {r['period_mm']:5g} {r['depth_m']:7.2f} {r['pattern']:>8s} "
              f"{r['px_per_period_measured']:9.2f} {r['px_per_period_pinhole']:7.2f} "
              f"{r['px_per_period_paper']:6.2f} {100 * ratio:+11.2f}%")
    print("MoL (2-D, sqrt(det(G^T G)), baseline 0.24 m; 'ours' = relative to 1.00 m x the paper's 1.05)")
    print(f"  {'depth m':>7s} {'ours':>6s} {'relative':>8s} {'rad^2/m^2':>9s} {'paper':>6s}")
    for m in report["mol"]:
        print(f"  {m['depth_m']:7.2f} {m['mol']:6.2f} {m['mol_relative']:8.2f} "
              f"{m['mol_rad2_per_m2']:9.3f} {m['mol_paper']:6.2f}")
    print("Where the paper departs from its own pinhole model (its 75 cm column is inconsistent):")
    for note in report["differences"]:
        print(f"  {note}")


def print_fig5(data: dict) -> None:
    """`fig5`: one row per trial (box pose, held, slip, residual wrench, lift, kappa_m), the claims."""
    print(f"Fig. 5: phi_cg = R2 <| wc for {data['cg_duration_s']:g} s, seed {data['seed']}")
    print(f"  {'trial':>5s} {'x m':>5s} {'y m':>6s} {'yaw':>6s} {'held':>4s} {'slip mm':>7s} "
          f"{'resid N':>7s} {'N*m':>6s} {'lift cm':>7s} {'kappa_m start -> end':>21s}  reason")
    for r, c in zip(data["trials"], data["claims"], strict=True):
        x, y, yaw = r["box_xy_yaw"]
        mom = f"{fmt(c['start'], spec='.4f')} -> {fmt(c['end'], spec='.4f')}" if c["checked"] else "-"
        print(f"  {r['seed']:5d} {x:5.3f} {y:+6.3f} {yaw:+6.3f} {'yes' if r['held'] else 'NO':>4s} "
              f"{fmt(r['max_slip_m'], 1e3):>7s} {fmt(r['residual_N']):>7s} "
              f"{fmt(r['residual_Nm'], spec='.3f'):>6s} {fmt(r['lift_m'], 1e2, '.1f'):>7s} "
              f"{mom:>21s}  {r['reason']}")
    tol = data["tolerance"]
    checked = [c for c in data["claims"] if c["checked"]]
    print(f"Claims over the {len(checked)} held trial(s) (after {data['settle_s']:g} s of settling):")
    worst = max((c["largest_decrease"] for c in checked), default=0.0)
    print(f"  mean kappa_m never decreases (tolerance {tol:g} per control sample; largest decrease "
          f"{worst:.2e}): {'yes' if data['all_monotonic'] else 'NO'}")
    print(f"  mean kappa_m ends higher than it starts in every held trial: "
          f"{'yes' if data['all_higher'] else 'NO'}")
    if not data["all_held"]:
        print(f"  {sum(not r['held'] for r in data['trials'])} trial(s) failed (reasons above)")


def print_fig10(report: dict, stages, claims) -> None:
    """`fig10`: classification error per frequency class at each of `stages`, the decode rates and
    the paper's qualitative `claims` (``experiments.fig10.paper_claims``)."""
    def pct(v):
        return "  n/a" if v is None else f"{100 * v:4.0f}%"

    def num(v, spec):
        return "n/a" if v is None else format(v, spec)

    print(f"Fig. 10: classification error, {report['trials']} trials x all nine patterns "
          f"({report['reads_per_bar']['low']} reads per bar; unreadable counts as an error)")
    print(f"  {'stage':12s} {'dist cm':>7s} {'MoL':>5s}   {'low':>5s} {'medium':>6s} {'high':>5s}   "
          f"px/period (low, medium, high; measured)")
    for s in stages:
        e, px = report["error"], report["px_per_period"]
        d = report["distance_m"][s]
        print(f"  {s:12s} {num(d and 100 * d, '7.1f'):>7s} {num(report['mol'][s], '5.2f'):>5s}   "
              f"{pct(e['low'][s]):>5s} {pct(e['medium'][s]):>6s} {pct(e['high'][s]):>5s}   "
              + ", ".join(num(px[c][s], ".2f") for c in ("low", "medium", "high")))
    print("  zxing-cpp decodes (fraction of reads): "
          + "; ".join(f"{n} " + "/".join(num(report["decoded"][n][s], ".1f") for s in stages)
                      for n in ("A", "B", "C", "ROBOT", "DEXTER", "AMHERST")) + " (table/manip./acute)")
    if report["failures"]:
        print(f"  {len(report['failures'])} trial(s) failed: "
              + "; ".join(f"seed {f['seed']}: {f['failure']}" for f in report["failures"]))
    print("The paper's qualitative pattern (Fig. 10, Sec. VI-C):")
    for c in claims:
        print(f"  {'PASS' if c['passed'] else 'FAIL'}  {c['claim']}: {c['ours']}")


def failure_table(summary: dict) -> str:
    """failure_reasons.md of `sweep`: a Markdown table of trials per failure reason."""
    rows = ["| trials | reason |", "|---:|---|"]
    rows += [f"| {r['trials']} | {r['reason']} |" for r in summary["failure_reasons"]] or ["| 0 | (none) |"]
    return "\n".join(rows) + "\n"


def print_sweep(data: dict) -> None:
    """`sweep`: one row per trial (placement, pattern, localization and yaw errors, held, slip,
    stage reached, read), the rates and the failure reasons."""
    s = data["summary"]
    print(f"sweep: {s['trials']} seeded inspections (seed {data['seed']}), whole task every trial")
    print(f"  {'seed':>7s} {'x m':>5s} {'y m':>6s} {'yaw':>6s} {'pattern':>9s} {'loc mm':>6s} "
          f"{'yaw deg':>7s} {'held':>4s} {'slip mm':>7s} {'stage':>8s} {'read':>4s}  reason")
    for r in data["trials"]:
        yaw_err = None if r["yaw_error_rad"] is None else r["yaw_error_rad"] * 57.29577951308232
        print(f"  {r['seed']:7d} {r['x']:5.3f} {r['y']:+6.3f} {r['yaw']:+6.3f} {r['pattern']:>9s} "
              f"{fmt(r['localization_error_m'], 1e3, '.1f'):>6s} {fmt(yaw_err, spec='.2f'):>7s} "
              f"{'yes' if r['held'] else 'NO':>4s} {fmt(r['max_slip_m'], 1e3, '.1f'):>7s} "
              f"{r['stage_reached']:>8s} {'yes' if r['read_correct'] else 'NO':>4s}  {r['reason']}")
    print(f"held {100 * s['held_rate']:.0f} %, read correctly {100 * s['read_rate']:.0f} %, both "
          f"{100 * s['success_rate']:.0f} %; median wall {s['median_wall_s']:.0f} s per trial")
    for r in s["failure_reasons"]:
        print(f"  {r['trials']:3d} x {r['reason']}")


def print_fusion_report(report: dict, first_seed: int, trials: int, estimators) -> None:
    """`fusion`: per-stage position errors (mm) of the visual, kinematic and fused estimates of M,
    NEES, the squeeze-axis width and how the sigmas follow the MoL and kappa_m."""
    summary = report["summary"]
    print(f"Eyes-and-hands fusion of M (the label's right-side midpoint), {summary['trials_ok']} of "
          f"{len(report['trials'])} inspections (seeds {first_seed}..{first_seed + trials - 1})")
    print("  position error, mm: median / 95th percentile over trials")
    print(f"  {'stage':12s} {'visual':>15s} {'kinematic':>15s} {'fused':>15s} {'sigma_fused':>12s} "
          f"{'fused<=best':>11s}")
    for name, row in summary["stages"].items():
        cells = [f"{mm(row[e]['median'])} / {mm(row[e]['p95'])}" for e in estimators]
        better = row["fused_no_worse_than_best"]
        print(f"  {name:12s} " + " ".join(f"{c:>15s}" for c in cells)
              + f" {mm(row['sigma_fused_m']['median'], '12.3f')} "
              + ("        n/a" if better is None else f"{100 * better:10.0f}%"))
    lo, hi = summary["nees_bounds_95"] or (float("nan"), float("nan"))
    print(f"  NEES (3 dof) mean over {min(summary['nees_count'].values())} stage samples, 95% bounds "
          f"[{lo:.2f}, {hi:.2f}]: " + ", ".join(
              f"{e} {summary['nees_mean'][e]:.2f}" if summary["nees_mean"][e] is not None else f"{e} n/a"
              for e in estimators))
    size = summary["size_error_m"]
    print(f"  width along the squeeze axis, |error| mm median / p95: fused {mm(size['median'])} / "
          f"{mm(size['p95'])} (sigma {mm(summary['size_sigma_m']['median'], '.3f')}); eyes "
          f"{mm(summary['size_error_eyes_m']['median'])}, "
          f"hands {mm(summary['size_error_hands_m']['median'])}")
    v, k = summary["visual_sigma_vs_mol"], summary["kinematic_sigma_vs_mom"]

    def ratio(x):
        return "n/a" if x is None else f"x{x:.2f}"
    print(f"  manipulable -> acute: MoL {ratio(v['mol_ratio_acute_over_manipulable'])}, visual sigma "
          f"{ratio(v['sigma_ratio_acute_over_manipulable'])}, ellipsoid volume "
          f"{ratio(v['volume_ratio_acute_over_manipulable'])}")
    print(f"  grasp -> manipulable: kappa_m {ratio(k['mom_ratio_manipulable_over_grasp'])}, kinematic "
          f"(encoder) sigma {ratio(k['sigma_ratio_manipulable_over_grasp'])}, ellipsoid volume "
          f"{ratio(k['volume_ratio_manipulable_over_grasp'])}")
    failures = [t for t in report["trials"] if t["failure"]]
    if failures:
        print(f"  {len(failures)} trial(s) failed: "
              + "; ".join(f"seed {t['seed']}: {t['failure']}" for t in failures))


def print_fig6(report: dict) -> None:
    """`fig6`: the MoL's rise under phi_R3 <| phi_wc one- and two-handed, and the paper's claims."""
    print(f"Fig. 6: MoL under phi_R3 <| phi_wc (stops at {report['stopping_rule']})")
    rises = {}
    for key, title in (("one_handed", "(a) one hand, small object"), ("two_handed", "(b) two hands, box")):
        r = report[key]
        if not r["t"]:
            print(f"  {title}: not measured: {r.get('note', '')}")
            continue
        rises[key] = r["rise"]
        print(f"  {title}: MoL {r['mol_start']:.3f} -> {r['mol_end']:.3f} (x{r['rise']:.2f}) "
              f"in {r['duration_s']:.2f} s, stopped by {r['stopped_by']}")
    for key, rise in rises.items():
        print(f"  {'PASS' if rise > 1 else 'FAIL'}  MoL rises under phi_R3 ({key.replace('_', '-')})")
    if len(rises) == 2:
        more = rises["one_handed"] > rises["two_handed"]
        print(f"  {'PASS' if more else 'FAIL'}  the rise is greater one-handed (x{rises['one_handed']:.2f} "
              f"vs x{rises['two_handed']:.2f})")


def print_reach(data: dict, duration: float, period: float) -> None:
    """`reach`: the law and joints, each task frame's final error (mm), convergence, kappa_m,
    c_rom, the joint-limit margin (rad) and the time per control tick (us)."""
    print(f"reach on {data['model']}: law {data['law']}, {len(data['joints'])} joints "
          f"({', '.join(data['joints'])}), {duration:g} s at {1e3 * period:g} ms")
    for note in data.get("notes", []):
        print(f"  note: {note}")
    for task in data["tasks"]:
        turn = f", {task['error_rad']:.2e} rad" if "error_rad" in task else ""
        print(f"  {task['frame']}: target {task['target']}"
              + (f" rpy {task['rpy']}" if "rpy" in task else "")
              + f", final error {1e3 * task['error_m']:.4f} mm{turn}")
    print(f"  {'converged' if data['converged'] else 'NOT converged'} (tolerance "
          f"{1e3 * data['tolerance_m']:g} mm); mean kappa_m {data['mom'][0]:.4f} -> {data['mom'][-1]:.4f}; "
          f"c_rom {data['c_rom'][0]:.3f} -> {data['c_rom'][-1]:.3f}")
    print(f"  min joint-limit margin {data['min_limit_margin_rad']:.3f} rad; "
          f"{data['us_per_tick']:.0f} us per control tick")


def print_reading(path, reading) -> None:
    """`read`: one block for the image at `path`, headed by the path: the barcode's corners (px,
    image coordinates, TL, TR, BR, BL), pixels per period, the class, the decoded text."""
    if not reading.found:
        print(f"{path}: bars too fine to resolve, no Code 39 symbol read" if reading.reason == "unresolved"
              else f"{path}: no barcode found")
        return
    corners = ", ".join(f"({u:.2f}, {v:.2f})" for u, v in reading.corners_px)
    print(f"{path}: barcode of {reading.bars}+ bars, corners TL, TR, BR, BL {corners}")
    print(f"  {reading.px_per_period:.2f} px per period ({reading.px_per_period_source or 'unknown'}), "
          f"classified as {reading.classified_as}, decoded {reading.decoded}, "
          f"readable {reading.readable}" + (f" ({reading.reason})" if reading.reason else ""))


def print_summary(report: dict, file=None) -> None:
    """`inspect`: the pattern, the stereo localization error (mm), the grasp, one row per stage
    (distance m, kappa_m, MoL, px per period, the read, corner error px, belief error mm), the
    outcome, the fusion block and the wall time (s); to `file` (None: the current sys.stdout)."""
    file = file or sys.stdout
    print(f"pattern {report['pattern']} ({report['frequency_class']}), candidates "
          f"{', '.join(report['candidates'])}, seed {report['seed']}", file=file)
    loc = report["localization_error_m"]
    print(f"stereo localization error of the box centre: {1e3 * loc:.1f} mm" if loc is not None
          else "stereo localization: not run", file=file)
    g = report["grasp"]
    slip = g.get("max_slip_m")
    if not g["attempted"]:
        print("grasp: not needed (the read on the table was reliable)", file=file)
    else:
        print(f"grasp held: {g['held']}" + (f", max slip {1e3 * slip:.2f} mm" if slip is not None else ""),
              file=file)
    print(f"  {'stage':12s} {'dist m':>7s} {'kappa_m':>8s} {'MoL':>7s} {'px/T':>6s} {'classified':>15s} "
          f"{'correct':>7s} {'zxing':>8s} {'found':>5s} {'corner px':>9s} {'belief mm':>9s}", file=file)
    for s in report["stages"]:
        px = s["px_per_period"] if s["px_per_period"] is not None else s["px_per_period_pinhole"]
        label = s["classified_as"] if s["readable"] else f"({s['reason']})"
        corner = s.get("corner_error_px")
        belief = s.get("label_position_error_m")
        print(f"  {s['name']:12s} {s['distance_m']:7.3f} {s['mom_mean']:8.4f} {s['mol']:7.3f} {px:6.2f} "
              f"{label:>15s} {str(s['correct']):>7s} {str(s['decoded']):>8s} {str(s.get('found')):>5s} "
              f"{'-' if corner is None else f'{corner:.2f}':>9s} "
              f"{'-' if belief is None else f'{1e3 * belief:.2f}':>9s}", file=file)
    print("  (corner px: the found barcode corners' largest distance to the true projection; belief mm:"
          " where the robot believes the label is vs where it is)", file=file)
    if report["failure"]:
        print(f"FAILED: {report['failure']}", file=file)
    elif report["stages"] and report["stages"][-1]["reliable"]:
        print(f"the read was reliable at the {report['stopped_after']} stage: the robot went no closer",
              file=file)
    else:
        print("no stage gave a reliable read", file=file)
    print_fusion(report.get("fusion") or {}, file)
    parts = report.get("timing_s") or {}
    split = ", ".join(f"{name} {seconds:.1f}" for name, seconds in parts.items() if seconds >= 0.05)
    print(f"wall time {report['wall_s']:.1f} s" + (f" ({split} s)" if split else ""), file=file)


def print_fusion(fusion: dict, file=None) -> None:
    """The eyes-and-hands block of an inspection report (``phases.fusion_observer``), one line per
    stage: the error and sigma (mm) of the eyes', the hands' and the fused estimate of M; to `file`
    (None: the current sys.stdout)."""
    file = file or sys.stdout
    if not fusion.get("stages"):
        if fusion.get("reason"):
            print(f"eyes-and-hands fusion not run: {fusion['reason']}", file=file)
        return

    def mm(value):
        return "   n/a" if value is None else f"{1e3 * value:6.2f}"
    print("eyes-and-hands estimate of M (label's right-side midpoint), error mm (sigma mm):", file=file)
    for s in fusion["stages"]:
        print(f"  {s['name']:12s} eyes {mm(s['error_visual_m'])} ({mm(s['sigma_visual_m'])})  hands "
              f"{mm(s['error_kinematic_m'])} ({mm(s['sigma_kinematic_m'])})  fused {mm(s['error_fused_m'])} "
              f"({mm(s['sigma_fused_m'])})", file=file)
    size = fusion["size"]
    if size.get("estimate_m") is not None:
        print(f"  box width along the squeeze axis: {mm(size['estimate_m'])} +- {mm(size['sigma_m'])} mm "
              f"(true {mm(size['true_m'])})", file=file)
