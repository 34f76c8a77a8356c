"""The README's two commands, as .ci/run runs them: the lines of README.md's first code block.

    python3 .ci/readme_commands.py README.md            # the commands, one per line
    python3 .ci/readme_commands.py --skipped REPORT.xml  # the tests a junit REPORT skipped for a
                                                         # missing extra, as pytest node ids

Standard library only: it runs before anything is installed.
"""

from __future__ import annotations

import re
import sys
import xml.etree.ElementTree as ElementTree
from pathlib import Path

# The skip reasons of a test that needs an extra the README's install leaves out ([robots],
# [docs]): tests/test_*.py say "not installed", pytest.importorskip "could not import".
EXTRA_MISSING = re.compile(r"not installed|could not import", re.I)


def readme_commands(text: str) -> list[str]:
    """The non-empty lines of the first fenced code block of `text`."""
    match = re.search(r"^```[^\n]*\n(.*?)^```", text, re.S | re.M)
    if match is None:
        raise SystemExit("README.md has no code block")
    return [line for line in match.group(1).splitlines() if line.strip()]


def skipped_for_an_extra(report: str) -> list[str]:
    """The node ids (tests/test_x.py::name[param]) of the test cases of the junit XML `report`
    skipped for a missing extra."""
    ids = []
    for case in ElementTree.parse(report).iter("testcase"):
        skipped = case.find("skipped")
        if skipped is not None and EXTRA_MISSING.search(skipped.get("message", "")):
            ids.append(case.get("classname").replace(".", "/") + ".py::" + case.get("name"))
    return ids


if __name__ == "__main__":
    if sys.argv[1] == "--skipped":
        print("\n".join(skipped_for_an_extra(sys.argv[2])))
    else:
        print("\n".join(readme_commands(Path(sys.argv[1]).read_text())))
