"""Graphviz export of a control law's diagram (the station, its primitives, composer and switch).

Drake names systems by a process-wide counter, so the raw Graphviz text differs from run to run;
`law_graphviz` renumbers the ids in order of appearance and sorts the edges (listed in pointer
order), so that the same law always gives the same file (which lets a test check that diagrams/
is up to date).
"""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

from dexter_drake.control.law.language import Law
from dexter_drake.files import write_atomically

# Graphviz ids Drake derives from system ids: "digraph _378", "s378", "cluster378…", "clusters378…".
_ID = re.compile(r"(?:(?<=^digraph _)|(?<=\bs)|(?<=\bcluster)|(?<=\bclusters))\d+", re.MULTILINE)
# SceneGraph's source ids in port names ("Source_16_pose"), also from a process-wide counter.
_SOURCE_ID = re.compile(r"(?<=\bSource_)\d+(?=_)")


def law_graphviz(law: Law, max_depth: int = 1) -> str:
    """Deterministic Graphviz text of the diagram that runs `law` on Dexter's station."""
    from dexter_drake.dexter.control import STANDARD_PRIMITIVES
    from dexter_drake.dexter.controlled_station import build_controlled_station

    controlled = build_controlled_station({str(law): law}, STANDARD_PRIMITIVES)
    return deterministic_graphviz(controlled.diagram, max_depth)


def deterministic_graphviz(diagram, max_depth: int = 1) -> str:
    """`diagram`'s Graphviz text with Drake's ids renumbered in order of appearance and the edges
    sorted, so that the same diagram always gives the same text."""
    text = diagram.GetGraphvizString(max_depth=max_depth)
    ids: dict[str, str] = {}

    def renumber(match: re.Match) -> str:
        return ids.setdefault(match.group(0), str(len(ids)))

    sources: dict[str, str] = {}
    text = _SOURCE_ID.sub(lambda m: sources.setdefault(m.group(0), str(len(sources))), text)
    lines = _ID.sub(renumber, text).splitlines()
    # Drake lists edges in pointer order; sort them in place.
    edges = [i for i, line in enumerate(lines) if " -> " in line]
    for i, line in zip(edges, sorted(lines[i] for i in edges), strict=True):
        lines[i] = line
    return "\n".join(lines) + "\n"


def paper_laws() -> dict[str, Law]:
    """The laws whose diagrams diagrams/ holds: R1, R2, R3 (Eqs. 9–11) and φ_cg (Eq. 12)."""
    from dexter_drake.control.law.language import LAWS

    return {name: LAWS[name] for name in ("R1", "R2", "R3", "cg")}


def law_file_stem(law: Law) -> str:
    """A file name for a law: "rom <| kc <| pos <| obs" → "rom_kc_pos_obs"."""
    return "_".join(law.names)


def write_law_diagram(law: Law, out_dir: Path, stem: str | None = None,
                      text: str | None = None) -> list[Path]:
    """Write `stem`.dot (always) and `stem`.svg (when graphviz's `dot` is on PATH) into out_dir.

    Args:
        law: the law drawn (it names the files by default, `law_file_stem`).
        out_dir: an existing folder.
        stem: the files' name without suffix.
        text: the Graphviz text to write (default: `law` on Dexter's station, `law_graphviz`).

    Returns:
        The paths written: the .dot, then the .svg if `dot` was found (`graphviz_available`).

    Files are written to a temporary name in out_dir and renamed, so nothing half-written is left.
    """
    out_dir = Path(out_dir)
    stem = stem or law_file_stem(law)
    text = law_graphviz(law) if text is None else text
    written = []
    dot_path = out_dir / f"{stem}.dot"
    write_atomically(dot_path, text.encode())
    written.append(dot_path)
    dot = shutil.which("dot")
    if dot:
        svg = subprocess.run([dot, "-Tsvg"], input=text.encode(), capture_output=True, check=True).stdout
        svg_path = out_dir / f"{stem}.svg"
        write_atomically(svg_path, svg)
        written.append(svg_path)
    return written


def graphviz_available() -> bool:
    """Whether graphviz's `dot` is on PATH (then `write_law_diagram` also writes the SVG)."""
    return shutil.which("dot") is not None
