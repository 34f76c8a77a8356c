"""The ``dexter-drake`` command line.

Every command prints its results; bad input (a missing or malformed scenario or model, a value out
of range) is one line on stderr naming the problem and exit code 2.
"""

from __future__ import annotations

import argparse
import json
import logging
import math
import os
import signal
import sys
from pathlib import Path

from dexter_drake.control.law import LawError
from dexter_drake.dexter.scenario import Scenario, ScenarioError, load_scenario
from dexter_drake.dexter.station import ModelError
from dexter_drake.experiments.reach import ReachError
from dexter_drake.robots.loading import RobotModelError

EXIT_BAD_INPUT = 2


class CommandError(Exception):
    """Bad command-line input, reported as one line and exit code 2."""


def _scenario(args) -> Scenario:
    return load_scenario(args.scenario) if args.scenario else Scenario()


def cmd_hold(args) -> None:
    from dexter_drake.experiments.hold import hold_posture

    if not args.duration > 0:
        raise CommandError(f"--duration must be positive, got {args.duration}")
    report = hold_posture(_scenario(args), duration=args.duration)
    if args.json:
        print(json.dumps(report.to_dict(), indent=2))
        return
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


def _output_dir(path: str) -> Path:
    """An existing or creatable, writable directory for --out, or CommandError."""
    out = Path(path)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise CommandError(f"cannot create --out directory {out}: {e.strerror}") from None
    if not os.access(out, os.W_OK):
        raise CommandError(f"--out directory {out} is not writable")
    return out


def cmd_diagram(args) -> None:
    from dexter_drake.app.diagrams import write_law_diagram
    from dexter_drake.control.law import LAWS, parse_law

    law = LAWS[args.law] if args.law in LAWS else parse_law(args.law)
    out = _output_dir(args.out)
    for path in write_law_diagram(law, out, args.name):
        print(path)


def cmd_table1(args) -> None:
    from dexter_drake.experiments.table1 import table1

    report = table1()
    if args.json:
        print(json.dumps(report, indent=2))
        return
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


def cmd_fig2(args) -> None:
    from dexter_drake.experiments.fig2 import fig2

    out = _output_dir(args.out)
    from dexter_drake.app.plots import fig2_figure, save_atomically

    data = fig2()
    try:
        path = save_atomically(fig2_figure(data), out / "fig2.png")
    except OSError as e:
        raise CommandError(f"cannot write to --out {out}: {e.strerror or e}") from None
    print(f"wrote {path} (2-D MoL field, baseline {data['baseline_m']} m, "
          f"{len(data['ellipses'])} J_v J_v^T ellipses)")


def _seed(args, default: int = 0) -> int:
    """--seed, a non-negative integer (numpy's generators take no negative seeds)."""
    seed = default if args.seed is None else args.seed
    if seed < 0:
        raise CommandError(f"--seed must be a non-negative integer, got {seed}")
    return seed


def cmd_inspect(args) -> None:
    from dexter_drake.app.inspect_run import print_summary, run_inspect
    from dexter_drake.dexter.scenario import load_scenario_and_fields
    from dexter_drake.perception.barcodes import candidate_pool

    base, fixed = load_scenario_and_fields(args.scenario) if args.scenario else (None, frozenset())
    pattern = args.pattern or (base.barcode if base is not None else "ROBOT")
    seed = _seed(args, base.seed if base is not None and "seed" in fixed else 0)
    try:
        candidates = args.candidates.split(",") if args.candidates else None
        candidate_pool(pattern, candidates)
    except ValueError as e:
        raise CommandError(str(e)) from None
    out = _output_dir(args.out)

    def progress(message: str) -> None:
        print(f"[inspect] {message}", file=sys.stderr, flush=True)

    report = run_inspect(pattern, candidates, seed, out, playback=not args.no_playback,
                         progress=progress, scenario=base, fixed=fixed, workspace=args.seed is not None)
    print_summary(report)
    print(f"wrote {out / 'report.json'}" + ("" if args.no_playback else f", {out / 'playback.html'}"))


def _write_json_atomically(data, path: Path) -> Path:
    """Write `data` as JSON (no NaN: `fig5.without_nan`) via a temporary file and a rename."""
    import tempfile

    handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(handle, "w") as f:
            json.dump(data, f, indent=1, allow_nan=False)
        os.chmod(temporary, 0o644)
        os.replace(temporary, path)
    finally:
        if os.path.exists(temporary):
            os.unlink(temporary)
    return path


def _positive(args, *names) -> None:
    for name in names:
        value = getattr(args, name)
        if not value > 0:
            raise CommandError(f"--{name} must be positive, got {value}")


# The keys `fig5 --json` prints per trial (the issue's schema, plus reason, residual_Nm, lift_m).
FIG5_JSON_KEYS = ("seed", "held", "reason", "max_slip_m", "residual_N", "residual_Nm", "lift_m", "t",
                  "mom_left", "mom_right", "mom_mean")


def cmd_fig5(args) -> None:
    from dexter_drake.batch import BatchError
    from dexter_drake.experiments.fig5 import fig5, without_nan

    _positive(args, "trials", "jobs", "duration")
    seed = _seed(args)
    out = _output_dir(args.out) if args.out else None
    try:
        data = fig5(args.trials, seed, args.jobs, args.duration, args.scheduler, progress=True)
    except BatchError as e:
        raise CommandError(str(e)) from None
    data = without_nan(data)
    if out is not None:
        from dexter_drake.app.plots import fig5_figure, save_atomically

        try:
            png = save_atomically(fig5_figure(data), out / "fig5.png")
            written = _write_json_atomically(data, out / "fig5.json")
        except OSError as e:
            raise CommandError(f"cannot write to --out {out}: {e.strerror or e}") from None
    if args.json:
        trials = [{k: r[k] for k in FIG5_JSON_KEYS} for r in data["trials"]]
        print(json.dumps({"trials": trials}, allow_nan=False))
        return
    _print_fig5(data)
    if out is not None:
        print(f"wrote {png} and {written}")


def _fmt(value, scale: float = 1.0, spec: str = ".2f") -> str:
    return "-" if value is None else format(scale * value, spec)


def _print_fig5(data: dict) -> None:
    print(f"Fig. 5: phi_cg = R2 <| wc for {data['cg_duration_s']:g} s, seed {data['seed']}")
    print(f"  {'trial':>5s} {'x m':>5s} {'y m':>6s} {'yaw':>6s} {'held':>4s} {'slip mm':>7s} "
          f"{'resid N':>7s} {'N*m':>6s} {'lift cm':>7s} {'kappa_m start -> end':>21s}  reason")
    for r, c in zip(data["trials"], data["claims"], strict=True):
        x, y, yaw = r["box_xy_yaw"]
        mom = f"{_fmt(c['start'], spec='.4f')} -> {_fmt(c['end'], spec='.4f')}" if c["checked"] else "-"
        print(f"  {r['seed']:5d} {x:5.3f} {y:+6.3f} {yaw:+6.3f} {'yes' if r['held'] else 'NO':>4s} "
              f"{_fmt(r['max_slip_m'], 1e3):>7s} {_fmt(r['residual_N']):>7s} "
              f"{_fmt(r['residual_Nm'], spec='.3f'):>6s} {_fmt(r['lift_m'], 1e2, '.1f'):>7s} "
              f"{mom:>21s}  {r['reason']}")
    tol = data["tolerance"]
    checked = [c for c in data["claims"] if c["checked"]]
    print(f"Claims over the {len(checked)} held trial(s) (after {data['settle_s']:g} s of settling):")
    worst = max((c["largest_decrease"] for c in checked), default=0.0)
    print(f"  mean kappa_m never decreases (tolerance {tol:g} per 5 ms sample; largest decrease "
          f"{worst:.2e}): {'yes' if data['all_monotonic'] else 'NO'}")
    print(f"  mean kappa_m ends higher than it starts in every held trial: "
          f"{'yes' if data['all_higher'] else 'NO'}")
    if not data["all_held"]:
        print(f"  {sum(not r['held'] for r in data['trials'])} trial(s) failed (reasons above)")


def cmd_fig4(args) -> None:
    from dexter_drake.app.plots import fig4_figure, save_atomically
    from dexter_drake.experiments.fig4 import fig4

    _positive(args, "duration", "jobs")
    seed = _seed(args)
    out = _output_dir(args.out)
    data = fig4(seed, trials=2, jobs=args.jobs, cg_duration=args.duration, progress=True)
    try:
        path = save_atomically(fig4_figure(data), out / "fig4.png")
    except OSError as e:
        raise CommandError(f"cannot write to --out {out}: {e.strerror or e}") from None
    states = ", ".join(f"trial {t['seed']} {'held' if t['held'] else 'failed: ' + t['reason']}"
                       for t in data["trials"])
    print(f"wrote {path} (top-down arms and box under phi_cg: {states})")


def _write_figure(make_figure, data: dict, out: Path, name: str) -> list[Path]:
    """<name>.png and <name>.json in `out`, each written atomically."""
    from dexter_drake.app.plots import save_atomically

    try:
        png = save_atomically(make_figure(data), out / f"{name}.png")
        temporary = out / f".{name}.json.tmp"
        temporary.write_text(json.dumps(data, indent=2))
        os.replace(temporary, out / f"{name}.json")
    except OSError as e:
        raise CommandError(f"cannot write to --out {out}: {e.strerror or e}") from None
    return [png, out / f"{name}.json"]


def _batch_command(args, experiment):
    """Check --trials/--jobs/--out, run `experiment(trials, seed, jobs, scheduler, progress)`;
    (the output folder or None, its result). An unreachable scheduler is a CommandError."""
    from dexter_drake.batch import BatchError

    if args.trials < 1:
        raise CommandError(f"--trials must be at least 1, got {args.trials}")
    if args.jobs < 1:
        raise CommandError(f"--jobs must be at least 1, got {args.jobs}")
    seed = _seed(args)
    out = _output_dir(args.out) if args.out else None
    try:
        return out, experiment(args.trials, seed, args.jobs, args.scheduler, progress=not args.json)
    except BatchError as e:
        raise CommandError(str(e)) from None


def cmd_fig10(args) -> None:
    from dexter_drake.app.plots import fig10_figure
    from dexter_drake.experiments.fig10 import STAGES, fig10, paper_claims

    out, report = _batch_command(args, fig10)
    written = _write_figure(fig10_figure, report, out, "fig10") if out else []
    if args.json:
        print(json.dumps(report, indent=2))
        return

    def pct(v):
        return "  n/a" if v is None else f"{100 * v:4.0f}%"

    def num(v, spec):
        return "n/a" if v is None else format(v, spec)

    print(f"Fig. 10: classification error, {report['trials']} trials x all nine patterns "
          f"({report['reads_per_bar']['low']} reads per bar; unreadable counts as an error)")
    print(f"  {'stage':12s} {'dist cm':>7s} {'MoL':>5s}   {'low':>5s} {'medium':>6s} {'high':>5s}   "
          f"px/period (low, medium, high; measured)")
    for s in STAGES:
        e, px = report["error"], report["px_per_period"]
        d = report["distance_m"][s]
        print(f"  {s:12s} {num(d and 100 * d, '7.1f'):>7s} {num(report['mol'][s], '5.2f'):>5s}   "
              f"{pct(e['low'][s]):>5s} {pct(e['medium'][s]):>6s} {pct(e['high'][s]):>5s}   "
              + ", ".join(num(px[c][s], ".2f") for c in ("low", "medium", "high")))
    print("  zxing-cpp decodes (fraction of reads): "
          + "; ".join(f"{n} " + "/".join(num(report["decoded"][n][s], ".1f") for s in STAGES)
                      for n in ("A", "B", "C", "ROBOT", "DEXTER", "AMHERST")) + " (table/manip./acute)")
    if report["failures"]:
        print(f"  {len(report['failures'])} trial(s) failed: "
              + "; ".join(f"seed {f['seed']}: {f['failure']}" for f in report["failures"]))
    print("The paper's qualitative pattern (Fig. 10, Sec. VI-C):")
    for c in paper_claims(report):
        print(f"  {'PASS' if c['passed'] else 'FAIL'}  {c['claim']}: {c['ours']}")
    for path in written:
        print(f"wrote {path}")


def cmd_sweep(args) -> None:
    from dexter_drake.batch import BatchError
    from dexter_drake.experiments.sweep import REGIONS, run_sweep

    _positive(args, "trials", "jobs")
    seed = _seed(args)
    if args.scheduler is not None and args.jobs_given:
        raise CommandError("give --jobs or --scheduler, not both")
    out = _output_dir(args.out) if args.out else None
    partial = out / "sweep.partial.jsonl" if out is not None else None

    def save_row(row: dict) -> None:  # a long sweep keeps what it has measured if it is stopped
        with open(partial, "a") as f:
            f.write(json.dumps(row, allow_nan=False) + "\n")
    if partial is not None and partial.exists():
        partial.unlink()
    try:
        data = run_sweep(args.trials, seed, args.jobs, args.scheduler, progress=not args.json,
                         on_row=save_row if partial is not None else None, region=REGIONS[args.region])
    except BatchError as e:
        raise CommandError(str(e)) from None
    written = _write_sweep(data, out) if out is not None else []
    if partial is not None and partial.exists():
        partial.unlink()
    if args.json:
        print(json.dumps({"trials": data["trials"], "summary": data["summary"]}, allow_nan=False))
        return
    _print_sweep(data)
    for path in written:
        print(f"wrote {path}")


def _mm(value, spec: str = "6.2f") -> str:
    return "   n/a" if value is None else format(1e3 * value, spec)


def cmd_fusion(args) -> None:
    from dexter_drake.app.fusion_plot import fusion_figure
    from dexter_drake.experiments.fusion import ESTIMATORS, fusion

    def run(trials, seed, jobs, scheduler, progress):  # trials saved under --out as they finish
        checkpoint = Path(args.out) / "fusion_trials" if args.out else None
        return fusion(trials, seed, jobs, scheduler, progress, checkpoint=checkpoint)
    out, (report, images) = _batch_command(args, run)
    written = _write_figure(lambda data: fusion_figure(data, images), report, out, "fusion") if out else []
    if args.json:  # the per-sample logs stay in fusion.json
        trials = [{k: v for k, v in t.items() if k != "samples"} for t in report["trials"]]
        brief = {**report, "trials": trials}
        print(json.dumps(brief, indent=2))
        return
    summary = report["summary"]
    print(f"Eyes-and-hands fusion of M (the label's right-side midpoint), {summary['trials_ok']} of "
          f"{len(report['trials'])} inspections (seeds {args.seed}..{args.seed + args.trials - 1})")
    print("  position error, mm: median / 95th percentile over trials")
    print(f"  {'stage':12s} {'visual':>15s} {'kinematic':>15s} {'fused':>15s} {'sigma_fused':>12s} "
          f"{'fused<=best':>11s}")
    for name, row in summary["stages"].items():
        cells = [f"{_mm(row[e]['median'])} / {_mm(row[e]['p95'])}" for e in ESTIMATORS]
        better = row["fused_no_worse_than_best"]
        print(f"  {name:12s} " + " ".join(f"{c:>15s}" for c in cells)
              + f" {_mm(row['sigma_fused_m']['median'], '12.3f')} "
              + ("        n/a" if better is None else f"{100 * better:10.0f}%"))
    lo, hi = summary["nees_bounds_95"] or (float("nan"), float("nan"))
    print(f"  NEES (3 dof) mean over {min(summary['nees_count'].values())} stage samples, 95% bounds "
          f"[{lo:.2f}, {hi:.2f}]: " + ", ".join(
              f"{e} {summary['nees_mean'][e]:.2f}" if summary["nees_mean"][e] is not None else f"{e} n/a"
              for e in ESTIMATORS))
    size = summary["size_error_m"]
    print(f"  width along the squeeze axis, |error| mm median / p95: fused {_mm(size['median'])} / "
          f"{_mm(size['p95'])} (sigma {_mm(summary['size_sigma_m']['median'], '.3f')}); eyes "
          f"{_mm(summary['size_error_eyes_m']['median'])}, "
          f"hands {_mm(summary['size_error_hands_m']['median'])}")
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
    for path in written:
        print(f"wrote {path}")


def _failure_table(summary: dict) -> str:
    rows = ["| trials | reason |", "|---:|---|"]
    rows += [f"| {r['trials']} | {r['reason']} |" for r in summary["failure_reasons"]] or ["| 0 | (none) |"]
    return "\n".join(rows) + "\n"


def _write_sweep(data: dict, out: Path) -> list[Path]:
    """sweep.json, sweep_map.png (held / not per placement) and failure_reasons.md in `out`."""
    from dexter_drake.app.plots import save_atomically, success_map_figure

    summary = data["summary"]
    try:
        paths = [_write_json_atomically({"trials": data["trials"], "summary": summary},
                                        out / "sweep.json")]
        title = f"sweep seed {data['seed']}, held {100 * summary['held_rate']:.0f} %"
        paths.append(save_atomically(success_map_figure(data["trials"], summary["workspace"], title),
                                     out / "sweep_map.png"))
        temporary = out / ".failure_reasons.md.tmp"
        temporary.write_text(_failure_table(summary))
        os.replace(temporary, out / "failure_reasons.md")
        paths.append(out / "failure_reasons.md")
    except OSError as e:
        raise CommandError(f"cannot write to --out {out}: {e.strerror or e}") from None
    return paths


def _print_sweep(data: dict) -> None:
    s = data["summary"]
    print(f"sweep: {s['trials']} seeded inspections (seed {data['seed']}), whole task every trial")
    print(f"  {'seed':>7s} {'x m':>5s} {'y m':>6s} {'yaw':>6s} {'pattern':>9s} {'loc mm':>6s} "
          f"{'yaw deg':>7s} {'held':>4s} {'slip mm':>7s} {'stage':>8s} {'read':>4s}  reason")
    for r in data["trials"]:
        yaw_err = None if r["yaw_error_rad"] is None else r["yaw_error_rad"] * 57.29577951308232
        print(f"  {r['seed']:7d} {r['x']:5.3f} {r['y']:+6.3f} {r['yaw']:+6.3f} {r['pattern']:>9s} "
              f"{_fmt(r['localization_error_m'], 1e3, '.1f'):>6s} {_fmt(yaw_err, spec='.2f'):>7s} "
              f"{'yes' if r['held'] else 'NO':>4s} {_fmt(r['max_slip_m'], 1e3, '.1f'):>7s} "
              f"{r['stage_reached']:>8s} {'yes' if r['read_correct'] else 'NO':>4s}  {r['reason']}")
    print(f"held {100 * s['held_rate']:.0f} %, read correctly {100 * s['read_rate']:.0f} %, both "
          f"{100 * s['success_rate']:.0f} %; median wall {s['median_wall_s']:.0f} s per trial")
    for r in s["failure_reasons"]:
        print(f"  {r['trials']:3d} x {r['reason']}")


def cmd_fig6(args) -> None:
    from dexter_drake.app.plots import fig6_figure
    from dexter_drake.experiments.fig6 import fig6

    out = _output_dir(args.out) if args.out else None
    report = fig6()
    written = _write_figure(fig6_figure, report, out, "fig6") if out else []
    if args.json:
        print(json.dumps(report, indent=2))
        return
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
    for path in written:
        print(f"wrote {path}")


def _batch_arguments(parser, name: str, trials: int, json_help: str) -> None:
    """--trials, --seed, --jobs, --scheduler, --json, --out of a batch command."""
    parser.add_argument("--trials", type=int, default=trials, help=f"seeded trials (default {trials})")
    parser.add_argument("--seed", type=int, default=0, help="seed of the first trial (default 0)")
    parser.add_argument("--jobs", type=int, default=2, help="worker processes (default 2)")
    parser.add_argument("--scheduler", metavar="ADDRESS", help="dask.distributed scheduler to run trials on")
    parser.add_argument("--json", action="store_true", help=json_help)
    parser.add_argument("--out", metavar="DIR", help=f"folder for {name}.png and {name}.json")


def _floats(text: str, what: str) -> list[float]:
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise CommandError(f"{what} must be comma-separated numbers, got '{text}'") from None
    if not all(math.isfinite(v) for v in values):
        raise CommandError(f"{what} must be finite numbers, got '{text}'")
    return values


def _reach_tasks(specs: list[str]):
    from dexter_drake.experiments.reach import ReachTask

    tasks = []
    for spec in specs:
        frame, sep, xyz = spec.rpartition("=")
        if not sep or not frame:
            raise CommandError(f"--task must be FRAME=X,Y,Z, got '{spec}'")
        target = _floats(xyz, f"--task {frame}")
        if len(target) != 3:
            raise CommandError(f"--task {frame} needs three coordinates X,Y,Z, got {len(target)}")
        if frame in [t.frame for t in tasks]:
            raise CommandError(f"--task {frame} is given twice")
        tasks.append(ReachTask(frame, tuple(target)))
    return tasks


def _packages(specs: list[str]) -> dict[str, Path]:
    packages = {}
    for spec in specs:
        name, sep, directory = spec.partition("=")
        if not sep or not name or not directory:
            raise CommandError(f"--package must be NAME=DIR, got '{spec}'")
        packages[name] = Path(directory)
    return packages


def cmd_reach(args) -> None:
    from pydrake.geometry import SceneGraph

    from dexter_drake.experiments.reach import ReachConfig, build_reach, run_reach
    from dexter_drake.robots.loading import load_robot

    if not (args.duration > 0 and math.isfinite(args.duration)):
        raise CommandError(f"--duration must be positive, got {args.duration}")
    tasks = _reach_tasks(args.task)
    joints = [j.strip() for j in args.joints.split(",")] if args.joints else None
    q0 = _floats(args.q0, "--q0") if args.q0 else None
    packages = _packages(args.package)
    drake_log = logging.getLogger("drake")
    level = drake_log.level
    drake_log.setLevel(logging.ERROR)  # the URDF parser's warnings (unused tags, .dae meshes)
    try:
        def build(meshcat=None):
            robot = load_robot(args.model, packages, SceneGraph())
            return build_reach(robot, tasks, law=args.law, joints=joints, q0=q0,
                               config=ReachConfig(duration=args.duration), meshcat=meshcat)

        reach = build()  # every input checked before anything starts or is written
        meshcat = None
        if args.out:
            from dexter_drake.app.playback import start_meshcat

            meshcat = start_meshcat()
            reach = build(meshcat)
    finally:
        drake_log.setLevel(level)
    data = run_reach(reach, record=meshcat is not None)
    data["model"] = args.model
    if args.out:
        from dexter_drake.app.playback import Recorder
        from dexter_drake.app.plots import reach_figure, save_atomically

        out = _output_dir(args.out)
        written = [_write_json_atomically(data, out / "reach.json"),
                   Recorder(meshcat, reach.visualizer).save(out / "playback.html"),
                   save_atomically(reach_figure(data), out / "reach.png")]
    if args.json:
        print(json.dumps({k: v for k, v in data.items()
                          if k not in ("ticks", "tolerance_m")}, allow_nan=False))
        return
    print(f"reach on {data['model']}: law {data['law']}, {len(data['joints'])} joints "
          f"({', '.join(data['joints'])}), {args.duration:g} s at {1e3 * reach.config.period:g} ms")
    for task in data["tasks"]:
        print(f"  {task['frame']}: target {task['target']}, final error {1e3 * task['error_m']:.4f} mm")
    print(f"  {'converged' if data['converged'] else 'NOT converged'} (tolerance "
          f"{1e3 * data['tolerance_m']:g} mm); mean kappa_m {data['mom'][0]:.4f} -> {data['mom'][-1]:.4f}; "
          f"c_rom {data['c_rom'][0]:.3f} -> {data['c_rom'][-1]:.3f}")
    print(f"  min joint-limit margin {data['min_limit_margin_rad']:.3f} rad; "
          f"{data['us_per_tick']:.0f} us per control tick")
    for path in written if args.out else []:
        print(f"wrote {path}")


EXIT_NOT_FOUND = 1


def cmd_read(args) -> int:
    """The pixels-only reader on an image file: exit 0 found, 1 not found (JSON still printed)."""
    import cv2
    import numpy as np

    from dexter_drake.perception.barcodes import label_pattern
    from dexter_drake.perception.reader import read_barcode
    from dexter_drake.phases.inspection import json_safe

    pool = None
    if args.candidates is not None:
        names = [c.strip() for c in args.candidates.split(",") if c.strip()]
        if not names:
            raise CommandError("--candidates is empty: give Code 39 texts or paper pattern names, A,B,C")
        try:
            pool = tuple(label_pattern(name) for name in names)
        except ValueError as e:
            raise CommandError(f"--candidates: {e}") from None
    path = Path(args.image)
    if not path.is_file():
        raise CommandError(f"no such image file: {path}")
    image = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if image is None or image.size == 0:
        raise CommandError(f"not an image OpenCV can read: {path}")
    reading = read_barcode(np.ascontiguousarray(image[..., ::-1]), pool)
    data = json_safe(reading.to_dict())
    if args.json:
        print(json.dumps(data, indent=2))
    elif not reading.found:
        print(f"{path}: no barcode found")
    else:
        corners = ", ".join(f"({u:.2f}, {v:.2f})" for u, v in reading.corners_px)
        print(f"{path}: barcode of {reading.bars}+ bars, corners TL, TR, BR, BL {corners}")
        print(f"  {reading.px_per_period:.2f} px per period ({reading.px_per_period_source or 'unknown'}), "
              f"classified as {reading.classified_as}, decoded {reading.decoded}, "
              f"readable {reading.readable}" + (f" ({reading.reason})" if reading.reason else ""))
    return 0 if reading.found else EXIT_NOT_FOUND


class _OneLineParser(argparse.ArgumentParser):
    """A usage error is one line on stderr (no usage block) and exit code 2."""

    def error(self, message: str):
        print(f"{self.prog}: error: {message}", file=sys.stderr)
        raise SystemExit(EXIT_BAD_INPUT)


def build_parser() -> argparse.ArgumentParser:
    parser = _OneLineParser(
        prog="dexter-drake",
        description="Hart & Grupen's conditioning-based control of Dexter, simulated in Drake.",
    )
    sub = parser.add_subparsers(dest="command", required=True)
    hold = sub.add_parser("hold", help="build Dexter, hold a posture, print the model and kappa_m")
    hold.add_argument("--scenario", metavar="FILE", help="scenario YAML (default: built-in)")
    hold.add_argument("--duration", type=float, default=3.0, help="simulated seconds (default 3)")
    hold.add_argument("--json", action="store_true", help="print the report as JSON")
    hold.set_defaults(func=cmd_hold)

    inspect = sub.add_parser(
        "inspect", help="the inspection task: localize, grasp, condition, read the barcode")
    inspect.add_argument("--pattern", default=None,
                         help="any Code 39 text of up to 8 characters, or one of the paper's nine "
                              "patterns (default: the scenario's barcode, else ROBOT)")
    inspect.add_argument("--scenario", metavar="FILE",
                         help="scenario YAML (as for hold); --seed draws the box pose it leaves open")
    inspect.add_argument("--candidates", metavar="A,B,C",
                         help="Code 39 texts to classify among (default: the pattern's paper class)")
    inspect.add_argument("--seed", type=int, default=None,
                         help="sensor noise seed and, when given, the box pose drawn from the stated "
                              "workspace (default: the scenario's seed, else 0, the box near the "
                              "table's middle)")
    inspect.add_argument("--out", default="inspection", metavar="DIR", help="output folder")
    inspect.add_argument("--no-playback", action="store_true", help="skip the Meshcat recording")
    inspect.set_defaults(func=cmd_inspect)

    read = sub.add_parser("read", help="find, classify and decode the barcode in an image file")
    read.add_argument("image", metavar="IMAGE", help="an image file (PNG, JPEG, ...)")
    read.add_argument("--candidates", metavar="A,B,C",
                      help="Code 39 texts or paper pattern names to classify among")
    read.add_argument("--json", action="store_true", help="print the reading as JSON")
    read.set_defaults(func=cmd_read)

    diagram = sub.add_parser("diagram", help="write the graphviz diagram of a control law")
    diagram.add_argument("--law", required=True,
                         help='a law such as "rom <| kc <| pos <| obs", or R1, R2, R3, cg')
    diagram.add_argument("--out", default="diagrams", metavar="DIR", help="output directory")
    diagram.add_argument("--name", help="file stem (default: the law's controller names)")
    diagram.set_defaults(func=cmd_diagram)
    table = sub.add_parser("table1", help="Table I: pixels per period on rendered images and the MoL")
    table.add_argument("--json", action="store_true", help="print the table as JSON")
    table.set_defaults(func=cmd_table1)
    figure = sub.add_parser("fig2", help="Fig. 2: the 2-D localizability field with error ellipses (PNG)")
    figure.add_argument("--out", metavar="DIR", required=True, help="folder for fig2.png")
    figure.set_defaults(func=cmd_fig2)
    f5 = sub.add_parser("fig5", help="Fig. 5: kappa_m of both arms under phi_cg over seeded trials")
    f5.add_argument("--trials", type=int, default=6, help="number of seeded box poses (default 6)")
    f5.add_argument("--seed", type=int, default=0, help="seed of the box poses (default 0)")
    f5.add_argument("--out", metavar="DIR", help="write fig5.png and fig5.json into DIR")
    f5.add_argument("--json", action="store_true", help="print the trials as JSON")
    f5.add_argument("--jobs", type=int, default=2, help="worker processes (default 2)")
    f5.add_argument("--scheduler", metavar="ADDRESS", help="run the trials on this dask scheduler")
    f5.add_argument("--duration", type=float, default=6.0, help="seconds of phi_cg (default 6)")
    f5.set_defaults(func=cmd_fig5)
    f4 = sub.add_parser("fig4", help="Fig. 4(c, d): top-down arm and box trajectories of two trials")
    f4.add_argument("--out", metavar="DIR", required=True, help="folder for fig4.png")
    f4.add_argument("--seed", type=int, default=0, help="seed of the box poses (default 0)")
    f4.add_argument("--jobs", type=int, default=2, help="worker processes (default 2)")
    f4.add_argument("--duration", type=float, default=6.0, help="seconds of phi_cg (default 6)")
    f4.set_defaults(func=cmd_fig4)
    f10 = sub.add_parser("fig10", help="Fig. 10: classification error per class at the three stages")
    _batch_arguments(f10, "fig10", trials=10, json_help="print the report as JSON")
    f10.set_defaults(func=cmd_fig10)
    sw = sub.add_parser("sweep", help="the whole inspection over seeded placements: success rates, "
                                      "failure reasons, a success map")
    sw.add_argument("--trials", type=int, default=50, help="seeded trials (default 50)")
    sw.add_argument("--seed", type=int, default=0, help="seed of the placements and patterns (default 0)")
    sw.add_argument("--jobs", type=int, default=None, help="worker processes (default 2)")
    sw.add_argument("--scheduler", metavar="ADDRESS", help="dask.distributed scheduler to run trials on")
    sw.add_argument("--region", choices=("reachable", "required"), default="reachable",
                    help="draw placements from the stated workspace (default: the required region "
                         "less the poses out of the arms' reach) or the whole required region")
    sw.add_argument("--json", action="store_true", help="print the trials and summary as JSON")
    sw.add_argument("--out", metavar="DIR", help="write sweep.json, sweep_map.png, failure_reasons.md")
    sw.set_defaults(func=cmd_sweep)
    fu = sub.add_parser("fusion", help="Kalman fusion of eyes and hands over seeded inspections (Sec. VII)")
    _batch_arguments(fu, "fusion", trials=20, json_help="print the report as JSON (without per-sample logs)")
    fu.set_defaults(func=cmd_fusion)
    f6 = sub.add_parser("fig6", help="Fig. 6: MoL under phi_R3 <| phi_wc, one- and two-handed")
    f6.add_argument("--json", action="store_true", help="print the report as JSON")
    f6.add_argument("--out", metavar="DIR", help="folder for fig6.png and fig6.json")
    f6.set_defaults(func=cmd_fig6)
    reach = sub.add_parser("reach", help="run a control law on any robot model (URDF/SDFormat): "
                           "task frames to targets, kinematic closed loop")
    reach.add_argument("--model", required=True, metavar="FILE", help="URDF, SDFormat or MJCF file")
    reach.add_argument("--package", action="append", default=[], metavar="NAME=DIR",
                       help="a package:// name and its directory (repeatable)")
    reach.add_argument("--task", action="append", required=True, metavar="FRAME=X,Y,Z",
                       help="drive FRAME's origin to (X,Y,Z) in the world, m (repeatable)")
    reach.add_argument("--law", default="rom <| kc <| pos", help='control law (default "rom <| kc <| pos")')
    reach.add_argument("--joints", metavar="J1,J2,...",
                       help="commanded joints (default: every joint from the root to the task frames)")
    reach.add_argument("--q0", metavar="V1,V2,...", help="initial positions of the commanded joints "
                       "(default: the middle of each joint's range)")
    reach.add_argument("--duration", type=float, default=6.0, help="seconds (default 6)")
    reach.add_argument("--json", action="store_true", help="print the result as one JSON document")
    reach.add_argument("--out", metavar="DIR", help="write reach.json, playback.html and reach.png")
    reach.set_defaults(func=cmd_reach)
    return parser


def main(argv: list[str] | None = None) -> int:
    if argv is None and hasattr(signal, "SIGPIPE"):  # `dexter-drake table1 | head` ends quietly
        signal.signal(signal.SIGPIPE, signal.SIG_DFL)
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as e:  # --help (0) or a usage error (2), already printed
        return int(e.code or 0)
    if args.command == "sweep":
        args.jobs_given, args.jobs = args.jobs is not None, 2 if args.jobs is None else args.jobs
    try:
        code = args.func(args)
    except (CommandError, ScenarioError, ModelError, LawError, ReachError, RobotModelError) as e:
        print(f"dexter-drake {args.command}: error: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    return code or 0


if __name__ == "__main__":
    sys.exit(main())
