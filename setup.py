"""The package list for setuptools; everything else is in pyproject.toml.

Beside the Python packages, the wheel carries the repository's models (models/sdf/) and starting
scenarios (scenarios/) as data packages (pyproject.toml's [tool.setuptools.package-dir] maps
them), where dexter_drake/dexter/paths.py finds them in an installed copy.
"""

from setuptools import find_packages, setup

DATA_PACKAGES = [
    "dexter_drake.dexter.sdf",  # models/sdf/
    "dexter_drake.dexter.sdf.barcodes",  # models/sdf/barcodes/
    "dexter_drake.dexter.scenarios",  # scenarios/
]

setup(packages=find_packages(include=["dexter_drake*"]) + DATA_PACKAGES)
