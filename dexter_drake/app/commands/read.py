"""`dexter-drake read`: the pixels-only barcode reader on image files. For each image: found or
not, the barcode's corners in pixel coordinates (u right, v down; TL, TR, BR, BL), pixels per
period, the class among --candidates, and the text zxing-cpp decodes. The candidates may be any
Code 39 texts, of any length, in full-ASCII Code 39 where they need it, or Fig. 9's pattern names.
With --all, every symbol found is read: the JSON object of an image (the best symbol's reading, as
without --all) gains "symbols", the readings of all of them, that one first; the text output adds a
block for each further symbol.
With --full-ascii, each reading also gives the decoded text read as extended (full-ASCII) Code 39,
where `$`, `%`, `/` and `+` with the character after them stand for one ASCII character ("+A" is
"a"): JSON "decoded_full_ascii" beside "decoded" (which stays the plain symbol characters), null
where nothing was decoded or the text has no full-ASCII reading; the text output adds a line
"full ASCII: ..." where the two readings differ.

Exit code 0 if something was read in every image (without --candidates a text decoded, with them
the symbol classified as one), 1 if in any nothing was (no Code 39 symbol, one too fine to
resolve, one not decoded, or with candidates "no_match"; the output is printed all the same), 2
for bad input: a missing or unreadable image file, one whose header gives no size or more than
8192 × 8192 pixels, one cut short (`app.image_files`), or empty --candidates, reported as one line
before any image is decoded.
"""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

from dexter_drake.app.commands.common import EXIT_NOT_FOUND, CommandError
from dexter_drake.app.image_files import checked_images

PLAIN_CODE39 = frozenset("0123456789ABCDEFGHIJKLMNOPQRSTUVWXYZ-. $/+%")


def picture_pattern(text: str):
    """The pattern a Code 39 `text` of any length prints, for classifying it in a picture: its own
    module (1 mm) and quiet zones, since only the ratios of its elements to its width matter there.
    A text of plain Code 39 characters is printed as such; any other ASCII text in full-ASCII
    Code 39 (`decoder.FULL_ASCII_PAIRS`: "a" is "+A"). ValueError for a character neither encodes."""
    from dexter_drake.perception.barcodes import CODE39_QUIET_MODULES, code39_modules, code39_pattern
    from dexter_drake.perception.decoder import FULL_ASCII_PAIRS

    if set(text) <= PLAIN_CODE39:
        symbols = text
    else:
        bad = sorted({c for c in text if c not in FULL_ASCII_PAIRS})
        if bad:
            raise ValueError(f"not valid in Code 39, even full ASCII: {', '.join(map(repr, bad))}")
        symbols = "".join(FULL_ASCII_PAIRS[c] for c in text)
    size_mm = float(len(code39_modules(symbols)) + 2 * CODE39_QUIET_MODULES)
    return replace(code39_pattern(symbols, module_mm=1.0, size_mm=size_mm, name=text),
                   print_known=False)


def candidate_patterns(text: str | None):
    """The --candidates option as patterns (None: decode only), or CommandError. Each comma-
    separated name (spaces around it dropped) is one of Fig. 9's nine patterns by name, a Code 39
    text that fits the simulated 180 mm label (the label the inspection prints for it), or any
    other Code 39 text (`picture_pattern`); each Code 39 one with its print unknown
    (`Pattern.print_known`), so the classifier fits the picture's wide:narrow ratio and ink spread."""
    from dexter_drake.perception.barcodes import label_pattern, pattern_names

    if text is None:
        return None
    names = [c.strip() for c in text.split(",") if c.strip()]
    if not names:
        raise CommandError("--candidates is empty: give Code 39 texts or paper pattern names, A,B,C")
    patterns = []
    for name in names:
        try:
            if name.upper() in pattern_names():
                patterns.append(label_pattern(name))
            elif set(name) <= PLAIN_CODE39:
                try:
                    patterns.append(label_pattern(name))
                except ValueError:  # longer than the simulated label holds
                    patterns.append(picture_pattern(name))
            else:
                patterns.append(picture_pattern(name))
        except ValueError as e:
            raise CommandError(f"--candidates: {e}") from None
    # A picture's print is not the robot's own: its ratio and ink spread are estimated.
    return tuple(replace(p, print_known=False) if p.text else p for p in patterns)


def full_ascii_fields(reading) -> dict:
    """`--full-ascii`'s JSON field of one reading: {"decoded_full_ascii": the decoded symbol
    characters read as full-ASCII Code 39, or None}."""
    from dexter_drake.perception.decoder import full_ascii_text

    text = reading.decoded
    return {"decoded_full_ascii": None if text is None else full_ascii_text(text)}


def _reading_dict(reading, full_ascii: bool) -> dict:
    from dexter_drake.plain_data import json_safe

    return json_safe({**reading.to_dict(), **(full_ascii_fields(reading) if full_ascii else {})})


def _print_block(path, reading, full_ascii: bool) -> None:
    from dexter_drake.app.report import print_reading

    print_reading(path, reading)
    if full_ascii:
        extended = full_ascii_fields(reading)["decoded_full_ascii"]
        if extended is not None and extended != reading.decoded:
            print(f"  full ASCII: {extended!r}")


def run(args) -> int:
    from dexter_drake.perception.classifier import UNREADABLE
    from dexter_drake.perception.reader import Reading, read_barcode, read_barcodes

    pool = candidate_patterns(args.candidates)
    paths = [Path(p) for p in args.image]
    images = checked_images(paths)  # every file checked before any is decoded; one held at a time
    every = getattr(args, "all", False)
    full_ascii = getattr(args, "full_ascii", False)
    none = Reading(False, classified_as=UNREADABLE if pool else None)
    data, read_all = [], True
    for path, image in zip(paths, images, strict=True):
        symbols = read_barcodes(image, pool) if every else [read_barcode(image, pool)]
        del image
        reading = symbols[0] if symbols else none
        read_all &= was_read(reading)
        if args.json:
            entry = _reading_dict(reading, full_ascii)
            if every:
                entry["symbols"] = [_reading_dict(r, full_ascii) for r in symbols]
            data.append(entry if len(paths) == 1 else {"path": str(path), **entry})
        else:
            _print_block(path, reading, full_ascii)
            for n, other in enumerate(symbols[1:] if every else (), start=2):
                _print_block(f"{path} (symbol {n})", other, full_ascii)
    if args.json:
        print(json.dumps(data[0] if len(paths) == 1 else data, indent=2))
    return 0 if read_all else EXIT_NOT_FOUND


def was_read(reading) -> bool:
    """Something was read: without candidates a text decoded, with them the symbol classified as
    one (a decoded text that is none of them is "no_match", as grep finds no line)."""
    return bool(reading.found and reading.readable)
