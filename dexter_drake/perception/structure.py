"""Is a bar group a Code 39 symbol? Its interval string read by Code 39's structure (ISO/IEC 16388).

A Code 39 symbol is a start character `*`, one or more data characters and a stop `*`; each
character is five bars and four spaces, of which exactly three are wide and six narrow, with one
space between characters; so an interval string of k characters has 10 k − 1 elements. The
string is cut into characters at every tenth element, each character's three widest elements are
its wide ones, and they must be clearly wider (`MIN_WIDE_OVER_NARROW`) than its six others; the
wide pattern is looked up among python-barcode's module strings (wide = 3 modules there). The
string is read both ways (a symbol upside down reads right to left).

`code39_structure` answers:

- "code39": the string spells `*`, characters, `*` — the text it spells is returned with it;
- "unresolved": it does not, and its narrowest elements are under `MIN_RESOLVED_PX` wide (at
  2 px per period and less a camera blurs narrow bars and spaces together, so the structure can be
  neither confirmed nor ruled out);
- "other": it does not, and the elements are resolved: a striped thing that is not Code 39 (another
  symbology, a grating, blinds, brick).
"""

from __future__ import annotations

import functools
from collections.abc import Sequence

import numpy as np

CODE39 = "code39"
UNRESOLVED = "unresolved"
OTHER = "other"
MIN_WIDE_OVER_NARROW = 1.3
MIN_RESOLVED_PX = 1.5  # the narrow element's width below which the structure is not judged
MIN_CHARACTERS = 3  # start, one data character, stop


@functools.cache
def _wide_patterns() -> dict[tuple[bool, ...], str]:
    """The nine elements' wide flags (bar first) → character, for every Code 39 character."""
    from barcode.charsets import code39

    table = {}
    for character, modules in [*((c, m) for c, (_, m) in code39.MAP.items()), ("*", code39.EDGE)]:
        runs, previous = [], ""
        for symbol in modules:
            if symbol == previous:
                runs[-1] += 1
            else:
                runs.append(1)
            previous = symbol
        table[tuple(r > 2 for r in runs)] = character
    return table


def spelled_text(widths: Sequence[float]) -> str | None:
    """The data characters that element widths (bar first, left to right) spell as Code 39 between
    a start and a stop `*`, or None where they spell none."""
    widths = np.asarray(widths, float)
    if len(widths) < 10 * MIN_CHARACTERS - 1 or (len(widths) + 1) % 10:
        return None
    characters = np.append(widths, 0.0).reshape(-1, 10)[:, :9]
    table = _wide_patterns()
    text = []
    for elements in characters:
        order = np.argsort(elements)
        narrow, wide = elements[order[:6]], elements[order[6:]]
        if wide.min() < MIN_WIDE_OVER_NARROW * narrow.max():
            return None
        flags = np.zeros(9, bool)
        flags[order[6:]] = True
        character = table.get(tuple(bool(f) for f in flags))
        if character is None:
            return None
        text.append(character)
    if text[0] != "*" or text[-1] != "*" or "*" in text[1:-1]:
        return None
    return "".join(text[1:-1])


def code39_structure(perceived: Sequence[tuple[bool, float]], printed_width_px: float
                     ) -> tuple[str, str | None]:
    """(verdict, spelled text) of a perceived interval string (`classifier.perceived_intervals`,
    widths normalised by the printed width of `printed_width_px`): module docstring."""
    widths = [w for _, w in perceived]
    for ordered in (widths, widths[::-1]):
        text = spelled_text(ordered)
        if text is not None:
            return CODE39, text
    if not widths:
        return UNRESOLVED, None
    narrow_px = float(np.percentile(widths, 25)) * printed_width_px
    return (UNRESOLVED if narrow_px < MIN_RESOLVED_PX else OTHER), None
