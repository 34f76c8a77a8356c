"""cache.ship_measurement: measured values shipped with the package, read on a first run only while
the modules that measured them (and the models, the versions) are unchanged."""

from __future__ import annotations

import json

import pytest

from dexter_drake import cache


@pytest.fixture
def package(tmp_path, monkeypatch):
    """A package folder of one module under tmp_path, an empty user cache, a shipped folder, and a
    disk-cached function counting its evaluations."""
    root = tmp_path / "package"
    root.mkdir()
    (root / "measuring.py").write_text("SCALE = 2\n")
    monkeypatch.setattr(cache, "PACKAGE_DIR", root)
    monkeypatch.setattr(cache, "code_fingerprint", lambda: "this code")  # the user cache's key
    monkeypatch.setattr(cache, "SHIPPED_DIR", tmp_path / "shipped")
    monkeypatch.setattr(cache, "loaded_modules", lambda: ["measuring.py"])
    monkeypatch.setenv("DEXTER_DRAKE_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.delenv("DEXTER_DRAKE_NO_CACHE", raising=False)
    calls = []

    def rho(frequency_class: str, trials: int = 6) -> float:
        calls.append(frequency_class)
        return 2.5 if frequency_class != "bad" else -1.0

    def check(value, arguments):
        if value < 0:
            raise ValueError("negative")
        return value
    return cache.disk_cached_json(rho, decode=check), calls, root, tmp_path


def test_a_shipped_value_is_read_instead_of_measured(package):
    f, calls, _, tmp_path = package
    path = cache.ship_measurement(f, "medium")
    assert path.parent == tmp_path / "shipped" and calls == ["medium"]
    record = json.loads(path.read_text())
    assert record["modules"] == ["measuring.py"] and record["value"] == 2.5
    assert f("medium") == 2.5 and calls == ["medium"]  # the user's cache was empty: read as shipped
    assert f("medium", trials=7) == 2.5 and calls == ["medium", "medium"]  # other arguments: measured


def test_a_shipped_value_is_measured_again_once_its_modules_change(package):
    f, calls, root, _ = package
    cache.ship_measurement(f, "medium")
    (root / "measuring.py").write_text("SCALE = 3\n")
    assert f("medium") == 2.5 and calls == ["medium", "medium"]


def test_a_shipped_record_out_of_range_or_altered_is_not_used(package):
    f, calls, _, _ = package
    with pytest.raises(ValueError, match="negative"):
        cache.ship_measurement(f, "bad")  # a value its check refuses is not shipped
    path = cache.ship_measurement(f, "medium")
    record = json.loads(path.read_text())
    path.write_text(json.dumps({**record, "value": -4.0}))
    assert f("medium") == 2.5 and len(calls) == 3
    path.write_text(json.dumps({**record, "modules": []}))  # the key no longer matches its files
    cache.cache_dir().joinpath(next(iter(p.name for p in cache.cache_dir().iterdir()))).unlink()
    assert f("medium") == 2.5 and len(calls) == 4


def test_the_package_ships_current_measurements():
    """The calibration of the default label and ρ* of each class are shipped and match the
    installed files (else `python scripts/ship_measurements.py` has not been run since a change)."""
    import importlib
    import inspect

    rho = "dexter_drake.dexter.read_reliability", "rendered_reliable_px_per_period"
    for module, name, args in (("dexter_drake.dexter.calibration", "_measure", ("ROBOT",)),
                               *((*rho, (c,)) for c in ("low", "medium", "high"))):
        measure = getattr(importlib.import_module(module), name)._measures
        bound = inspect.signature(measure).bind(*args)
        bound.apply_defaults()
        current, _ = cache._shipped_value(measure, dict(bound.arguments))
        assert current, f"{name}{args}: no current shipped record; run scripts/ship_measurements.py"
