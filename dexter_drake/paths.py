"""Where dexter_drake's model files live on disk."""

from __future__ import annotations

from pathlib import Path

MODELS_DIR: Path = Path(__file__).resolve().parents[1] / "models" / "sdf"
"""Folder of the `dexter_models` package: SDFormat models and their package.xml."""

PACKAGE_NAME = "dexter_models"


def package_xml() -> Path:
    """Path of the package.xml that declares `dexter_models` to Drake's PackageMap."""
    return MODELS_DIR / "package.xml"
