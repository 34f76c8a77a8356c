"""Loading dexter_drake's models into a Drake Parser.

Models are addressed as ``package://dexter_models/<file>``; call `add_package` once per parser.
The BarrettHand's mimic couplers are only honoured by a discrete SAP plant, so configure the plant
(`MultibodyPlantConfig(discrete_contact_approximation="sap")`) before parsing.
"""

from __future__ import annotations

from pydrake.multibody.parsing import Parser

from dexter_drake.dexter.paths import PACKAGE_NAME, package_xml

BARRETT_HAND_URL = f"package://{PACKAGE_NAME}/barrett_hand.sdf"


def add_package(parser: Parser) -> None:
    """Register the `dexter_models` package with `parser` (a no-op if it is already there)."""
    package_map = parser.package_map()
    if not package_map.Contains(PACKAGE_NAME):
        package_map.AddPackageXml(str(package_xml()))
