"""A real Code 39 decoder (zxing-cpp) beside the paper's interval-string classifier (Sec. VI-C).

The paper classifies by least MSE among known candidates; a decoder instead reads the text with no
candidates, and fails rather than guesses.

zxing-cpp always tries Code 39's *full ASCII* reading, in which the pairs `$X`, `%X`, `/X`, `+X`
stand for one ASCII character (`+R` is "r", `%L` is a backslash); it says so by the symbology
identifier `]A4` (ISO/IEC 16388's modifier 4). Our labels print plain Code 39, so a full-ASCII
decode is turned back into the symbol characters it was read from (`symbol_characters`).
"""

from __future__ import annotations

import numpy as np
import zxingcpp

from dexter_drake.perception.camera_model import luma


def _full_ascii_pairs() -> dict[str, str]:
    """ASCII character → the Code 39 pair (or single character) that encodes it in full ASCII."""
    pairs = {chr(0): "%U", chr(127): "%T", " ": " ", "-": "-", ".": ".", "@": "%V", "`": "%W",
             ":": "/Z"}
    for i in range(26):
        letter = chr(ord("A") + i)
        pairs[chr(1 + i)] = "$" + letter  # SOH … SUB
        pairs[letter] = letter
        pairs[chr(ord("a") + i)] = "+" + letter
    for shift, characters, letters in (("%", "\x1b\x1c\x1d\x1e\x1f;<=>?[\\]^_{|}~", "ABCDEFGHIJKLMNOPQRS"),
                                       ("/", "!\"#$%&'()*+,", "ABCDEFGHIJKL")):
        for character, letter in zip(characters, letters, strict=True):
            pairs[character] = shift + letter
    pairs["/"] = "/O"
    for digit in "0123456789":
        pairs[digit] = digit
    return pairs


FULL_ASCII_PAIRS = _full_ascii_pairs()


def symbol_characters(full_ascii_text: str) -> str:
    """The plain Code 39 characters a full-ASCII decode was read from. Where full ASCII has two
    spellings of a character the plain one is returned ("-" for `/M`, "0" for `/P`; DEL, which
    `%T` and `%X`–`%Z` all encode, as `%T`)."""
    return "".join(FULL_ASCII_PAIRS[character] for character in full_ascii_text)


def _full_ascii_readings() -> dict[str, str]:
    """Code 39 pair → the ASCII character it stands for in full ASCII (ISO/IEC 16388 Annex):
    `$A`–`$Z` are 1–26, `%A`–`%E` 27–31, `%F`–`%J` ";<=>?", `%K`–`%O` "[\\]^_", `%P`–`%T`
    "{|}~" and DEL, `%U` NUL, `%V` "@", `%W` "`", `%X`–`%Z` DEL, `/A`–`/O` "!" to "/", `/Z` ":",
    `+A`–`+Z` "a"–"z"."""
    readings: dict[str, str] = {}
    for i, letter in enumerate("ABCDEFGHIJKLMNOPQRSTUVWXYZ"):
        readings["$" + letter] = chr(1 + i)
        readings["+" + letter] = chr(ord("a") + i)
    percent = "\x1b\x1c\x1d\x1e\x1f;<=>?[\\]^_{|}~\x7f\x00@`\x7f\x7f\x7f"
    for letter, character in zip("ABCDEFGHIJKLMNOPQRSTUVWXYZ", percent, strict=True):
        readings["%" + letter] = character
    for letter in "ABCDEFGHIJKLMNO":
        readings["/" + letter] = chr(ord(letter) - 32)
    readings["/Z"] = ":"
    return readings


FULL_ASCII_READINGS = _full_ascii_readings()
SHIFTS = frozenset("$%/+")


def full_ascii_text(symbols: str) -> str | None:
    """The full-ASCII (extended Code 39) reading of the plain symbol characters `symbols`: each of
    `$`, `%`, `/`, `+` and the character after it read as one ASCII character
    (`FULL_ASCII_READINGS`), any other character as itself. None where a shift character is last
    or is followed by a character that makes no pair (such a text is plain Code 39 only)."""
    out, k = [], 0
    while k < len(symbols):
        character = symbols[k]
        if character in SHIFTS:
            pair = symbols[k : k + 2]
            if pair not in FULL_ASCII_READINGS:
                return None
            out.append(FULL_ASCII_READINGS[pair])
            k += 2
        else:
            out.append(character)
            k += 1
    return "".join(out)


def _is_full_ascii(result) -> bool:
    identifier = result.symbology_identifier
    return len(identifier) == 3 and identifier[:2] == "]A" and int(identifier[2], 16) & 4 != 0


def decode_code39(
    image: np.ndarray, region: tuple[float, float, float, float] | None = None
) -> str | None:
    """The text of the first Code 39 symbol zxing-cpp finds, or None.

    `image` is RGB(A) or grayscale; `region` = (u_min, v_min, u_max, v_max) in px crops it first.
    """
    symbols = decode_code39_symbols(image, region)
    return symbols[0][0] if symbols else None


def decode_code39_quads(image: np.ndarray) -> list[tuple[str, np.ndarray]]:
    """(text, zxing-cpp's quadrilateral TL, TR, BR, BL px) of every Code 39 symbol in `image`: for
    a linear symbol the quadrilateral spans the scanlines that read it, not the bars' height."""
    return [(text, corners) for text, corners in _results(image)]


def decode_code39_symbols(
    image: np.ndarray, region: tuple[float, float, float, float] | None = None
) -> list[tuple[str, np.ndarray]]:
    """(text, centre (u, v) px in `image`) of every Code 39 symbol zxing-cpp finds, in its order.

    `image` is RGB(A) or grayscale; `region` = (u_min, v_min, u_max, v_max) in px crops it first
    (the centres stay in the whole image's pixels).
    """
    return [(text, corners.mean(axis=0)) for text, corners in _results(image, region)]


def _results(image: np.ndarray, region: tuple[float, float, float, float] | None = None
             ) -> list[tuple[str, np.ndarray]]:
    """(text, quadrilateral in `image`'s px) of each Code 39 symbol zxing-cpp reads."""
    image = np.asarray(image)
    plain = image.ndim == 2 and image.dtype == np.uint8  # already what zxing-cpp reads
    gray = image if plain else luma(image)
    u_offset = v_offset = 0
    if region is not None:
        u0, v0, u1, v1 = region
        height, width = gray.shape
        u_offset, v_offset = max(int(np.floor(u0)), 0), max(int(np.floor(v0)), 0)
        gray = gray[v_offset : min(int(np.ceil(v1)) + 1, height), u_offset : min(int(np.ceil(u1)) + 1, width)]
        if gray.size == 0:
            return []
    gray = np.ascontiguousarray(gray if plain else np.clip(np.rint(gray), 0, 255).astype(np.uint8))
    symbols = []
    for result in zxingcpp.read_barcodes(gray, formats=zxingcpp.BarcodeFormat.Code39,
                                          text_mode=zxingcpp.TextMode.Plain):
        if result.valid:
            text = symbol_characters(result.text) if _is_full_ascii(result) else result.text
            p = result.position
            corners = [(q.x, q.y) for q in (p.top_left, p.top_right, p.bottom_right, p.bottom_left)]
            symbols.append((text, np.array(corners, float) + [u_offset, v_offset]))
    return symbols
