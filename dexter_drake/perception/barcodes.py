"""The barcode test patterns of Sec. VI-C, Fig. 9 and Table I.

Three frequency classes of three patterns each, classified by their smallest period T (one bar plus
one space of the narrowest width):

- low (T = 30 mm): random bar patterns, narrowest element 15 mm (Fig. 9 a-c);
- medium (T = 6 mm): Code 39 "A", "B", "C", 3 mm narrow module (Fig. 9 d-f);
- high (T = 2 mm): Code 39 "ROBOT", "DEXTER", "AMHERST", 1 mm narrow module (Fig. 9 g-i).

Code 39 module strings come from python-barcode (narrow = 1 module, wide = 3 modules, one narrow
inter-character gap, start/stop ``*``, no checksum); nothing here re-encodes Code 39 by hand.

**Where the paper does not add up (a deviation, docs/deviations.md).** The paper
says every pattern is 10 cm square. With the spec's quiet zone of 10 modules on each side, "ROBOT"
needs 131 mm, "DEXTER" 147 mm and "AMHERST" 163 mm at a 1 mm module, and "A" needs 201 mm at a 3 mm
module (47 modules + 20 quiet): no legal Code 39 (wide:narrow 2..3) of these texts fits 100 mm at
Table I's periods. We keep T, the quantity the experiment is about (pixels per period, Table I,
decides Fig. 10), and widen the label instead, up to `MAX_LABEL_MM` = 180 mm square so that it fits
the box's 0.20 m × 0.20 m robot-facing side (models/sdf/box.sdf): high 170 mm with the standard
10-module quiet zone, medium 180 mm with a reduced `MEDIUM_QUIET_MODULES` = 6-module quiet zone
(the plain box face around the label continues it: 29.5 mm ≈ 10 modules of white-to-box margin on
each side of "A"), low 100 mm (the paper's square). See `candidates`.
``code39_pattern(text, size_mm=100)`` gives the other reading (module shrunk to fit 100 mm), and
asking for a module that does not fit raises ``ValueError``.

A pattern is centred on its square; bars are black on white and span the middle
`BAR_HEIGHT_FRACTION` of the square's height.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import barcode.codex
import barcode.errors
import cv2
import numpy as np

FREQUENCY_CLASSES = ("low", "medium", "high")
PAPER_PERIOD_MM = {"low": 30.0, "medium": 6.0, "high": 2.0}  # Table I
PAPER_TEXTS = {"medium": ("A", "B", "C"), "high": ("ROBOT", "DEXTER", "AMHERST")}  # Fig. 9
LOW_NAMES = ("LOW-1", "LOW-2", "LOW-3")
LOW_CLASS_SEED = 2006
PAPER_SQUARE_MM = 100.0  # "Each pattern is 10 cm square" (Fig. 9)
CODE39_QUIET_MODULES = 10  # ISO/IEC 16388 minimum quiet zone, in narrow modules
MAX_LABEL_MM = 180.0  # the largest label the box's 200 mm robot-facing side carries
MEDIUM_QUIET_MODULES = 6  # reduced so that "A" at a 3 mm module fits MAX_LABEL_MM
# A custom text's label: the face-filling MAX_LABEL_MM square, the largest module that fits the
# longest text it must hold with the standard quiet zones, in steps of MODULE_STEP_MM, and never
# below MIN_MODULE_MM (the high class's 1 mm, the finest module the cameras resolve, at the acute
# stage, Fig. 10) — so at most `max_text_length()` = 8 characters.
MIN_MODULE_MM = 1.0
MODULE_STEP_MM = 0.2  # every element and quiet zone a whole number of the texture's 0.1 mm pixels
LOW_QUIET_MM = 5.0
LOW_GRID_MM = 5.0  # random widths are multiples of this, so textures stay pixel-exact
BAR_HEIGHT_FRACTION = 0.8
DEFAULT_PX_PER_MM = 10


@dataclass(frozen=True)
class Pattern:
    """One printed bar pattern on a square of side `size_mm`.

    `intervals` are (is_bar, width_mm) from the left edge of the printed area (the first bar) to its
    right edge (the last bar); the printed area is centred on the square, the rest is quiet zone.
    `period_mm` is T of Table I: narrowest bar + narrowest space.
    """

    name: str
    frequency_class: str  # "low", "medium", "high" or "custom"
    intervals: tuple[tuple[bool, float], ...]
    module_mm: float
    period_mm: float
    text: str | None = None
    size_mm: float = PAPER_SQUARE_MM
    # The print is exactly `intervals` (a label the robot printed itself); False for a print of
    # unknown wide:narrow ratio and ink spread (a picture's), which the classifier estimates.
    print_known: bool = True

    @property
    def printed_width_mm(self) -> float:
        return float(sum(width for _, width in self.intervals))

    @property
    def quiet_zone_mm(self) -> float:
        """Width of white on each side of the printed area inside the square."""
        return 0.5 * (self.size_mm - self.printed_width_mm)

    def edges_mm(self) -> np.ndarray:
        """Element boundaries from the printed area's left edge, 0 … printed_width_mm."""
        return np.concatenate([[0.0], np.cumsum([width for _, width in self.intervals])])

    def bar_function(self, u: np.ndarray) -> np.ndarray:
        """Occupancy b(u) ∈ {0, 1} at fractions u ∈ [0, 1] of the printed width (1 = bar)."""
        edges = self.edges_mm() / self.printed_width_mm
        index = np.clip(np.searchsorted(edges, u, side="right") - 1, 0, len(self.intervals) - 1)
        is_bar = np.array([bar for bar, _ in self.intervals])
        return is_bar[index].astype(float)


def intervals_from_modules(modules: str, module_mm: float) -> tuple[tuple[bool, float], ...]:
    """Runs of a '1'/'0' module string as (is_bar, width_mm) intervals."""
    runs: list[tuple[bool, float]] = []
    for symbol in modules:
        is_bar = symbol == "1"
        if runs and runs[-1][0] == is_bar:
            runs[-1] = (is_bar, runs[-1][1] + module_mm)
        else:
            runs.append((is_bar, module_mm))
    return tuple(runs)


def code39_modules(text: str) -> str:
    """python-barcode's Code 39 module string of `text` (start/stop included, no checksum)."""
    if not text:
        raise ValueError("Code 39 text must not be empty")
    try:
        return barcode.codex.Code39(text, add_checksum=False).build()[0]
    except barcode.errors.IllegalCharacterError as error:
        bad = sorted({c for c in text.upper() if c not in barcode.codex.code39.MAP or c == "*"})
        raise ValueError(f"not valid in Code 39: {', '.join(map(repr, bad))} ({error})") from None


def code39_pattern(
    text: str,
    module_mm: float | None = None,
    size_mm: float = PAPER_SQUARE_MM,
    name: str | None = None,
    frequency_class: str = "custom",
    quiet_modules: int = CODE39_QUIET_MODULES,
) -> Pattern:
    """A Code 39 pattern of `text` with narrow module `module_mm` on a `size_mm` square.

    With `module_mm=None` the module is the largest multiple of 0.05 mm that fits the square with
    its quiet zones. Raises ValueError when the symbol and its quiet zones do not fit `size_mm`.
    """
    modules = code39_modules(text)
    needed_modules = len(modules) + 2 * quiet_modules
    if module_mm is None:
        module_mm = round(math.floor(size_mm / needed_modules / 0.05 + 1e-9) * 0.05, 6)
        if module_mm <= 0:
            raise ValueError(f"Code 39 {text!r} cannot fit {size_mm} mm")
    needed_mm = needed_modules * module_mm
    if needed_mm > size_mm + 1e-9:
        raise ValueError(
            f"Code 39 {text!r} is {len(modules)} modules + {2 * quiet_modules} quiet = "
            f"{needed_mm:g} mm at a {module_mm:g} mm module: does not fit {size_mm:g} mm"
        )
    return Pattern(
        name=name or text.upper(),
        frequency_class=frequency_class,
        intervals=intervals_from_modules(modules, module_mm),
        module_mm=module_mm,
        period_mm=2.0 * module_mm,
        text=text.upper(),
        size_mm=size_mm,
    )


def random_bar_pattern(
    rng: np.random.Generator | int,
    name: str = "RANDOM",
    period_mm: float = PAPER_PERIOD_MM["low"],
    size_mm: float = PAPER_SQUARE_MM,
    quiet_mm: float = LOW_QUIET_MM,
    grid_mm: float = LOW_GRID_MM,
    frequency_class: str = "custom",
) -> Pattern:
    """A random bar pattern (Fig. 9 a-c) with smallest period exactly `period_mm`.

    Widths are multiples of `grid_mm` between T/2 and 3T/2; the pattern starts and ends with a bar,
    fills `size_mm - 2 quiet_mm`, and holds at least one bar and one space of width T/2. Same seed,
    same pattern.
    """
    rng = np.random.default_rng(rng)
    narrow = period_mm / 2
    choices = np.arange(narrow, 3 * narrow + 1e-9, grid_mm)
    total = size_mm - 2 * quiet_mm
    while True:
        widths: list[float] = []
        while sum(widths) < total - 1e-9:
            widths.append(float(rng.choice(choices)))
        fits = abs(sum(widths) - total) < 1e-9 and len(widths) % 2 == 1
        if fits and min(widths[0::2]) == narrow and len(widths) > 1 and min(widths[1::2]) == narrow:
            break
    return Pattern(
        name=name,
        frequency_class=frequency_class,
        intervals=tuple((i % 2 == 0, w) for i, w in enumerate(widths)),
        module_mm=narrow,
        period_mm=period_mm,
        size_mm=size_mm,
    )


@functools.cache
def _low_class(seed: int = LOW_CLASS_SEED) -> tuple[Pattern, ...]:
    """Three distinct random patterns drawn in turn from one seeded generator (cached: they are
    immutable, and drawing them costs ~15 ms)."""
    rng = np.random.default_rng(seed)
    grid = np.linspace(0.0, 1.0, 1000)
    patterns: list[Pattern] = []
    while len(patterns) < len(LOW_NAMES):
        candidate = random_bar_pattern(rng, LOW_NAMES[len(patterns)], frequency_class="low")
        b = candidate.bar_function(grid)
        if all(np.mean(np.abs(b - p.bar_function(grid))) > 0.15 for p in patterns):
            patterns.append(candidate)
    return tuple(patterns)


def class_quiet_modules(frequency_class: str) -> int:
    """Quiet zone (narrow modules) of a Code 39 class: the standard 10, medium's reduced 6."""
    return MEDIUM_QUIET_MODULES if frequency_class == "medium" else CODE39_QUIET_MODULES


def class_square_mm(frequency_class: str) -> float:
    """Side of a class's label: the smallest multiple of 10 mm (≥ 100 mm) holding every text of the
    class at Table I's period with the class's quiet zone (low 100, medium 180, high 170 mm)."""
    if frequency_class == "low":
        return PAPER_SQUARE_MM
    module = PAPER_PERIOD_MM[frequency_class] / 2
    longest = max(len(code39_modules(t)) for t in PAPER_TEXTS[frequency_class])
    needed = (longest + 2 * class_quiet_modules(frequency_class)) * module
    return max(PAPER_SQUARE_MM, 10.0 * math.ceil(needed / 10.0 - 1e-9))


@functools.cache
def candidates(frequency_class: str, size_mm: float | None = None) -> tuple[Pattern, ...]:
    """The three patterns of a class (Fig. 9) at Table I's period T.

    `size_mm=None` sizes the class's square with `class_square_mm`; an explicit size that a text
    does not fit raises ValueError.
    """
    if frequency_class not in FREQUENCY_CLASSES:
        raise ValueError(f"unknown class {frequency_class!r}; expected one of {FREQUENCY_CLASSES}")
    if frequency_class == "low":
        if size_mm not in (None, PAPER_SQUARE_MM):
            raise ValueError("the low patterns are drawn for the paper's 100 mm square")
        return _low_class()
    size = class_square_mm(frequency_class) if size_mm is None else size_mm
    module = PAPER_PERIOD_MM[frequency_class] / 2
    return tuple(
        code39_pattern(text, module, size, frequency_class=frequency_class,
                       quiet_modules=class_quiet_modules(frequency_class))
        for text in PAPER_TEXTS[frequency_class]
    )


def pattern_names() -> tuple[str, ...]:
    """The nine names of Fig. 9, low to high."""
    return LOW_NAMES + PAPER_TEXTS["medium"] + PAPER_TEXTS["high"]


def pattern_by_name(name: str) -> Pattern:
    """One of the nine patterns of Fig. 9 by name ("LOW-1" … "LOW-3", "A", … "AMHERST")."""
    for frequency_class in FREQUENCY_CLASSES:
        for pattern in candidates(frequency_class):
            if pattern.name == name.upper():
                return pattern
    raise ValueError(f"no pattern named {name!r}; expected one of {pattern_names()}")


def max_text_length(size_mm: float = MAX_LABEL_MM, module_mm: float = MIN_MODULE_MM,
                    quiet_modules: int = CODE39_QUIET_MODULES) -> int:
    """The most Code 39 characters that fit a `size_mm` square at `module_mm` with the quiet
    zones: a character is 16 modules (three wide elements, six narrow, the gap), and start/stop
    add 32 less the last gap."""
    return int((size_mm / module_mm - 2 * quiet_modules + 1) // 16) - 2


def custom_label_module(texts: Sequence[str], size_mm: float = MAX_LABEL_MM) -> float:
    """The module (mm) of a custom label that must hold every one of `texts` on a `size_mm`
    square: the largest multiple of MODULE_STEP_MM at which the longest fits with its quiet zones.

    Each text is checked the same way: a character Code 39 cannot encode, or more characters than
    `max_text_length` — the longest that fits at MIN_MODULE_MM — is a one-line ValueError.
    """
    longest = 0
    most = max_text_length(size_mm)
    for text in texts:
        modules = len(code39_modules(text))
        if len(text) > most:
            raise ValueError(f"Code 39 {text!r} has {len(text)} characters: at most {most} fit the "
                             f"{size_mm:g} mm label (module >= {MIN_MODULE_MM:g} mm, "
                             f"{CODE39_QUIET_MODULES}-module quiet zones)")
        longest = max(longest, modules)
    steps = math.floor(size_mm / (longest + 2 * CODE39_QUIET_MODULES) / MODULE_STEP_MM + 1e-9)
    return round(steps * MODULE_STEP_MM, 6)


def label_pattern(text: str, fit: Sequence[str] = ()) -> Pattern:
    """The pattern a scenario's ``barcode`` names: one of Fig. 9's nine, else Code 39 of `text`.

    A custom text fills the box's face: the MAX_LABEL_MM square with the standard quiet zones and
    the module `custom_label_module` chooses for the longest of `text` and `fit` (the texts it is
    classified among, which then share its module and square), so its period T = 2 × module
    follows from the text. Raises ValueError naming a character that Code 39 cannot encode, or a
    text longer than `max_text_length()`.
    """
    if text.upper() in pattern_names():
        return pattern_by_name(text)
    module = custom_label_module([text, *fit])
    return code39_pattern(text, module, MAX_LABEL_MM)


def _exact_px(length_mm: float, px_per_mm: float, what: str) -> int:
    px = length_mm * px_per_mm
    if abs(px - round(px)) > 1e-6:
        raise ValueError(f"{what} of {length_mm:g} mm is {px:g} px at {px_per_mm} px/mm, not whole")
    return int(round(px))


def texture_image(pattern: Pattern, px_per_mm: float = DEFAULT_PX_PER_MM) -> np.ndarray:
    """The pattern's square as a uint8 grayscale image (0 = bar, 255 = white), rows top-down.

    Every element is a whole number of pixels (ValueError otherwise), so module sizes are exact.
    """
    side = _exact_px(pattern.size_mm, px_per_mm, "square")
    image = np.full((side, side), 255, dtype=np.uint8)
    margin = int(round(0.5 * (1.0 - BAR_HEIGHT_FRACTION) * side))
    column = _exact_px(pattern.quiet_zone_mm, px_per_mm, "quiet zone")
    for is_bar, width_mm in pattern.intervals:
        width = _exact_px(width_mm, px_per_mm, "element")
        if is_bar:
            image[margin : side - margin, column : column + width] = 0
        column += width
    return image


def write_texture_png(
    pattern: Pattern, path: str | Path, px_per_mm: float = DEFAULT_PX_PER_MM
) -> Path:
    """Write `texture_image` to a PNG; returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if not cv2.imwrite(str(path), texture_image(pattern, px_per_mm), [cv2.IMWRITE_PNG_COMPRESSION, 9]):
        raise OSError(f"could not write {path}")
    return path


def write_textured_quad(
    pattern: Pattern,
    directory: str | Path,
    stem: str | None = None,
    px_per_mm: float = DEFAULT_PX_PER_MM,
) -> Path:
    """Write <stem>.png, <stem>.mtl and <stem>.obj: a square quad textured with the pattern.

    The quad is `pattern.size_mm` on a side, in metres, centred on its frame Q, lying in Q's x-y
    plane with its normal +z_Q (the printed side faces +z). Looking along -z_Q with +y_Q up, the
    texture reads normally: its left edge (where the printed area starts) is at x = -s/2, its top at
    y = +s/2, and the bars run along y_Q. To print it on a box face, place Q 0.5 mm proud of the
    face with +z_Q along the face's outward normal . Returns the OBJ's path.
    """
    directory = Path(directory)
    stem = stem or f"barcode_{pattern.name.lower()}"
    write_texture_png(pattern, directory / f"{stem}.png", px_per_mm)
    (directory / f"{stem}.mtl").write_text(
        f"newmtl {stem}\nKa 1 1 1\nKd 1 1 1\nKs 0 0 0\nd 1\nillum 1\nmap_Kd {stem}.png\n"
    )
    h = 0.5 * pattern.size_mm / 1000.0
    (directory / f"{stem}.obj").write_text(
        f"mtllib {stem}.mtl\no {stem}\n"
        f"v {-h} {-h} 0\nv {h} {-h} 0\nv {h} {h} 0\nv {-h} {h} 0\n"
        "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 1\n"
        f"usemtl {stem}\nf 1/1/1 2/2/1 3/3/1\nf 1/1/1 3/3/1 4/4/1\n"
    )
    return directory / f"{stem}.obj"




def candidate_pool(pattern: str, candidates: list[str] | None) -> tuple[Pattern, ...] | None:
    """The candidates a label is classified among: the given Code 39 texts (the label's own added)
    at the label's module on its square — a custom label's module is chosen to fit the longest of
    them (`barcodes.label_pattern`) — or None for the label's paper class (a custom text is then
    read against itself alone)."""
    if not candidates:
        label_pattern(pattern)
        return None
    names = [c.strip() for c in candidates if c.strip()]
    label = label_pattern(pattern, names)
    if label.name not in [n.upper() for n in names]:
        names.append(label.name)
    pool = []
    for name in names:
        pool.append(code39_pattern(name, label.module_mm, label.size_mm, name=name.upper()))
    return tuple(pool)
