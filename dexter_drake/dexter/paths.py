"""Where Dexter's model files live on disk."""

from __future__ import annotations

from pathlib import Path

PACKAGE_NAME = "dexter_models"


def _models_dir() -> Path:
    installed = Path(__file__).resolve().parent / "sdf"  # a wheel ships models/sdf/ here
    if (installed / "package.xml").is_file():
        return installed
    return Path(__file__).resolve().parents[2] / "models" / "sdf"  # a source checkout


MODELS_DIR: Path = _models_dir()
"""Folder of the `dexter_models` package: SDFormat models and their package.xml."""


def package_xml() -> Path:
    """Path of the package.xml that declares `dexter_models` to Drake's PackageMap."""
    return MODELS_DIR / "package.xml"
