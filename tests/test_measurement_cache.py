"""measurement_cache.disk_cached: ρ* kept on disk across processes, never read for other inputs."""

from __future__ import annotations

import json

import pytest

from dexter_drake import cache as measurement_cache
from dexter_drake.cache import cache_dir, disk_cached


@pytest.fixture
def counted(tmp_path, monkeypatch):
    """A disk-cached function that counts its real evaluations, caching under tmp_path."""
    monkeypatch.setenv("DEXTER_DRAKE_CACHE_DIR", str(tmp_path))
    monkeypatch.delenv("DEXTER_DRAKE_NO_CACHE", raising=False)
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
