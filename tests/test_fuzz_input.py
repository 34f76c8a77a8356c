"""Fuzzing each class of bad input, fault and interruption with values no other test picks.

Every case goes through the code a user's input reaches (the command-line parser and its checks,
the scenario loader, the model loader, the image header check, the caches' readers), and the
property is the same each time: the input is taken, or refused with a one-line error of the
package's own (a DexterDrakeError; exit 2 on the command line), never a traceback of another kind,
and a refused input leaves nothing written. No closed loop is simulated; one subprocess (the
interruption) in all.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import math
import os
import random
import tempfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from test_bad_input import png_header  # tests/ is on sys.path (pytest's prepend import mode)

from dexter_drake.app.cli import build_parser, main, scheduler_address, text_list
from dexter_drake.app.commands.common import LIMITS, CommandError, file_stem, floats, positive

FUZZ = settings(max_examples=40, deadline=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
json_values = st.recursive(st.none() | st.booleans() | st.integers() | st.floats() | st.text(max_size=8),
                           lambda inner: st.lists(inner, max_size=4)
                           | st.dictionaries(st.text(max_size=8), inner, max_size=4), max_leaves=12)


def one_line(error: BaseException) -> str:
    text = str(error)
    assert text and "\n" not in text, text
    return text


# ---- impossible scenarios: any YAML field, any value ---------------------------------------------

SCENARIO_FIELDS = ("box_position", "box_yaw", "small_object_position", "box_mass_kg", "seed", "barcode",
                   "table_friction_scale", "plant_config", "left_arm_q", "head_q", "time_step", "box",
                   "barcode_candidates", "small_object", "small_object_yaw", "cameras")
yaml_scalars = st.one_of(st.floats(allow_nan=True, allow_infinity=True).map(repr), st.integers().map(str),
                         st.sampled_from([".inf", "-.inf", ".nan", "true", "null", "~", "''", "[]", "{}",
                                          "ROBOT", "[1, 2]", "[0.65, 0.0, 0.8]", "{time_step: 0}"]))


@FUZZ
@given(fields=st.dictionaries(st.sampled_from(SCENARIO_FIELDS),
                              st.one_of(yaml_scalars, st.lists(yaml_scalars, max_size=4).map(
                                  lambda v: "[" + ", ".join(v) + "]")), max_size=4))
def test_any_scenario_is_loaded_or_refused_in_one_line(fields, tmp_path):
    from dexter_drake.dexter.scenario import ScenarioError, load_scenario

    path = tmp_path / "s.yaml"
    path.write_text("".join(f"{k}: {v}\n" for k, v in fields.items()))
    try:
        scenario = load_scenario(path)
    except ScenarioError as e:
        one_line(e)
        return
    scenario.validate()  # what was taken is a placement the station can build


# ---- unbounded work: any number for a bounded option ------------------------------------------

numbers = st.one_of(st.floats(allow_nan=True, allow_infinity=True).map(repr),
                    st.integers(-10**20, 10**20).map(str), st.text(st.characters(codec="ascii"), max_size=6))
BOUNDED = {"--duration": ["hold", "fig4 --out o", "fig5", "reach --model m.urdf --task f=1,2,3"],
           "--trials": ["fig5", "fig10", "sweep", "fusion"], "--jobs": ["fig5", "fig10", "fusion"]}


@FUZZ
@given(option=st.sampled_from(sorted(BOUNDED)), data=st.data(), value=numbers)
def test_a_bounded_option_takes_only_values_within_its_limit(option, data, value):
    command = data.draw(st.sampled_from(BOUNDED[option])).split()
    try:
        args = build_parser().parse_args([*command, f"{option}={value}"])
    except SystemExit as e:  # not a number of the option's type: argparse's one-line usage error
        assert e.code == 2
        return
    name = option.lstrip("-")
    number = getattr(args, name)
    try:
        positive(args, name)
    except CommandError as e:
        assert option in one_line(e)
        assert not (0 < number <= LIMITS[name])
        return
    assert 0 < number <= LIMITS[name] and math.isfinite(number)


@FUZZ
@given(width=st.integers(1, 2**31 - 1), height=st.integers(1, 2**31 - 1))
def test_an_image_is_refused_from_its_header_exactly_above_the_pixel_limit(width, height, tmp_path):
    from dexter_drake.app.image_files import image_size, load_image
    from dexter_drake.files import MAX_IMAGE_PIXELS

    path = tmp_path / "i.png"
    path.write_bytes(png_header(width, height))
    assert image_size(path) == (width, height)
    if width * height > MAX_IMAGE_PIXELS:
        with pytest.raises(CommandError, match=f"{width} x {height} pixels"):
            load_image(path)


@FUZZ
@given(data=st.binary(max_size=64))
def test_any_bytes_as_an_image_are_read_or_refused_in_one_line(data, tmp_path):
    from dexter_drake.app.image_files import load_image

    path = tmp_path / "i.png"
    path.write_bytes(b"\x89PNG\r\n\x1a\n" + data if data[:1] == b"\0" else data)
    with contextlib.suppress(CommandError):
        load_image(path)


# ---- would-be tracebacks and writes outside --out -------------------------------------------------

@FUZZ
@given(text=st.text(max_size=30))
def test_a_scheduler_address_is_taken_or_refused_never_crashes(text):
    try:
        assert scheduler_address(text) == text
    except argparse.ArgumentTypeError as e:
        one_line(e)
        return
    assert ":" in text


@FUZZ
@given(text=st.text(max_size=40))
def test_a_file_name_taken_stays_inside_out(text):
    out = Path(tempfile.gettempdir()) / "out"
    try:
        stem = file_stem(text, "--name")
    except CommandError as e:
        assert "--name" in one_line(e)
        return
    assert (out / f"{stem}.svg").resolve().parent == out.resolve()


@FUZZ
@given(text=st.text(st.characters(codec="ascii"), max_size=30))
def test_number_lists_and_text_lists_are_taken_or_refused_in_one_line(text):
    try:
        values = floats(text, "--q0")
        assert values and all(math.isfinite(v) for v in values)
    except CommandError as e:
        assert "--q0" in one_line(e)
    try:
        assert all(item.strip() for item in text_list(text).split(","))
    except argparse.ArgumentTypeError as e:
        one_line(e)


JOINT_TYPES = ("revolute", "prismatic", "continuous", "fixed", "floating", "planar", "screw", "")


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(edges=st.lists(st.tuples(st.integers(0, 4), st.integers(0, 4), st.sampled_from(JOINT_TYPES)),
                      max_size=6))
def test_any_link_graph_is_loaded_or_refused_in_one_line(edges, tmp_path):
    """Random joints among five links: trees, loops, a link its own parent, forests, unknown types."""
    from dexter_drake.robots.loading import RobotModelError, load_robot

    links = "".join(f"<link name='l{k}'/>" for k in range(5))
    joints = "".join(f"<joint name='j{k}' type='{kind}'><parent link='l{a}'/><child link='l{b}'/>"
                     f"<axis xyz='0 0 1'/><limit lower='-1' upper='1' effort='1' velocity='1'/></joint>"
                     for k, (a, b, kind) in enumerate(edges))
    path = tmp_path / "m.urdf"
    path.write_text(f"<robot name='r'>{links}{joints}</robot>")
    try:
        robot = load_robot(path)
    except RobotModelError as e:
        one_line(e)
        return
    assert robot.plant.is_finalized()


# ---- caches: anything planted is refused or is what the measurement gives ---------------------

@pytest.fixture
def cache_folder(tmp_path, monkeypatch):
    monkeypatch.setenv("DEXTER_DRAKE_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.delenv("DEXTER_DRAKE_NO_CACHE", raising=False)
    return tmp_path / "cache"


@FUZZ
@given(planted=json_values, frequency_class=st.sampled_from(["low", "medium", "high"]),
       with_key=st.booleans())
def test_a_planted_rho_record_never_changes_the_value(planted, frequency_class, with_key, cache_folder):
    from dexter_drake import cache
    from dexter_drake.dexter.read_reliability import check_rho
    from dexter_drake.perception.barcodes import candidates
    from dexter_drake.perception.decision import DEPTHS_M, F_PX

    truth = F_PX * candidates(frequency_class)[0].period_mm / 1000.0 / DEPTHS_M[4]

    def rho(frequency_class, max_error=0.1, trials=6, seed=0):
        return truth

    measured = cache.disk_cached(rho, check=check_rho)
    path = cache_folder / f"{cache.cache_key(rho, (frequency_class,), {})}.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    key = cache.key_record(rho, (frequency_class,), {})
    record = {"value": planted, **({"key": key} if with_key else {})}
    path.write_text(json.dumps(record))
    assert measured(frequency_class) == truth


@FUZZ
@given(field=st.sampled_from(["bias_px", "bias_cov_px", "width_bias_m", "sigma_width_bias_m",
                              "rms_error_px", "residual_rms_px", "noise_sigma_px", "poses_used",
                              "outliers"]),
       planted=json_values)
def test_a_calibration_with_any_field_replaced_is_refused_or_usable(field, planted):
    from dexter_drake.dexter import calibration

    good = {"bias_px": {"left_camera": [-0.1] * 4, "right_camera": [-0.2] * 4},
            "bias_cov_px": (0.01 * __import__("numpy").eye(8)).tolist(), "width_bias_m": -0.0005,
            "sigma_width_bias_m": 0.0002, "rms_error_px": 0.2, "residual_rms_px": 0.1,
            "noise_sigma_px": 0.05, "poses_used": 61, "outliers": 1}
    calibration.check_calibration(good)
    try:
        value = calibration.check_calibration({**good, field: planted})
    except (ValueError, TypeError, KeyError):  # what the cache treats as a record to measure again
        return
    fields = dict(value)  # taken: it builds the calibration the sensors use
    fields["bias_cov_px"] = __import__("numpy").array(fields["bias_cov_px"])
    calibration.DetectorCalibration(**fields).bias_cov_blocks()


@FUZZ
@given(data=st.one_of(st.binary(max_size=200), json_values.map(lambda v: json.dumps(v).encode())),
       seed=st.integers(0, 10**6))
def test_any_fusion_checkpoint_file_is_read_back_or_run_again(data, seed, tmp_path):
    from dexter_drake.experiments import fusion

    path = tmp_path / f"trial_{seed}.json"
    path.write_bytes(data)
    assert fusion.read_checkpoint(path, seed) is None
    trial = {"seed": seed, "failure": "", "stages": [], "held": True}
    fusion.write_checkpoint(path, trial)
    assert fusion.read_checkpoint(path, seed) == trial
    whole = path.read_bytes()
    cut = random.Random(seed).randrange(len(whole))
    path.write_bytes(whole[:cut])  # a kill while writing, a full disk
    assert fusion.read_checkpoint(path, seed) is None
    assert fusion.read_checkpoint(tmp_path / "absent.json", seed) is None


@FUZZ
@given(data=st.binary(max_size=300), flip=st.integers(0, 10**6))
def test_a_converted_mesh_is_used_only_as_written(data, flip, tmp_path, monkeypatch):
    import functools

    from dexter_drake.robots import loading

    monkeypatch.setenv("DEXTER_DRAKE_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.setattr(loading, "mesh_cache_dir", functools.cache(loading.mesh_cache_dir.__wrapped__))
    stl = tmp_path / "part.stl"
    stl.write_bytes(b"solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n"
                    b"vertex 0 1 0\nendloop\nendfacet\nendsolid t\n")
    obj = loading.stl_as_obj(stl)
    good = obj.read_bytes()
    obj.write_bytes(data)
    assert loading._verified(obj) == (data == good)
    altered = bytearray(good)
    altered[flip % len(altered)] ^= 1 + flip % 255
    obj.write_bytes(bytes(altered))
    assert not loading._verified(obj)
    assert loading.stl_as_obj(stl) == obj and obj.read_bytes() == good


@FUZZ
@given(text=st.text(max_size=12), option=st.sampled_from(["--pattern", "--candidates"]))
def test_inspect_pattern_and_candidates_are_taken_or_refused_at_parsing(text, option):
    """An empty --pattern or a --candidates with an empty item is refused (exit 2) when the
    arguments are parsed, before any work; any other text reaches the command as given."""
    empty = not text.strip() or (option == "--candidates" and not all(i.strip() for i in text.split(",")))
    err = io.StringIO()
    try:
        with contextlib.redirect_stderr(err):
            args = build_parser().parse_args(["inspect", f"{option}={text}"])
    except SystemExit as e:
        assert e.code == 2 and empty and len(err.getvalue().strip().splitlines()) == 1
        return
    assert not empty and getattr(args, option.lstrip("-")) == text


def test_every_refusal_goes_through_main_in_one_line(tmp_path):
    """A seeded draw of one bad value per class through `cli.main`, in a folder that must stay empty."""
    rng = random.Random(19)
    cases = [["hold", "--duration", rng.choice(["inf", "nan", "-1", "1e9"])],
             ["fig5", "--trials", str(rng.randint(10**5, 10**9))],
             ["fusion", "--jobs", str(rng.randint(10**4, 10**6))],
             ["sweep", "--scheduler", rng.choice(["host", "tcp://h:0", "h:70000"])],
             ["diagram", "--law", "R1", "--out", str(tmp_path / "d"), "--name",
              rng.choice(["../x", "/y", "a/b"])],
             ["inspect", rng.choice(["--pattern=", "--candidates=A,,B", "--candidates= "])]]
    for argv in cases:
        err = io.StringIO()
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
            code = main(argv)
        assert code == 2 and len(err.getvalue().strip().splitlines()) == 1, (argv, err.getvalue())
    assert list(tmp_path.iterdir()) == []


# ---- interruptions: a stop signal at a seeded moment ------------------------------------------------

FAKE_FUSION = '''
import time

def trial(job):
    """Trials 0 and 1 at once, every other one 60 s (a trial a stop must not wait for)."""
    seed, _ = job
    if seed % 100 >= 2:
        time.sleep(60)
    return {"seed": seed, "failure": "fake", "held": False, "stages": [], "wall_s": 0.0}
'''


@pytest.mark.skipif(os.name != "posix", reason="process groups and signals")
def test_a_stop_signal_at_a_seeded_moment_keeps_the_finished_trials(tmp_path):
    """`fusion --out` with two fast trials and four slow ones, stopped by SIGTERM or SIGHUP to the
    whole process group (workers included) a seeded moment after the fast ones are saved: one line,
    128 + the signal, the two trials kept (read back as this code's), no temporary file, no worker
    left, the stop within a second of the signal (docs/benchmarks.md, "Stopping a run")."""
    import signal
    import subprocess
    import sys
    import time

    rng = random.Random(1906)
    stop = rng.choice([signal.SIGTERM, signal.SIGHUP])
    (tmp_path / "fake_fusion.py").write_text(FAKE_FUSION)
    out = tmp_path / "out"
    script = ("import sys, fake_fusion, dexter_drake.experiments.fusion as f\n"
              "from dexter_drake.app.cli import main\n"
              "f.fusion_trial = fake_fusion.trial\n"
              f"sys.argv = ['dexter-drake', 'fusion', '--trials', '6', '--seed', '100', '--jobs', '2', "
              f"'--out', {str(out)!r}]\n"
              "sys.exit(main())\n")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(tmp_path), *sys.path])}
    process = subprocess.Popen([sys.executable, "-c", script], env=env, stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True, start_new_session=True)
    saved = out / "fusion_trials"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and len(list(saved.glob("trial_*.json"))) < 2:
        time.sleep(0.1)
    time.sleep(rng.uniform(0.2, 1.0))
    os.killpg(process.pid, stop)
    start = time.monotonic()
    _, err = process.communicate(timeout=30)
    elapsed = time.monotonic() - start
    lines = err.strip().splitlines()
    assert process.returncode == 128 + stop, err
    assert len(lines) == 1 and f"by {stop.name}" in lines[0] and "2 of 6 trials finished" in lines[0], err
    assert elapsed < 1.0, elapsed
    from dexter_drake.experiments.fusion import read_checkpoint

    assert sorted(p.name for p in saved.iterdir()) == ["trial_100.json", "trial_101.json"]
    assert all(read_checkpoint(saved / f"trial_{s}.json", s) for s in (100, 101))
    left = None
    for _ in range(30):
        left = subprocess.run(["ps", "-o", "pid=,stat=,args=", "-g", str(process.pid)], capture_output=True,
                              text=True).stdout.strip()
        if not left or all(" Z" in line for line in left.splitlines()):  # zombies are being reaped
            break
        time.sleep(0.1)
    assert not left or all(" Z" in line for line in left.splitlines()), left


# ---- partial sweep files, law files and law parameters: anything is taken or refused -------------

@FUZZ
@given(lines=st.lists(st.one_of(json_values.map(json.dumps), st.text(max_size=30)), max_size=5),
       cut=st.booleans())
def test_any_partial_sweep_file_is_read_or_refused_naming_a_line(lines, cut, tmp_path):
    """A header line then anything: rows that pass every field's check, or one line naming the
    line number; never another error."""
    from dexter_drake.app.commands.sweep import read_partial
    from dexter_drake.experiments.sweep import check_row

    path = tmp_path / "sweep.partial.jsonl"
    text = "\n".join([json.dumps({"sweep": {"seed": 0}}), *lines]) + ("" if cut else "\n")
    path.write_text(text)
    try:
        header, rows = read_partial(path)
    except CommandError as e:
        assert "line " in one_line(e)
        return
    assert header is not None and all(check_row(row) is row for row in rows)


@FUZZ
@given(data=st.one_of(st.binary(max_size=120), st.text(max_size=120).map(str.encode)))
def test_any_bytes_as_a_law_file_are_loaded_or_refused_in_one_line(data, tmp_path):
    from dexter_drake.control.law.file import LawFileError, load_law_file

    path = tmp_path / "law.yaml"
    path.write_bytes(data)
    try:
        load_law_file(path)
    except LawFileError as e:
        one_line(e)


@FUZZ
@given(key=st.sampled_from(["gain", "max_speed", "kr", "length", "max_rate", "weight", "damping"]),
       level=st.sampled_from(["pos", "pose", "orient", "kc", "rom"]),
       value=st.one_of(st.floats(), st.floats(-10, 1e7), st.tuples(st.floats())))
def test_any_law_parameter_is_taken_in_range_or_refused_in_one_line(key, level, value):
    """A parameter a reach level takes is taken only finite, positive (damping: not negative) and
    at most `MAX_PARAMETER` (so no product overflows); anything else is one line naming it."""
    from dexter_drake.control.law.language import LawError
    from dexter_drake.control.law.registry import MAX_PARAMETER
    from dexter_drake.control.loop.reach import REACH_PRIMITIVES

    try:
        REACH_PRIMITIVES.check_parameters(level, {key: value})
    except LawError as e:
        assert key in one_line(e)
        return
    values = value if isinstance(value, tuple) else (value,)
    assert all(0 <= v <= MAX_PARAMETER and (v > 0 or key == "damping") for v in values)
