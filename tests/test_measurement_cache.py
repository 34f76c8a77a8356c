"""cache.disk_cached: ρ* kept on disk across processes, never read for other inputs; a record used
only when it holds its own key and a value in range (ρ*, the detector calibration); converted
meshes verified before use."""

from __future__ import annotations

import functools
import json

import pytest

from dexter_drake import cache as measurement_cache
from dexter_drake.cache import cache_dir, disk_cached


@pytest.fixture
def counted(tmp_path, monkeypatch):
    """A disk-cached function that counts its real evaluations, caching under tmp_path."""
    monkeypatch.setenv("DEXTER_DRAKE_CACHE_DIR", str(tmp_path))
    monkeypatch.delenv("DEXTER_DRAKE_NO_CACHE", raising=False)
    monkeypatch.setattr(measurement_cache, "SHIPPED_DIR", tmp_path / "shipped")
    calls = []

    def measure(name: str, scale: float = 1.0) -> float:
        calls.append((name, scale))
        return float("inf") if name == "never" else len(name) * scale + 0.1

    return disk_cached(measure), calls


def test_a_value_is_computed_once_and_then_read_from_disk(counted, tmp_path):
    f, calls = counted
    assert f("medium", scale=0.3) == 6 * 0.3 + 0.1
    assert f("medium", scale=0.3) == 6 * 0.3 + 0.1  # bit for bit through JSON
    assert f("never") == float("inf") and f("never") == float("inf")
    assert calls == [("medium", 0.3), ("never", 1.0)]
    assert cache_dir() == tmp_path and len(list(tmp_path.glob("measure-*.json"))) == 2
    assert not list(tmp_path.glob("*.tmp"))


def test_a_measurement_without_a_record_is_announced_once(counted):
    """`announcing_measurements`: the inspection's progress line before a once-per-install
    measurement; a value read from disk is not announced, nor one outside the block."""
    f, calls = counted
    announced = []
    with measurement_cache.announcing_measurements(
            lambda func, arguments: announced.append((func.__name__, arguments["name"]))):
        f("medium")
        f("medium")
    f("other")
    assert announced == [("measure", "medium")] and len(calls) == 2


def test_other_arguments_code_or_models_make_another_key(counted, monkeypatch):
    f, calls = counted
    f("low")
    f("low", scale=2.0)
    f("high")
    assert len(calls) == 3
    monkeypatch.setattr(measurement_cache, "code_fingerprint", lambda: "edited code")
    f("low")
    assert len(calls) == 4


def test_the_fingerprint_covers_the_package_and_the_models():
    measurement_cache.code_fingerprint.cache_clear()
    files = list(measurement_cache.PACKAGE_DIR.rglob("*.py"))
    assert measurement_cache.PACKAGE_DIR / "dexter" / "read_reliability.py" in files
    assert (measurement_cache.CHECKOUT_MODELS / "sdf" / "box.sdf").is_file()
    assert len(measurement_cache.code_fingerprint()) == 64


def test_a_corrupt_file_is_recomputed_and_no_cache_computes(counted, tmp_path, monkeypatch):
    f, calls = counted
    f("low")
    (path,) = tmp_path.glob("measure-*.json")
    path.write_text("{half")
    assert f("low") == 3.1 and len(calls) == 2
    assert json.loads(path.read_text())["value"] == 3.1
    monkeypatch.setenv("DEXTER_DRAKE_NO_CACHE", "1")
    f("low")
    assert len(calls) == 3


# ---- records are checked before they are trusted ------------------------------------------------

def record_path(f, *args, **kwargs):
    """The file of `f(*args, **kwargs)`'s record and the key it must hold."""
    inner = f.__wrapped__
    return (cache_dir() / f"{measurement_cache.cache_key(inner, args, kwargs)}.json",
            measurement_cache.key_record(inner, args, kwargs))


def test_a_record_under_another_key_is_measured_again(counted):
    """A record copied (or planted) under another call's file name holds the wrong key."""
    f, calls = counted
    f("low")
    f("medium")
    low, _ = record_path(f, "low")
    medium, _ = record_path(f, "medium")
    medium.write_text(low.read_text())
    assert f("medium") == 6.1 and len(calls) == 3
    medium.write_text(json.dumps({"value": 99.0, "function": "measure"}))  # an old format: no key
    assert f("medium") == 6.1 and len(calls) == 4
    assert json.loads(medium.read_text())["value"] == 6.1


@pytest.mark.parametrize("planted", [0.5, -1.0, float("nan"), "2.232", None, True, [], {}, 1e308])
def test_a_planted_rho_is_refused_and_measured_afresh(planted, tmp_path, monkeypatch):
    """ρ* takes only the values its sweep can give (`check_rho`): f·T/Z at a swept depth, or inf."""
    from dexter_drake.dexter.read_reliability import check_rho
    from dexter_drake.perception.barcodes import candidates
    from dexter_drake.perception.decision import DEPTHS_M, F_PX

    monkeypatch.setenv("DEXTER_DRAKE_CACHE_DIR", str(tmp_path))
    monkeypatch.delenv("DEXTER_DRAKE_NO_CACHE", raising=False)
    measured = F_PX * candidates("high")[0].period_mm / 1000.0 / DEPTHS_M[-3]
    calls = []

    def rho(frequency_class, max_error=0.1, trials=6, seed=0):
        calls.append(frequency_class)
        return measured

    f = disk_cached(rho, check=check_rho)
    path, key = record_path(f, "high")
    path.write_text(json.dumps({"value": planted, "key": key}))
    assert f("high") == measured and calls == ["high"]
    assert f("high") == measured and calls == ["high"]  # the fresh value is kept
    with pytest.raises(ValueError):
        check_rho(0.5, "high")
    check_rho(float("inf"), "low")


def test_a_measurement_out_of_range_is_not_kept(tmp_path, monkeypatch):
    from dexter_drake.dexter.read_reliability import check_rho

    monkeypatch.setenv("DEXTER_DRAKE_CACHE_DIR", str(tmp_path))
    monkeypatch.delenv("DEXTER_DRAKE_NO_CACHE", raising=False)
    f = disk_cached(lambda frequency_class: 0.5, check=check_rho)
    with pytest.raises(ValueError, match="out of its range"):
        f("high")
    assert list(tmp_path.iterdir()) == []


def synthetic_calibration(monkeypatch, tmp_path, used=30):
    """calibration._pose_errors replaced by `used` synthetic poses, caching under tmp_path; the
    list of labels it was called for."""
    import numpy as np

    from dexter_drake.dexter import calibration

    monkeypatch.setenv("DEXTER_DRAKE_CACHE_DIR", str(tmp_path))
    monkeypatch.delenv("DEXTER_DRAKE_NO_CACHE", raising=False)
    monkeypatch.setattr(measurement_cache, "SHIPPED_DIR", tmp_path / "shipped")  # none shipped
    monkeypatch.setattr(calibration, "_FAILED", {})
    calibration.detector_calibration.cache_clear()
    calls = []

    def pose_errors(label_text):  # deterministic, as the real measurement is
        calls.append(label_text)
        rng = np.random.default_rng(5)
        errors = list(rng.normal(-0.15, 0.05, (used, 8)))
        return errors, [1e-4 * np.eye(8)] * used, list(rng.normal(0, 1e-4, used)), [1e-9] * used, 2

    monkeypatch.setattr(calibration, "_pose_errors", pose_errors)
    return calibration, calls


@pytest.mark.parametrize("planted", [
    {}, {"bias_px": {}}, [], None, 3.0, "text",
    {"error": "an old failure, cached"},
])
def test_a_planted_calibration_is_refused_and_measured_afresh(planted, tmp_path, monkeypatch):
    """`{"value": {}}` (and anything that is not a whole calibration) is measured again; it used to
    crash `inspect` with KeyError: 'bias_px'."""
    calibration, calls = synthetic_calibration(monkeypatch, tmp_path)
    path, key = record_path(calibration._measure, "ROBOT")
    path.write_text(json.dumps({"value": planted, "key": key}))
    result = calibration.detector_calibration("ROBOT")
    assert calls == ["ROBOT"] and result.poses_used == 30
    assert json.loads(path.read_text())["value"]["poses_used"] == 30
    calibration.detector_calibration.cache_clear()


@pytest.mark.parametrize("field, bad", [
    ("bias_px", {"left_camera": [0.0] * 4, "right_camera": [0.0, 0.0, 0.0, 1e9]}),
    ("bias_px", {"left_camera": [0.0] * 3, "right_camera": [0.0] * 4}),
    ("bias_cov_px", [[0.0] * 8] * 7),
    ("bias_cov_px", (-__import__("numpy").eye(8)).tolist()),
    ("width_bias_m", float("nan")), ("sigma_width_bias_m", -1.0), ("rms_error_px", 1e6),
    ("poses_used", 1), ("poses_used", 10.5), ("outliers", -1), ("outliers", 80), ("noise_sigma_px", True),
])
def test_a_calibration_field_out_of_range_is_refused(field, bad, tmp_path, monkeypatch):
    calibration, calls = synthetic_calibration(monkeypatch, tmp_path)
    good = calibration._measure("ROBOT")
    calibration.check_calibration(good)
    path, key = record_path(calibration._measure, "ROBOT")
    path.write_text(json.dumps({"value": {**good, field: bad}, "key": key}))
    assert calibration._measure("ROBOT") == good and len(calls) == 2


def test_a_failed_calibration_is_not_cached(tmp_path, monkeypatch):
    calibration, calls = synthetic_calibration(monkeypatch, tmp_path, used=3)
    for _ in range(2):
        with pytest.raises(calibration.CalibrationError, match="3 of"):
            calibration.detector_calibration("FEW")
    assert calls == ["FEW"]  # remembered by this process
    assert list(tmp_path.glob("*.json")) == []  # but not on disk: the next process measures again
    calibration.detector_calibration.cache_clear()


def test_the_fingerprint_covers_python_barcode_and_the_python_version(monkeypatch):
    import platform
    from importlib import metadata

    measurement_cache.code_fingerprint.cache_clear()
    base = measurement_cache.code_fingerprint()
    real_version = metadata.version
    monkeypatch.setattr(measurement_cache.metadata, "version",
                        lambda name: "0.0.1" if name == "python-barcode" else real_version(name))
    measurement_cache.code_fingerprint.cache_clear()
    other_barcode = measurement_cache.code_fingerprint()
    monkeypatch.setattr(measurement_cache.metadata, "version", real_version)
    monkeypatch.setattr(platform, "python_version", lambda: "3.99.0")
    measurement_cache.code_fingerprint.cache_clear()
    other_python = measurement_cache.code_fingerprint()
    monkeypatch.undo()
    measurement_cache.code_fingerprint.cache_clear()
    assert measurement_cache.code_fingerprint() == base
    assert len({base, other_barcode, other_python}) == 3


# ---- converted meshes -----------------------------------------------------------------------------

STL = (b"solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\n"
       b"endloop\nendfacet\nendsolid t\n")


def test_a_converted_mesh_is_verified_before_use(tmp_path, monkeypatch):
    from dexter_drake.robots import loading

    monkeypatch.setenv("DEXTER_DRAKE_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.setattr(loading, "mesh_cache_dir", functools.cache(loading.mesh_cache_dir.__wrapped__))
    stl = tmp_path / "part.stl"
    stl.write_bytes(STL)
    obj = loading.stl_as_obj(stl)
    assert obj.parent == tmp_path / "cache" / "meshes"
    good = obj.read_bytes()
    assert b"v 1 0 0" in good and loading._verified(obj)
    for planted in (good.replace(b"v 1 0 0", b"v 9 9 9"), good[: len(good) // 2], b"", b"v 0 0 0\n"):
        obj.write_bytes(planted)
        assert loading.stl_as_obj(stl) == obj and obj.read_bytes() == good
    assert not list(obj.parent.glob("*.tmp"))


def test_a_mesh_folder_others_may_write_is_not_used(tmp_path, monkeypatch):
    from dexter_drake.robots import loading

    shared = tmp_path / "cache" / "meshes"
    shared.mkdir(parents=True)
    shared.chmod(0o777)
    monkeypatch.setenv("DEXTER_DRAKE_CACHE_DIR", str(tmp_path / "cache"))
    private = loading.mesh_cache_dir.__wrapped__()
    assert private != shared and not private.stat().st_mode & 0o077
