"""Where Dexter's model files and the shipped scenarios live on disk.

An installed wheel carries the repository's ``models/sdf/`` as the package
``dexter_drake.dexter.sdf`` and its ``scenarios/`` as ``dexter_drake.dexter.scenarios`` (folders
next to this file); a source checkout or an editable install reads them from the checkout.
"""

from __future__ import annotations

from pathlib import Path

PACKAGE_NAME = "dexter_models"
_HERE = Path(__file__).resolve().parent
_CHECKOUT = _HERE.parents[1]  # the repository root, when running from a source checkout


def _models_dir() -> Path:
    installed = _HERE / "sdf"
    if (installed / "package.xml").is_file():
        return installed
    return _CHECKOUT / "models" / "sdf"


def _scenarios_dir() -> Path:
    installed = _HERE / "scenarios"
    if installed.is_dir() and any(installed.glob("*.yaml")):
        return installed
    return _CHECKOUT / "scenarios"


MODELS_DIR: Path = _models_dir()
"""Folder of the `dexter_models` package: SDFormat models and their package.xml."""

SCENARIOS_DIR: Path = _scenarios_dir()
"""Folder of the shipped scenario YAML files (`scenario.shipped_scenarios`)."""


def package_xml() -> Path:
    """Path of the package.xml that declares `dexter_models` to Drake's PackageMap."""
    return MODELS_DIR / "package.xml"
