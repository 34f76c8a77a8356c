"""What an installed package needs: its models and scenarios found through the package, one
version, per-user caches that step aside where they cannot be written, numba without a cache."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

import dexter_drake
from dexter_drake import cache as measurement_cache
from dexter_drake.cache import cache_dir, disk_cached, writable_cache_dir
from dexter_drake.dexter import paths

ROOT = Path(__file__).resolve().parents[1]
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())


def _python(code: str, **env: str | None) -> str:
    """stdout of `code` run by a fresh interpreter with `env` over this one's (None: unset)."""
    environment = {**os.environ, "PYTHONPATH": str(ROOT)}
    for name, value in env.items():
        if value is None:
            environment.pop(name, None)
        else:
            environment[name] = value
    return subprocess.run([sys.executable, "-c", code], env=environment, capture_output=True,
                          text=True, check=True, timeout=120).stdout


def test_the_models_and_scenarios_are_found_through_the_package():
    assert (paths.MODELS_DIR / "package.xml").is_file()
    assert paths.package_xml() == paths.MODELS_DIR / "package.xml"
    assert (paths.MODELS_DIR / "dexter.sdf").is_file()
    assert "<license>BSD-3-Clause</license>" in paths.package_xml().read_text()
    names = {p.stem for p in paths.SCENARIOS_DIR.glob("*.yaml")}
    assert {"default", "yawed_box", "one_handed"} <= names


def test_the_wheel_maps_every_data_package_to_files_that_exist():
    """pyproject's package-dir/package-data and setup.py's list agree, and each pattern matches."""
    setuptools = PYPROJECT["tool"]["setuptools"]
    setup_py = (ROOT / "setup.py").read_text()
    for package, folder in setuptools["package-dir"].items():
        assert f'"{package}"' in setup_py and (ROOT / folder).is_dir()
    for package, patterns in setuptools["package-data"].items():
        parent = next((p for p in sorted(setuptools["package-dir"], key=len, reverse=True)
                       if package == p or package.startswith(p + ".")), None)
        if parent is None:
            folder = ROOT / package.replace(".", "/")
        else:
            folder = ROOT / setuptools["package-dir"][parent] / package[len(parent) + 1:].replace(".", "/")
        for pattern in patterns:
            assert list(folder.glob(pattern)), f"{package}: {pattern} matches nothing in {folder}"


def test_the_version_has_one_source():
    project = PYPROJECT["project"]
    assert "version" not in project and "version" in project["dynamic"]
    assert PYPROJECT["tool"]["setuptools"]["dynamic"]["version"] == {"attr": "dexter_drake.__version__"}
    assert dexter_drake.__version__ == "0.2.0"
    assert "ruff" not in project["optional-dependencies"]["test"]
    assert set(project["optional-dependencies"]["test"]) <= set(project["optional-dependencies"]["dev"])


def test_importing_the_package_imports_nothing_heavy():
    loaded = json.loads(_python("import sys, json, dexter_drake; print(json.dumps(sorted(sys.modules)))"))
    assert not {"numpy", "pydrake", "numba"} & set(loaded)


def test_cache_dir_honours_its_environment(monkeypatch, tmp_path):
    monkeypatch.setenv("DEXTER_DRAKE_CACHE_DIR", str(tmp_path / "explicit"))
    assert cache_dir() == tmp_path / "explicit"
    monkeypatch.delenv("DEXTER_DRAKE_CACHE_DIR")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert cache_dir() == tmp_path / "xdg" / "dexter_drake"
    monkeypatch.delenv("XDG_CACHE_HOME")
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert cache_dir() == tmp_path / "home" / ".cache" / "dexter_drake"


def _unwritable(tmp_path: Path) -> Path:
    """A folder that cannot be created, even by root (its parent is a file)."""
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    return blocker / "cache"


def test_an_unwritable_cache_dir_is_bypassed(monkeypatch, tmp_path):
    monkeypatch.delenv("DEXTER_DRAKE_NO_CACHE", raising=False)
    monkeypatch.setenv("DEXTER_DRAKE_CACHE_DIR", str(_unwritable(tmp_path)))
    calls = []

    def measure(x: float) -> float:
        calls.append(x)
        return 2.0 * x

    f = disk_cached(measure)
    assert f(1.5) == 3.0 and f(1.5) == 3.0
    assert calls == [1.5, 1.5]  # computed each time, never an error
    assert writable_cache_dir("numba") is None


@pytest.mark.skipif(os.geteuid() == 0, reason="root ignores file permissions")
def test_a_read_only_cache_dir_is_bypassed(monkeypatch, tmp_path):
    folder = tmp_path / "ro"
    folder.mkdir()
    folder.chmod(0o500)
    try:
        monkeypatch.setenv("DEXTER_DRAKE_CACHE_DIR", str(folder))
        monkeypatch.delenv("DEXTER_DRAKE_NO_CACHE", raising=False)
        f = disk_cached(lambda x: x + 0.5)
        assert f(1.0) == 1.5 and not list(folder.iterdir())
        assert writable_cache_dir("meshes") is None
    finally:
        folder.chmod(0o700)


def test_a_cache_that_cannot_find_a_home_is_bypassed(monkeypatch):
    monkeypatch.delenv("DEXTER_DRAKE_CACHE_DIR", raising=False)
    monkeypatch.delenv("XDG_CACHE_HOME", raising=False)

    def no_home():
        raise RuntimeError("Could not determine home directory.")

    monkeypatch.setattr(measurement_cache.Path, "home", no_home)
    assert writable_cache_dir("numba") is None


def test_numba_caches_in_the_per_user_folder_unless_the_user_chose_one(tmp_path):
    code = ("import dexter_drake.control._numba as n, numba; "
            "print(n.NUMBA_CACHE_DIR, numba.config.CACHE_DIR)")
    ours = _python(code, DEXTER_DRAKE_CACHE_DIR=str(tmp_path), NUMBA_CACHE_DIR=None).split()
    assert ours == [str(tmp_path / "numba")] * 2 and (tmp_path / "numba").is_dir()
    theirs = _python(code, DEXTER_DRAKE_CACHE_DIR=str(tmp_path), NUMBA_CACHE_DIR=str(tmp_path / "mine"))
    assert theirs.split() == [str(tmp_path / "mine")] * 2
    nowhere = _python(code, DEXTER_DRAKE_CACHE_DIR=str(_unwritable(tmp_path)), NUMBA_CACHE_DIR=None)
    assert nowhere.split() == ["None"]  # numba's own config left empty (its other places, or none)


def test_numba_compiles_without_a_cache_where_it_cannot_keep_one():
    """A function whose source numba cannot locate (here: defined by exec) has no cache locator:
    numba's own cache=True fails at decoration, the helper's compiles without a disk cache."""
    import numba

    from dexter_drake.control._numba import njit

    namespace: dict = {}
    exec(compile("def f(x):\n    return 2.0 * x + 1.0\n", "<generated>", "exec"), namespace)
    with pytest.raises(RuntimeError, match="no locator available"):
        numba.njit(cache=True)(namespace["f"])
    assert njit(cache=True)(namespace["f"])(2.0) == 5.0
    assert njit("float64(float64)", cache=True)(namespace["f"])(1.0) == 3.0


def test_meshes_go_to_the_per_user_folder_or_a_private_temporary_one(monkeypatch, tmp_path):
    from dexter_drake.robots import loading

    monkeypatch.setenv("DEXTER_DRAKE_CACHE_DIR", str(tmp_path / "cache"))
    assert loading.mesh_cache_dir.__wrapped__() == tmp_path / "cache" / "meshes"
    monkeypatch.setenv("DEXTER_DRAKE_CACHE_DIR", str(_unwritable(tmp_path)))
    private = loading.mesh_cache_dir.__wrapped__()
    assert private.is_dir() and os.access(private, os.W_OK)
    assert not str(private).startswith(str(tmp_path))
