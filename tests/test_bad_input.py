"""Bad input, tried with many values: every case is refused through `cli.main` with exit code 2 and
one line on stderr naming the field or option, before any work starts and with nothing written.

No case simulates anything: each refusal happens before a station is built.
"""

from __future__ import annotations

import contextlib
import errno
import io
import math
import os
import tempfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from dexter_drake.app.cli import main
from dexter_drake.app.commands.common import (
    MAX_DURATION_S,
    MAX_JOBS,
    MAX_TRIALS,
    CommandError,
    write_all,
)
from dexter_drake.dexter.scenario import (
    BOX_SIZE,
    PLACEMENT_LIMITS,
    SMALL_OBJECT_SIZE,
    TABLE_TOP_Z,
    Scenario,
    ScenarioError,
)
from dexter_drake.dexter.workspace import REQUIRED

FAST = settings(max_examples=15, deadline=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
BOX_REST_Z = TABLE_TOP_Z + BOX_SIZE[2] / 2


def refused(argv: list[str], names: str | tuple[str, ...], files: dict[str, str] | None = None) -> str:
    """Run `argv` in a fresh folder (holding `files`, name → text); assert exit 2, one line on
    stderr naming one of `names`, and that the folder holds nothing new. The line."""
    names = (names,) if isinstance(names, str) else names
    with tempfile.TemporaryDirectory() as folder:
        root = Path(folder)
        for name, text in (files or {}).items():
            (root / name).write_text(text)
        before = sorted(p.relative_to(root) for p in root.rglob("*"))
        err = io.StringIO()
        cwd = os.getcwd()
        os.chdir(root)
        try:
            with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
                code = main([a.replace("{dir}", folder) for a in argv])
        finally:
            os.chdir(cwd)
        after = sorted(p.relative_to(root) for p in root.rglob("*"))
    lines = err.getvalue().strip().splitlines()
    assert code == 2, (argv, lines)
    assert len(lines) == 1, (argv, lines)
    assert any(n in lines[0] for n in names), (argv, lines[0])
    assert after == before, (argv, after)
    return lines[0]


def scenario_text(**fields) -> str:
    return "".join(f"{k}: {v}\n" for k, v in fields.items())


# ---- impossible scenarios -------------------------------------------------------------------

far = st.one_of(st.floats(1.5, 1e308), st.floats(-1e308, -0.5))


@FAST
@given(x=far, y=st.floats(-1e308, 1e308), command=st.sampled_from(["hold", "inspect"]))
def test_a_box_far_away_is_refused(x, y, command):
    line = refused([command, "--scenario", "s.yaml"], "box_position",
                   {"s.yaml": scenario_text(box_position=[x, y, BOX_REST_Z])})
    assert "off the table top" in line or "robot's base" in line


@FAST
@given(z=st.one_of(st.floats(-1e6, BOX_REST_Z - 0.011), st.floats(BOX_REST_Z + 0.011, 1e6)))
def test_a_box_under_inside_or_above_the_table_top_is_refused(z):
    line = refused(["hold", "--scenario", "s.yaml"], "box_position",
                   {"s.yaml": scenario_text(box_position=[0.65, 0.0, z])})
    assert "table top" in line or "in the air" in line


@FAST
@given(x=st.floats(PLACEMENT_LIMITS.robot_base_x[0], PLACEMENT_LIMITS.robot_base_x[1]),
       y=st.floats(PLACEMENT_LIMITS.robot_base_y[0], PLACEMENT_LIMITS.robot_base_y[1]),
       yaw=st.floats(-math.pi, math.pi))
def test_a_box_inside_the_robot_is_refused(x, y, yaw):
    line = refused(["hold", "--scenario", "s.yaml"], "box_position",
                   {"s.yaml": scenario_text(box_position=[x, y, BOX_REST_Z], box_yaw=yaw)})
    assert "robot's base" in line


@FAST
@given(edge=st.sampled_from(["x0", "x1", "y0", "y1"]), overhang=st.floats(0.001, 0.5),
       yaw=st.floats(-math.pi, math.pi))
def test_an_object_hanging_over_the_table_edge_is_refused(edge, overhang, yaw):
    """The small object's footprint reaching at least `overhang` m past an edge of the table top
    (unyawed it reaches exactly that far; turned, farther)."""
    (x0, x1), (y0, y1) = PLACEMENT_LIMITS.table_x, PLACEMENT_LIMITS.table_y
    half = SMALL_OBJECT_SIZE[0] / 2
    x, y = {"x0": (x0 + half - overhang, 0.3), "x1": (x1 - half + overhang, 0.3),
            "y0": (0.75, y0 + half - overhang), "y1": (0.75, y1 - half + overhang)}[edge]
    refused(["hold", "--scenario", "s.yaml"], "small_object_position",
            {"s.yaml": scenario_text(box="false", small_object="true",
                                     small_object_position=[x, y, TABLE_TOP_Z + 0.035],
                                     small_object_yaw=yaw)})


@FAST
@given(field=st.sampled_from(["box_position", "small_object_position"]), i=st.integers(0, 2),
       bad=st.sampled_from([".inf", "-.inf", ".nan"]))
def test_a_non_finite_position_is_refused(field, i, bad):
    position = ["0.65", "0.0", "0.8"] if field == "box_position" else ["0.41", "0.25", "0.735"]
    position[i] = bad
    refused(["hold", "--scenario", "s.yaml"], field,
            {"s.yaml": f"small_object: true\n{field}: [{', '.join(position)}]\n"})


LIST_FIELDS = ("barcode_candidates", "box_position", "small_object_position", "left_arm_q", "right_arm_q",
               "head_q")


@FAST
@given(field=st.sampled_from(LIST_FIELDS), value=st.sampled_from(["GRUPEN", "0.65", "3", "true", "{a: 1}"]))
def test_a_text_or_number_where_a_list_belongs_is_refused(field, value):
    """`barcode_candidates: GRUPEN` would otherwise be six one-letter candidates."""
    line = refused(["hold", "--scenario", "s.yaml"], field, {"s.yaml": f"{field}: {value}\n"})
    assert "must be a list" in line


@FAST
@given(joint=st.integers(0, 1), outside=st.floats(1e-6, 1e6), below=st.booleans())
def test_a_head_posture_outside_its_joint_limits_is_refused(joint, outside, below):
    from dexter_drake.dexter.scenario import HEAD_ON_TABLE, HEAD_Q_MAX, HEAD_Q_MIN

    head = list(HEAD_ON_TABLE)
    head[joint] = HEAD_Q_MIN[joint] - outside if below else HEAD_Q_MAX[joint] + outside
    line = refused(["hold", "--scenario", "s.yaml"], "head_q", {"s.yaml": scenario_text(head_q=head)})
    assert ("pan", "tilt")[joint] in line


def test_the_head_limits_are_the_models():
    import re

    from dexter_drake.dexter.paths import MODELS_DIR
    from dexter_drake.dexter.scenario import HEAD_Q_MAX, HEAD_Q_MIN

    text = (MODELS_DIR / "head.sdf").read_text()
    for k, name in enumerate(("pan", "tilt")):
        found = re.search(rf'<joint name="{name}".*?<lower>(.*?)</lower><upper>(.*?)</upper>', text, re.S)
        assert (float(found[1]), float(found[2])) == (HEAD_Q_MIN[k], HEAD_Q_MAX[k])


@FAST
@given(distance=st.floats(0.0, 0.3), direction=st.floats(-math.pi, math.pi),
       box_yaw=st.floats(-0.4, 0.4), cube_yaw=st.floats(-math.pi, math.pi))
def test_the_small_object_inside_the_box_is_refused(distance, direction, box_yaw, cube_yaw):
    """The cube's centre `distance` from the box's: refused where their footprints must overlap
    (closer than their inscribed half-sizes add up to), taken where they cannot (farther than
    their circumscribed radii add up to)."""
    box = [0.65, 0.0, BOX_REST_Z]
    cube = [0.65 + distance * math.cos(direction), distance * math.sin(direction),
            TABLE_TOP_Z + SMALL_OBJECT_SIZE[2] / 2]
    scenario = Scenario(box_position=box, box_yaw=box_yaw, small_object=True, small_object_position=cube,
                        small_object_yaw=cube_yaw)
    inscribed = min(BOX_SIZE[:2]) / 2 + SMALL_OBJECT_SIZE[0] / 2
    circumscribed = math.hypot(*BOX_SIZE[:2]) / 2 + math.hypot(*SMALL_OBJECT_SIZE[:2]) / 2
    if distance < inscribed:
        with pytest.raises(ScenarioError, match="inside the box"):
            scenario.validate()
    elif distance > circumscribed:
        try:
            scenario.validate()
        except ScenarioError as e:
            assert "inside the box" not in str(e)


@pytest.mark.parametrize("field,value", [("seed", True), ("seed", 1.5), ("box", 1), ("box_yaw", "0.1"),
                                         ("barcode", 5), ("barcode_candidates", "GRUPEN"),
                                         ("head_q", [0.0, "x"]), ("box_mass_kg", False)])
def test_a_scenario_value_of_another_type_is_refused(field, value):
    with pytest.raises(ScenarioError, match=field):
        Scenario(**{field: value}).validate()


def test_a_shipped_scenario_is_found_by_name():
    from dexter_drake.dexter.scenario import load_scenario, shipped_scenarios

    for name, path in shipped_scenarios().items():
        assert load_scenario(name) == load_scenario(f"{name}.yaml") == load_scenario(path)
    line = refused(["hold", "--scenario", "no_such_one"], "no_such_one")
    assert "yawed_box" in line


@settings(max_examples=60, deadline=None)
@given(x=st.floats(*REQUIRED.x), y=st.floats(*REQUIRED.y), yaw=st.floats(*REQUIRED.yaw))
def test_every_placement_in_the_required_region_is_valid(x, y, yaw):
    """The seeded draws (`inspect --seed`, `sweep`, `fig5`) come from this region: all valid."""
    Scenario(box_position=[x, y, BOX_REST_Z], box_yaw=yaw).validate()


def test_the_default_scenarios_are_valid():
    Scenario().validate()
    Scenario(small_object=True).validate()


# ---- unbounded work -------------------------------------------------------------------------

durations = st.one_of(st.sampled_from(["inf", "-inf", "nan", "0", "-1", "1e308"]),
                      st.floats(MAX_DURATION_S * 1.0001, 1e300).map(repr))


@FAST
@given(command=st.sampled_from([["hold"], ["fig4", "--out", "o"], ["fig5"],
                                ["reach", "--model", "m.urdf", "--task", "f=1,2,3"]]),
       duration=durations)
def test_an_unbounded_duration_is_refused(command, duration):
    refused([*command, "--duration", duration], "--duration")


@FAST
@given(command=st.sampled_from(["fig5", "fig10", "sweep", "fusion"]),
       option=st.sampled_from(["--trials", "--jobs"]), data=st.data())
def test_too_many_trials_or_jobs_are_refused(command, option, data):
    limit = MAX_TRIALS if option == "--trials" else MAX_JOBS
    value = data.draw(st.one_of(st.integers(limit + 1, 10**12), st.integers(-10**6, 0)))
    argv = [command, option, str(value), "--out", "o"]
    refused(argv, option)


@FAST
@given(option=st.sampled_from(["--pattern", "--candidates"]),
       value=st.sampled_from(["", " ", ",", "A,,B", "A,", ",B"]))
def test_an_empty_pattern_or_candidate_is_refused(option, value):
    if option == "--pattern" and value.strip():
        value = " " * len(value)
    refused(["inspect", option, value, "--out", "o"], option)


# ---- would-be tracebacks and writes outside --out ----------------------------------------------

@FAST
@given(command=st.sampled_from(["fig5", "fig10", "sweep", "fusion"]),
       address=st.one_of(st.sampled_from(["notanaddress", "tcp://x", "tcp://host:99999", "", ":1",
                                          "http://h:1", "tcp:/h:1"]),
                         st.text(st.characters(codec="ascii", exclude_characters=":"), max_size=12)))
def test_a_malformed_scheduler_address_is_refused(command, address):
    refused([command, "--scheduler", address, "--out", "o"], "--scheduler")


@FAST
@given(name=st.one_of(st.sampled_from(["sub/deeper", "../escaped", "/abs/path", "..", ".", "",
                                       "a\\b", "x" * 300]),
                      st.builds(lambda a, b: f"{a}/{b}", st.text(max_size=5), st.text(max_size=5))))
def test_a_diagram_name_with_a_folder_is_refused(name):
    refused(["diagram", "--law", "R1", "--out", "{dir}/d", "--name", name], "--name")


@FAST
@given(sub=st.sampled_from(["", "/sub", "/sub/deeper"]))
def test_reach_out_on_a_file_is_refused_before_the_run(sub):
    refused(["reach", "--model", "m.urdf", "--task", "f=1,2,3", "--out", f"a_file{sub}"], "--out",
            {"a_file": "", "m.urdf": "<robot name='r'><link name='f'/></robot>"})


@pytest.mark.skipif(os.name != "posix" or os.geteuid() == 0, reason="root may write anywhere")
def test_reach_out_in_a_read_only_folder_is_refused_before_the_run(tmp_path):
    folder = tmp_path / "read_only"
    folder.mkdir()
    folder.chmod(0o555)
    try:
        for out in (folder, folder / "sub"):
            refused(["reach", "--model", "m.urdf", "--task", "f=1,2,3", "--out", str(out)], "--out")
    finally:
        folder.chmod(0o755)


def test_reach_out_refused_where_the_folder_is_not_writable(tmp_path, monkeypatch):
    """As the read-only test above, for any user (root included): the check asks os.access."""
    folder = tmp_path / "locked"
    folder.mkdir()
    real_access = os.access
    monkeypatch.setattr(os, "access", lambda p, mode, **kw: Path(p) != folder and real_access(p, mode))
    for out in (folder, folder / "sub"):
        line = refused(["reach", "--model", "m.urdf", "--task", "f=1,2,3", "--out", str(out)], "--out")
        assert "not writable" in line
    assert list(folder.iterdir()) == []


# ---- images too large, loops, full disks ---------------------------------------------------------

def png_chunk(kind: bytes, data: bytes, crc: int | None = None) -> bytes:
    """One PNG chunk, with its CRC (or `crc`, a wrong one)."""
    import struct
    import zlib

    crc = zlib.crc32(kind + data) & 0xFFFFFFFF if crc is None else crc
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", crc)


def png_file(width: int, height: int, *chunks: bytes, colour: int = 2) -> bytes:
    """A PNG whose header says width × height (8 bits, colour type `colour`: 2 RGB, 0 grey) with
    the chunks `chunks` between it and IEND."""
    import struct

    ihdr = png_chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, colour, 0, 0, 0))
    return b"\x89PNG\r\n\x1a\n" + ihdr + b"".join(chunks) + png_chunk(b"IEND", b"")


def png_header(width: int, height: int) -> bytes:
    """A PNG whose header says width × height (RGB) and whose pixels are a few bytes: what `read`
    must refuse from the header alone, before decoding gigabytes."""
    import zlib

    return png_file(width, height, png_chunk(b"IDAT", zlib.compress(b"\0" * 64)))


@FAST
@given(width=st.integers(1, 2**31 - 1), data=st.data())
def test_an_image_too_large_to_decode_is_refused_from_its_header(width, data, tmp_path):
    from dexter_drake.files import MAX_IMAGE_PIXELS

    height = data.draw(st.integers(MAX_IMAGE_PIXELS // width + 1, 2**31 - 1))
    image = tmp_path / "huge.png"
    image.write_bytes(png_header(width, height))
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        code = main(["read", str(image)])
    (line,) = err.getvalue().strip().splitlines()
    assert code == 2 and f"{width} x {height} pixels" in line


@FAST
@given(width=st.integers(8193, 60000), height=st.integers(8193, 60000),
       bad=st.sampled_from([b"tEXt", b"zTXt", b"iCCP", b"pHYs"]))
def test_a_damaged_chunk_does_not_hide_an_image_too_large(width, height, bad, tmp_path):
    """A PNG whose header says more than 8192 x 8192 pixels with an ancillary chunk of wrong CRC
    (which Pillow's header parser rejects, so that it gives no size): refused from the IHDR chunk
    in one line, in well under a second of CPU, never decoded."""
    import time

    image = tmp_path / "huge.png"
    image.write_bytes(png_file(width, height, png_chunk(bad, b"k\0v", crc=0), png_chunk(b"IDAT", b"\0" * 64)))
    err = io.StringIO()
    start = time.process_time()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        code = main(["read", str(image)])
    assert time.process_time() - start < 1.0
    (line,) = err.getvalue().strip().splitlines()
    assert code == 2 and f"{width} x {height} pixels" in line


@pytest.mark.parametrize("header", [b"\x89PNG\r\n\x1a\n" + b"\0" * 30, b"\xff\xd8\xff\xda" + b"\0" * 30,
                                    b"GIF89a", b"BM" + b"\xff" * 30, b"not an image"])
def test_an_image_whose_header_gives_no_size_is_refused(header, tmp_path):
    image = tmp_path / "odd.png"
    image.write_bytes(header)
    line = refused(["read", str(image)], "header gives")
    assert str(image) in line


def encoded(suffix: str, seed: int = 0) -> bytes:
    import cv2
    import numpy as np

    pixels = np.random.default_rng(seed).integers(0, 255, (48, 64, 3), dtype=np.uint8)
    return cv2.imencode(suffix, pixels)[1].tobytes()


@FAST
@given(suffix=st.sampled_from([".png", ".jpg"]), fraction=st.floats(0.05, 0.97))
def test_a_truncated_image_is_refused_in_one_line(suffix, fraction, tmp_path, capfd):
    """A PNG or JPEG cut at any point past its header (a download stopped, a full disk): one line,
    exit 2, and nothing from the codecs on the process's stderr (file descriptor 2)."""
    whole = encoded(suffix)
    image = tmp_path / f"cut{suffix}"
    image.write_bytes(whole[:max(40, int(len(whole) * fraction))])
    capfd.readouterr()
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        code = main(["read", str(image)])
    lines = err.getvalue().strip().splitlines()
    assert code == 2 and len(lines) == 1 and ("cut short" in lines[0] or "header gives" in lines[0]), lines
    assert capfd.readouterr().err == ""


def test_codec_messages_stay_off_stderr(tmp_path, capfd):
    """A whole JPEG with damaged entropy-coded bytes: libjpeg says "Corrupt JPEG data" on stderr
    when OpenCV decodes it; `load_image` keeps that off file descriptor 2."""
    from dexter_drake.app.image_files import load_image

    data = bytearray(encoded(".jpg", seed=3))
    scan = data.find(b"\xff\xda")
    data[scan + 40:scan + 44] = b"\xff\x00\xff\xd0"  # a restart marker where none belongs
    image = tmp_path / "damaged.jpg"
    image.write_bytes(bytes(data))
    capfd.readouterr()
    with contextlib.suppress(CommandError):
        load_image(image)
    assert capfd.readouterr().err == ""


def test_read_of_many_images_decodes_one_at_a_time(tmp_path, monkeypatch):
    """Every file is checked first (a bad last one is refused before any is decoded); then each
    image is decoded only when the one before it has been read."""
    from dexter_drake.app import image_files

    paths = []
    for k in range(3):
        paths.append(tmp_path / f"i{k}.png")
        paths[-1].write_bytes(encoded(".png", seed=k))
    decoded = []
    real = image_files.load_image
    monkeypatch.setattr(image_files, "load_image", lambda path: decoded.append(path.name) or real(path))
    images = image_files.checked_images(paths)
    assert decoded == []
    assert next(images).shape == (48, 64, 3) and decoded == ["i0.png"]
    assert [i.shape for i in images] == [(48, 64, 3)] * 2 and decoded == ["i0.png", "i1.png", "i2.png"]
    (tmp_path / "bad.png").write_bytes(b"\x89PNG\r\n\x1a\n")
    decoded.clear()
    with pytest.raises(CommandError, match="bad.png"):
        image_files.checked_images([*paths, tmp_path / "bad.png"])
    assert decoded == []


@pytest.mark.skipif(os.name != "posix", reason="a subprocess's environment")
def test_opencv_gets_the_pixel_limit_before_it_is_imported(tmp_path):
    """A valid 8200 x 8200 grey PNG (67 M pixels, more than 8192²): cv2 imported after the package
    refuses to decode it (OPENCV_IO_MAX_IMAGE_PIXELS, set by dexter_drake's __init__); cv2 imported
    alone, as a negative control, decodes it."""
    import subprocess
    import sys
    import zlib

    side = 8200
    rows = (b"\0" + b"\0" * side) * side
    image = tmp_path / "big.png"
    image.write_bytes(png_file(side, side, png_chunk(b"IDAT", zlib.compress(rows, 1)), colour=0))
    del rows
    probe = ("import cv2\ntry:\n    print(cv2.imread(" + repr(str(image)) + ", cv2.IMREAD_GRAYSCALE).shape)\n"
             "except cv2.error as e:\n    print('CV_IO_MAX_IMAGE_PIXELS' in str(e))\n")
    env = {k: v for k, v in os.environ.items() if k != "OPENCV_IO_MAX_IMAGE_PIXELS"}
    env["PYTHONPATH"] = os.pathsep.join(sys.path)
    for first, refuses in (("import dexter_drake.app.commands.read\n", "True"), ("", f"({side}, {side})")):
        run = subprocess.run([sys.executable, "-c", first + probe], env=env, capture_output=True, text=True)
        assert run.stdout.strip() == refuses, (first, run.stdout, run.stderr)


LINK = "<link name='{}'/>"
JOINT = ("<joint name='{}' type='revolute'><parent link='{}'/><child link='{}'/><axis xyz='0 0 1'/>"
         "<limit lower='-1' upper='1' effort='1' velocity='1'/></joint>")


@settings(max_examples=6, deadline=None)
@given(n=st.integers(2, 5), data=st.data())
def test_a_kinematic_loop_is_one_line(n, data):
    """A chain base → l1 → … → l(n) and one more joint from a link back to an earlier one (a loop
    with a root) or from the last link to base (every link a child: no root at all). A second joint
    between two links already joined is Drake's parser's one-line error; any other loop ours."""
    links = ["base"] + [f"l{k}" for k in range(1, n + 1)]
    joints = [JOINT.format(f"j{k}", links[k - 1], links[k]) for k in range(1, n + 1)]
    a = data.draw(st.integers(0, n - 1))
    b = data.draw(st.integers(a + 1, n))
    joints.append(JOINT.format("closing", links[a], links[b]) if data.draw(st.booleans())
                  else JOINT.format("closing", links[b], links[a]))
    text = "<robot name='r'>" + "".join(map(LINK.format, links)) + "".join(joints) + "</robot>"
    line = refused(["reach", "--model", "m.urdf", "--task", "l1=0.1,0,0", "--law", "pos"],
                   ("kinematic loop", "is not allowed"), {"m.urdf": text})
    assert "'closing'" in line


@FAST
@given(failing=st.integers(0, 2), written=st.integers(0, 4096),
       cause=st.sampled_from([errno.ENOSPC, errno.EDQUOT, errno.EROFS, errno.EIO]))
def test_a_full_disk_leaves_nothing_half_written(failing, written, cause, tmp_path_factory):
    """`write_all`, which `reach --out` and the figure commands write through: the writer of file
    `failing` writes `written` bytes and fails as a full disk does; nothing is left in --out, the
    folder is removed if the run created it, and the error is one line."""
    out = tmp_path_factory.mktemp("out")

    def writer(k):
        def write(path):
            path.write_bytes(b"x" * (written if k == failing else 100))
            if k == failing:
                raise OSError(cause, os.strerror(cause))
        return write

    with pytest.raises(CommandError, match=os.strerror(cause)) as raised:
        write_all(out, {f"f{k}.bin": writer(k) for k in range(3)}, created=True)
    assert "\n" not in str(raised.value)
    assert not out.exists()
    kept = tmp_path_factory.mktemp("kept")
    (kept / "f0.bin").write_text("an earlier run's")
    with pytest.raises(CommandError):
        write_all(kept, {f"f{k}.bin": writer(k) for k in range(3)})
    assert [p.name for p in kept.iterdir()] == ["f0.bin"]
    assert (kept / "f0.bin").read_text() == "an earlier run's"


def test_write_all_renames_every_file_into_place(tmp_path):
    paths = write_all(tmp_path, {"a.json": lambda p: p.write_text("1"), "b.txt": lambda p: p.write_text("2")})
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.json", "b.txt"] == [p.name for p in paths]


# ---- links planted in --out ------------------------------------------------------------------------

WRITES = {  # command line (with --out) → every file it writes into --out
    "diagram --law R1 --name d": ("d.dot", "d.svg"),
    "fig2": ("fig2.png",),
    "fig4": ("fig4.png",),
    "fig5 --trials 1": ("fig5.png", "fig5.json"),
    "fig6": ("fig6.png", "fig6.json"),
    "fig10 --trials 1": ("fig10.png", "fig10.json"),
    "fusion --trials 1": ("fusion.png", "fusion.json", "fusion_trials"),
    "sweep --trials 1": ("sweep.json", "sweep_map.png", "failure_reasons.md", "sweep.partial.jsonl",
                         ".dexter-drake.lock"),
    "inspect --no-playback": ("report.json", "playback.html", "conditioning.png", ".dexter-drake.lock"),
    "reach --model m.urdf --task f=1,2,3": ("reach.json", "playback.html", "reach.png"),
}


@pytest.mark.skipif(os.name != "posix", reason="symbolic links and FIFOs")
@pytest.mark.parametrize("planted", ["link", "dangling link", "FIFO"])
@pytest.mark.parametrize("command,name", [(c, n) for c, names in WRITES.items() for n in names])
def test_a_link_planted_in_out_is_never_written_through(command, name, planted, tmp_path):
    """A symbolic link (to a file of the user's, or to none: a write through it would create one)
    or a FIFO planted in --out where the command writes: refused in one line, exit 2, before any
    work; the file linked to untouched, --out as it was."""
    precious = tmp_path / "precious.txt"
    precious.write_text("mine")
    out = tmp_path / "out"
    out.mkdir()
    target = tmp_path / "absent.txt" if planted == "dangling link" else precious
    if planted == "FIFO":
        os.mkfifo(out / name)
    else:
        (out / name).symlink_to(target)
    (tmp_path / "m.urdf").write_text("<robot name='r'><link name='f'/></robot>")
    err = io.StringIO()
    cwd = os.getcwd()
    os.chdir(tmp_path)
    try:
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
            code = main([*command.split(), "--out", str(out)])
    finally:
        os.chdir(cwd)
    lines = err.getvalue().strip().splitlines()
    assert code == 2 and len(lines) == 1, lines
    assert name in lines[0] and ("symbolic link" in lines[0] or "a FIFO" in lines[0]), lines[0]
    assert precious.read_text() == "mine" and not (tmp_path / "absent.txt").exists()
    assert [p.name for p in out.iterdir()] == [name]


def test_a_stale_lock_file_is_replaced_not_truncated(tmp_path):
    """A lock file left by a killed run (a regular file nobody holds) is removed and created anew:
    a hard link to it elsewhere keeps its contents (the file is never opened for writing)."""
    from dexter_drake.app.commands.common import LOCK_NAME, out_lock

    lock = tmp_path / LOCK_NAME
    lock.write_text("999999 sweep\n")
    kept = tmp_path / "kept"
    os.link(lock, kept)
    with out_lock(tmp_path, "inspect") as path:
        assert path.read_text() == f"{os.getpid()} inspect\n"
        assert not os.path.samestat(os.stat(path), os.stat(kept))
    assert kept.read_text() == "999999 sweep\n" and not lock.exists()


# ---- files read with a bound: regular files only ------------------------------------------------

READS = {  # a command line reading the file F → what it calls it
    "hold --scenario F.yaml": "scenario",
    "reach --model F.urdf --task a=1,2,3": "model file",
    "read F.png": "image",
}


@contextlib.contextmanager
def at_most(seconds: int):
    """Fail, rather than hang the suite, where the block blocks (a FIFO opened for reading)."""
    import signal

    def hung(signum, frame):
        raise AssertionError(f"still running after {seconds} s")

    previous = signal.signal(signal.SIGALRM, hung)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)


def plant(path: Path, kind: str) -> None:
    if kind == "FIFO":
        os.mkfifo(path)
    elif kind == "link to /dev/zero":  # a character device
        path.symlink_to("/dev/zero")
    elif kind == "directory":
        path.mkdir()
    else:  # larger than any bound
        with open(path, "wb") as f:
            f.truncate(300 << 20)  # sparse: no disk used


@pytest.mark.skipif(os.name != "posix", reason="FIFOs and /dev/zero")
@pytest.mark.parametrize("kind", ["FIFO", "link to /dev/zero", "directory", "huge"])
@pytest.mark.parametrize("command", sorted(READS))
def test_a_file_given_that_is_no_regular_file_or_too_large_is_refused_at_once(command, kind, tmp_path):
    """A FIFO (an open would block for ever), a link to /dev/zero (a read would fill the memory), a
    directory or a 300 MB file where a command reads a scenario, a model or an image: one line,
    exit 2, within seconds."""
    argv = command.replace("F", str(tmp_path / "f")).split()
    plant(Path(next(a for a in argv if a.startswith(str(tmp_path)))), kind)
    with at_most(20):
        line = refused(argv,
                       ("not a regular file", "larger than"))
    said = {"FIFO": "a FIFO", "link to /dev/zero": "a character device", "directory": "a directory",
            "huge": "larger than"}[kind]
    assert READS[command] in line and said in line, line


@pytest.mark.skipif(os.name != "posix", reason="FIFOs and /dev/zero")
@pytest.mark.parametrize("kind", ["FIFO", "link to /dev/zero", "huge"])
def test_a_cache_record_or_saved_trial_that_is_no_regular_file_is_measured_again(kind, tmp_path, monkeypatch):
    from dexter_drake import cache
    from dexter_drake.experiments import fusion

    monkeypatch.setenv("DEXTER_DRAKE_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.delenv("DEXTER_DRAKE_NO_CACHE", raising=False)

    def rho(frequency_class):
        return 2.5

    measured = cache.disk_cached(rho)
    (tmp_path / "cache").mkdir()
    plant(tmp_path / "cache" / f"{cache.cache_key(rho, ('low',), {})}.json", kind)
    plant(tmp_path / "trial_3.json", kind)
    with at_most(20):
        assert measured("low") == 2.5
        assert fusion.read_checkpoint(tmp_path / "trial_3.json", 3) is None


# ---- law parameters and clearances out of range -------------------------------------------------

INERTIA = ("<inertial><mass value='1'/><inertia ixx='0.01' iyy='0.01' izz='0.01' ixy='0' ixz='0' "
           "iyz='0'/></inertial>")
# base (a 10 cm box) → j1 → l1 → j2 → l2 (a 5 cm box whose bottom starts 0.175 m above the base's
# top): base and l2 are the one collision pair (Drake leaves out the pairs of joined links).
ARM = ("<robot name='r'><link name='base'><collision><geometry><box size='0.1 0.1 0.1'/></geometry>"
       f"</collision></link><link name='l1'>{INERTIA}</link><link name='l2'>{INERTIA}<collision>"
       "<origin xyz='0 0 0.15'/><geometry><box size='0.05 0.05 0.05'/></geometry></collision></link>"
       "<joint name='j1' type='revolute'><parent link='base'/><child link='l1'/><origin xyz='0 0 0.1'/>"
       "<axis xyz='0 1 0'/><limit lower='-2' upper='2' effort='1' velocity='1'/></joint>"
       "<joint name='j2' type='revolute'><parent link='l1'/><child link='l2'/><axis xyz='1 0 0'/>"
       "<limit lower='-2' upper='2' effort='1' velocity='1'/></joint></robot>")
REACH = ["reach", "--model", "m.urdf", "--task", "l2=0.1,0,0.2", "--duration", "0.05", "--law", "rom <| pos"]


@FAST
@given(law=st.sampled_from(["rom <| pos(gain={})", "rom <| pos(max_speed={})", "rom <| kc(gain={}) <| pos",
                            "rom(gain={}) <| pos", "rom <| pos(damping={})",
                            "rom <| pos(weight=[{}, 1, 1])"]),
       value=st.floats(1e6 * 1.0001, 1e308))
def test_a_law_parameter_that_would_overflow_is_refused(law, value):
    """`pos(gain=1e300)` used to overflow to NaN with the arm never moving and exit 0."""
    line = refused([*REACH, "--law", law.format(repr(value))], "≤ 1e+06", {"m.urdf": ARM})
    assert "parameter" in line


@FAST
@given(distance=st.one_of(st.floats(1.0001, 1e308), st.sampled_from([1e308, 1.5])))
def test_a_min_distance_past_a_metre_is_refused(distance):
    refused([*REACH, "--composer", "qp", "--min-distance", repr(distance)], "--min-distance",
            {"m.urdf": ARM})


@settings(max_examples=8, deadline=None)
@given(clearance=st.floats(0.18, 1.0))
def test_a_clearance_that_ignores_every_pair_is_refused(clearance):
    """The two boxes start 0.175 m apart: a clearance beyond that would ignore their pair (as the
    model's own) and keep nothing apart; refused in one line. 0.01 m keeps the pair and runs."""
    line = refused([*REACH, "--composer", "qp", "--min-distance", repr(clearance)], "every collision pair",
                   {"m.urdf": ARM})
    assert "smaller clearance" in line


def test_a_clearance_that_keeps_a_pair_runs():
    with tempfile.TemporaryDirectory() as folder:
        (Path(folder) / "m.urdf").write_text(ARM)
        argv = [a.replace("m.urdf", str(Path(folder) / "m.urdf")) for a in REACH]
        with contextlib.redirect_stdout(io.StringIO()):
            assert main([*argv, "--composer", "qp", "--min-distance", "0.01"]) == 0


@pytest.mark.skipif(os.name != "posix", reason="FIFOs and /dev/zero")
@pytest.mark.parametrize("kind", ["binary", "FIFO", "link to /dev/zero", "huge"])
def test_a_law_file_that_is_no_text_file_is_refused_in_one_line(kind, tmp_path):
    """A binary .yml used to end in AttributeError (UnicodeDecodeError has no strerror)."""
    law = tmp_path / "law.yml"
    if kind == "binary":
        law.write_bytes(bytes(range(256)) * 4)
    else:
        plant(law, kind)
    (tmp_path / "m.urdf").write_text(ARM)
    with at_most(20):
        argv = [a.replace("m.urdf", str(tmp_path / "m.urdf")) for a in REACH]
        line = refused([*argv, "--law", str(law)], "law file")
    assert {"binary": "not UTF-8", "FIFO": "a FIFO", "link to /dev/zero": "a character device",
            "huge": "larger than"}[kind] in line


# ---- fusion checkpoints ------------------------------------------------------------------------

def test_a_fusion_checkpoint_cut_short_or_from_other_code_is_measured_again(tmp_path, monkeypatch, capsys):
    """Of three saved trials, the one cut short, the one from other code and the one of another
    seed under this seed's name are run again; only the whole one of this code is read back."""
    import json

    import dexter_drake.experiments.fusion as fusion

    calls = []

    def trial(job):
        seed, _ = job
        calls.append(seed)
        return {"seed": seed, "failure": f"fake {seed}", "held": False, "stages": [], "wall_s": 0.0}

    def inline(function, jobs, executor, label, progress, on_result):  # run_batch without a pool
        results = [function(job) for job in jobs]
        for i, result in enumerate(results):
            on_result(i, result)
        return results

    monkeypatch.setattr(fusion, "fusion_trial", trial)
    monkeypatch.setattr(fusion, "run_batch", inline)
    folder = tmp_path / "fusion_trials"
    report, _ = fusion.fusion(4, seed=10, jobs=1, progress=False, checkpoint=folder)
    assert calls == [10, 11, 12, 13] and sorted(p.name for p in folder.iterdir()) == [
        f"trial_{s}.json" for s in range(10, 14)]
    assert fusion.read_checkpoint(folder / "trial_12.json", 12)["failure"] == "fake 12"

    whole = (folder / "trial_11.json").read_text()
    (folder / "trial_11.json").write_text(whole[: len(whole) // 2])  # a kill while writing
    record = json.loads((folder / "trial_12.json").read_text())
    record["key"]["code"] = "0" * 64  # measured by other code
    (folder / "trial_12.json").write_text(json.dumps(record))
    (folder / "trial_13.json").write_text(whole)  # seed 11's trial under seed 13's name
    calls.clear()
    again, _ = fusion.fusion(4, seed=10, jobs=1, progress=True, checkpoint=folder)
    assert calls == [11, 12, 13]
    assert [t["failure"] for t in again["trials"]] == [f"fake {s}" for s in range(10, 14)]
    assert again == report
    err = capsys.readouterr().err
    assert "running again 3 saved trials" in err and len(err.strip().splitlines()) == 1
    for s in range(10, 14):
        assert fusion.read_checkpoint(folder / f"trial_{s}.json", s) is not None
    legacy = {"seed": 10, "failure": "old", "stages": []}  # a checkpoint of the format keyed by seed alone
    (folder / "trial_10.json").write_text(json.dumps(legacy))
    assert fusion.read_checkpoint(folder / "trial_10.json", 10) is None


def test_a_full_disk_during_a_batch_is_one_line_and_keeps_the_saved_trials(tmp_path, monkeypatch):
    """`fusion --out` and `sweep --out` on a disk that fills up while they run: exit 2, one line
    naming the cause, the trials saved before it whole (a later run reads them back)."""
    import dexter_drake.app.commands.sweep as sweep_command
    import dexter_drake.experiments.fusion as fusion
    import dexter_drake.experiments.sweep as sweep

    def inline(function, jobs, executor, label, progress, on_result):
        results = []
        for i, job in enumerate(jobs):
            results.append(function(job))
            on_result(i, results[-1])
        return results

    monkeypatch.setattr(fusion, "fusion_trial", lambda job: {"seed": job[0], "failure": "fake", "stages": []})
    monkeypatch.setattr(fusion, "run_batch", inline)
    real_write = fusion.write_checkpoint

    def disk_full(*args):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    def fills_after_the_first(path, trial):
        (real_write if trial["seed"] < 1 else disk_full)(path, trial)

    monkeypatch.setattr(fusion, "write_checkpoint", fills_after_the_first)

    def one_line_exit(argv):
        err = io.StringIO()
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
            code = main(argv)
        (line,) = err.getvalue().strip().splitlines()
        assert code == 2 and os.strerror(errno.ENOSPC) in line, line
        return line

    assert "cannot save trial 1" in one_line_exit(["fusion", "--trials", "3", "--jobs", "1", "--out",
                                                   str(tmp_path / "f")])
    saved = tmp_path / "f" / "fusion_trials"
    assert [p.name for p in saved.iterdir()] == ["trial_0.json"]
    assert fusion.read_checkpoint(saved / "trial_0.json", 0) is not None

    monkeypatch.setattr(sweep, "_trial_job", lambda plan: {"seed": plan["seed"]})
    monkeypatch.setattr(sweep_command, "write_lines", disk_full)
    one_line_exit(["sweep", "--trials", "2", "--jobs", "1", "--out", str(tmp_path / "s")])
    assert sorted(p.name for p in (tmp_path / "s").iterdir()) == []


# ---- interruptions, in this process ------------------------------------------------------------

STOPPABLE = {  # command line → (module, name) of the work it does, replaced by a stop
    "fig5": ("dexter_drake.experiments.fig5", "fig5"),
    "fig10": ("dexter_drake.experiments.fig10", "fig10"),
    "fusion": ("dexter_drake.experiments.fusion", "fusion"),
    "inspect --no-playback": ("dexter_drake.phases.inspection", "Inspection"),
    "hold": ("dexter_drake.experiments.hold", "hold_posture"),
}


@pytest.mark.parametrize("command", sorted(STOPPABLE))
@pytest.mark.parametrize("stop", ["SIGINT", "SIGTERM"])
def test_a_stopped_command_says_so_in_one_line_and_leaves_nothing(command, stop, tmp_path, monkeypatch):
    """Ctrl-C (KeyboardInterrupt) or a SIGTERM sent to this process while the command works: one
    line, exit 128 + the signal, no traceback, nothing in --out (no staging folder, no lock)."""
    import importlib
    import signal

    module, name = STOPPABLE[command]

    def stopped(*args, **kwargs):
        if stop == "SIGINT":
            raise KeyboardInterrupt
        os.kill(os.getpid(), signal.SIGTERM)  # the handler main installs raises KeyboardInterrupt
        raise AssertionError("SIGTERM did not stop the run")

    monkeypatch.setattr(importlib.import_module(module), name, stopped)
    out = tmp_path / "out"
    argv = command.split() + (["--out", str(out)] if command != "hold" else [])
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        code = main(argv)
    lines = [line for line in err.getvalue().strip().splitlines() if not line.startswith("[inspect]")]
    assert code == 128 + getattr(signal, stop), err.getvalue()
    assert len(lines) == 1 and "interrupted" in lines[0] and "Traceback" not in err.getvalue(), lines
    assert (stop == "SIGTERM") == ("by SIGTERM" in lines[0])
    assert not out.exists() or list(out.rglob("*")) == []
    assert getattr(signal.getsignal(signal.SIGTERM), "__name__", "") != "_interrupt"  # restored


@pytest.mark.skipif(os.name != "posix", reason="symbolic links")
def test_the_library_writers_replace_a_link_never_write_through_it(tmp_path):
    """Each writer of a file the package keeps (a saved trial, a cache record, a JSON result, a
    figure, a partial sweep file) at a path that is a planted link: the link is replaced by the
    file (or, appending, refused), the file it pointed to untouched."""
    import matplotlib.pyplot as plt

    from dexter_drake import cache
    from dexter_drake.app.commands.common import write_json_atomically
    from dexter_drake.app.commands.sweep import append_line, write_lines
    from dexter_drake.app.plots import save_atomically
    from dexter_drake.experiments.fusion import write_checkpoint
    from dexter_drake.files import FileRefusedError, write_atomically

    precious = tmp_path / "precious.txt"
    precious.write_text("mine")
    writers = {
        "trial_3.json": lambda p: write_checkpoint(p, {"seed": 3, "failure": "", "stages": []}),
        "record.json": lambda p: cache._write_record(p, {"value": 1.0}),
        "result.json": lambda p: write_json_atomically({"a": 1}, p),
        "figure.png": lambda p: save_atomically(plt.figure(), p),
        "partial.jsonl": lambda p: write_lines(p, [{"sweep": {}}]),
        "bytes.bin": lambda p: write_atomically(p, b"new"),
    }
    for name, write in writers.items():
        link = tmp_path / name
        link.symlink_to(precious)
        write(link)
        assert not link.is_symlink() and link.stat().st_size > 0, name
        assert precious.read_text() == "mine", name
    link = tmp_path / "appended.jsonl"
    link.symlink_to(precious)
    with pytest.raises(FileRefusedError, match="symbolic link"):
        append_line(link, {"seed": 1})
    assert precious.read_text() == "mine"
    plt.close("all")
