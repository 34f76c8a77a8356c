"""The reader's test sets, built in code, seeded (the same images on every run):

- `degraded(kind)`: `PER_CLASS` Code 39 prints of seeded random texts, each degraded one way
  (`DEGRADATIONS`): small, 2.5 px per period (an area-average downscale, no camera blur), contrast
  of 40 and of 20 grey levels, Gaussian noise σ 20, JPEG quality 10, motion blur across the bars
  and along them, the top or the middle third of the bars covered by a dark occluder.
- `without_code39()`: images that hold no Code 39 symbol but are striped or textured: Code 128,
  EAN-13, ITF and Codabar prints, square and sine gratings, a ruler, window blinds, brick, a
  paragraph of text, a checkerboard, a plain grey card (`NONE_KINDS`).

Sources: every symbol's module string comes from python-barcode (MIT License,
https://github.com/WhyNotHugo/python-barcode, the project's dependency): Code 39 without checksum
(narrow 1 module, wide 3), Code 128, EAN-13, ITF, Codabar; the rest is drawn with numpy and OpenCV
(`cv2.putText`'s Hershey font for the text). Nothing is downloaded; the real photographs beside
them are tests/data/real_code39 (SOURCES.md, Apache License 2.0).
"""

from __future__ import annotations

import string
from dataclasses import dataclass

import barcode
import cv2
import numpy as np

from dexter_drake.perception.barcodes import code39_modules

PER_CLASS = 32
SEED = 2026
SHAPE = (480, 640)
ALPHABET = string.digits + string.ascii_uppercase + "-."  # no full-ASCII shifts, no spaces
DEGRADATIONS = ("small", "2.5 px/period", "contrast 40", "contrast 20", "noise 20", "jpeg 10",
                "blur across", "blur along", "top third covered", "middle third covered")
NONE_KINDS = ("code128", "ean13", "itf", "codabar", "square grating", "sine grating", "ruler",
              "blinds", "brick", "text", "checkerboard", "plain")
PER_NONE_KIND = 5
SUPERSAMPLE = 4


@dataclass(frozen=True)
class Sample:
    """One test image: `text` is the Code 39 text printed in it (None: none is)."""

    name: str
    image: np.ndarray  # uint8 gray, SHAPE
    text: str | None


def _background(rng: np.random.Generator) -> np.ndarray:
    """A grey card with a gentle gradient and faint texture, as float at SHAPE."""
    h, w = SHAPE
    level = rng.uniform(120, 190)
    v, u = np.mgrid[0:h, 0:w]
    slope = rng.uniform(-0.04, 0.04, 2)
    texture = cv2.GaussianBlur(rng.normal(0, 6, SHAPE).astype(np.float32), (0, 0), 3.0)
    return level + slope[0] * (u - w / 2) + slope[1] * (v - h / 2) + texture


def _place(canvas: np.ndarray, modules: str, module_px: float, height_px: float,
           rng: np.random.Generator, dark: float = 25.0, white: float = 235.0,
           quiet_modules: int = 10, angle_deg: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """`canvas` with a print of `modules` ('1' bar) at `module_px` per module, `height_px` tall,
    on a white label with its quiet zones, turned by a few degrees, at a random place; drawn at
    `SUPERSAMPLE`× and area-averaged down (the bars' edges are partial pixels, not blurred).
    Returns the image and the bars' corners TL, TR, BR, BL (px)."""
    s = SUPERSAMPLE
    m = module_px * s
    n = len(modules)
    label_w = (n + 2 * quiet_modules) * m
    label_h = height_px * s + 2 * 4 * m
    angle = rng.uniform(-8, 8) if angle_deg is None else angle_deg
    h, w = SHAPE
    reach = 0.5 * (abs(label_w * np.cos(np.deg2rad(angle))) + abs(label_h * np.sin(np.deg2rad(angle))))
    cu = rng.uniform(min(reach / s + 5, w / 2), max(w - reach / s - 5, w / 2))
    cv_ = rng.uniform(min(label_h / s + 5, h / 2), max(h - label_h / s - 5, h / 2))
    big = cv2.resize(canvas.astype(np.float32), (w * s, h * s), interpolation=cv2.INTER_NEAREST)
    label = np.full((int(np.ceil(label_h)), int(np.ceil(label_w))), white, np.float32)
    u = (np.arange(label.shape[1]) + 0.5) / m - quiet_modules
    index = np.floor(u).astype(int)
    bar = (index >= 0) & (index < n)
    bar[bar] = np.array(list(modules))[index[bar]] == "1"
    rows = slice(int(round(4 * m)), int(round(4 * m + height_px * s)))
    label[rows, bar] = dark
    M = cv2.getRotationMatrix2D((label.shape[1] / 2, label.shape[0] / 2), angle, 1.0)
    M[:, 2] += [cu * s - label.shape[1] / 2, cv_ * s - label.shape[0] / 2]
    mask = cv2.warpAffine(np.ones_like(label), M, (w * s, h * s), flags=cv2.INTER_NEAREST)
    warped = cv2.warpAffine(label, M, (w * s, h * s), flags=cv2.INTER_NEAREST)
    big = np.where(mask > 0, warped, big)
    x0, x1 = quiet_modules * m, (quiet_modules + n) * m
    bars = np.array([[x0, rows.start], [x1, rows.start], [x1, rows.stop], [x0, rows.stop]], float)
    corners = (bars @ M[:, :2].T + M[:, 2]) / s
    return cv2.resize(big, (w, h), interpolation=cv2.INTER_AREA), corners


def _to_uint8(image: np.ndarray) -> np.ndarray:
    return np.clip(np.rint(image), 0, 255).astype(np.uint8)


def _motion(image: np.ndarray, length: int, across: bool) -> np.ndarray:
    kernel = np.zeros((length, length), np.float32)
    if across:
        kernel[length // 2, :] = 1.0 / length
    else:
        kernel[:, length // 2] = 1.0 / length
    return cv2.filter2D(image, -1, kernel, borderType=cv2.BORDER_REPLICATE)


def _degraded_one(kind: str, k: int) -> Sample:
    rng = np.random.default_rng([SEED, DEGRADATIONS.index(kind), k])
    text = "".join(rng.choice(list(ALPHABET), int(rng.integers(3, 9))))
    modules = code39_modules(text)
    canvas = _background(rng)
    module_px, height = rng.uniform(2.0, 3.0), rng.uniform(50, 90)
    dark, white = 25.0, 235.0
    if kind == "small":
        module_px, height = rng.uniform(1.3, 1.6), rng.uniform(12, 20)
    elif kind == "2.5 px/period":
        module_px, height = 1.25, rng.uniform(30, 60)
    elif kind.startswith("contrast"):
        swing = float(kind.split()[1])
        white = rng.uniform(140, 200)
        dark = white - swing
        canvas = np.full(SHAPE, white - 0.5 * swing, np.float32) + (canvas - canvas.mean()) * 0.1
    angle = rng.uniform(-8, 8)
    image, corners = _place(canvas, modules, module_px, height, rng, dark, white, angle_deg=angle)
    if kind == "noise 20":
        image = image + rng.normal(0.0, 20.0, SHAPE)
    elif kind == "jpeg 10":
        ok, data = cv2.imencode(".jpg", _to_uint8(image), [cv2.IMWRITE_JPEG_QUALITY, 10])
        image = cv2.imdecode(data, cv2.IMREAD_GRAYSCALE).astype(np.float32)
    elif kind == "blur across":
        image = _motion(image.astype(np.float32), int(round(1.5 * module_px)) | 1, across=True)
    elif kind == "blur along":
        image = _motion(image.astype(np.float32), 15, across=False)
    elif kind.endswith("covered"):
        image = _occluded(image, rng, corners, top=kind.startswith("top"))
    return Sample(f"{kind} #{k}", _to_uint8(image), text)


def _occluded(image: np.ndarray, rng: np.random.Generator, corners: np.ndarray, top: bool
              ) -> np.ndarray:
    """A dark occluder (a thumb's shadow: grey 40-70 with texture) over the top or the middle
    third of the bars (`corners` TL, TR, BR, BL), reaching 15 px past both ends of the symbol."""
    tl, tr, br, bl = corners
    f0, f1 = (0.0, 1.0 / 3.0) if top else (1.0 / 3.0, 2.0 / 3.0)
    left = [tl + f * (bl - tl) for f in (f0 - 0.05 * top, f1)]
    right = [tr + f * (br - tr) for f in (f0 - 0.05 * top, f1)]
    out = (tr - tl) / np.linalg.norm(tr - tl) * 15.0
    quad = np.array([left[0] - out, right[0] + out, right[1] + out, left[1] - out])
    mask = np.zeros(SHAPE, np.uint8)
    cv2.fillConvexPoly(mask, np.rint(quad).astype(np.int32), 1)
    shade = rng.uniform(40, 70) + cv2.GaussianBlur(rng.normal(0, 8, SHAPE).astype(np.float32), (0, 0), 2)
    return np.where(mask > 0, shade, image)


def degraded(kind: str, count: int = PER_CLASS) -> list[Sample]:
    """`count` seeded prints of the degradation `kind` (one of `DEGRADATIONS`)."""
    if kind not in DEGRADATIONS:
        raise ValueError(f"unknown degradation {kind!r}; expected one of {DEGRADATIONS}")
    return [_degraded_one(kind, k) for k in range(count)]


def _symbol_modules(kind: str, rng: np.random.Generator) -> str:
    digits = "".join(rng.choice(list(string.digits), 12))
    if kind == "code128":
        return barcode.get_barcode_class("code128")("".join(rng.choice(list(ALPHABET[:36]), 8))).build()[0]
    if kind == "ean13":
        return barcode.get_barcode_class("ean13")(digits).build()[0]
    if kind == "itf":
        return barcode.get_barcode_class("itf")(digits[:10]).build()[0]
    return barcode.get_barcode_class("codabar")("A" + digits[:8] + "B").build()[0]


def _none_one(kind: str, k: int) -> Sample:
    rng = np.random.default_rng([SEED, 100 + NONE_KINDS.index(kind), k])
    image = _background(rng)
    h, w = SHAPE
    v, u = np.mgrid[0:h, 0:w].astype(np.float32)
    if kind in ("code128", "ean13", "itf", "codabar"):
        image, _ = _place(image, _symbol_modules(kind, rng), rng.uniform(2.0, 3.5), rng.uniform(50, 90), rng)
    elif kind in ("square grating", "sine grating"):
        period, theta = rng.uniform(6, 30), rng.uniform(0, np.pi)
        phase = 2 * np.pi * (u * np.cos(theta) + v * np.sin(theta)) / period
        wave = np.sign(np.sin(phase)) if kind == "square grating" else np.sin(phase)
        image = 128 + 90 * wave
    elif kind == "ruler":
        image[:] = 220
        top = int(rng.uniform(100, 300))
        step = rng.uniform(4, 8)
        for n, x in enumerate(np.arange(20, w - 20, step)):
            length = 60 if n % 10 == 0 else 40 if n % 5 == 0 else 25
            cv2.line(image, (int(x), top), (int(x), top + length), 30, 1)
    elif kind == "blinds":
        slat, gap = rng.uniform(15, 35), rng.uniform(3, 8)
        image = np.where(np.mod(v, slat + gap) < slat, 200.0, 50.0) + 0.05 * (u - w / 2)
    elif kind == "brick":
        course, brick = rng.uniform(18, 30), rng.uniform(40, 70)
        row = np.floor(v / course)
        mortar = (np.mod(v, course) < 3) | (np.mod(u + 0.5 * brick * (row % 2), brick) < 3)
        image = np.where(mortar, 200.0, 90.0 + 20 * rng.standard_normal(SHAPE))
    elif kind == "text":
        page = np.full(SHAPE, 235, np.uint8)
        scale = rng.uniform(0.5, 0.9)
        words = "the quick brown fox jumps over the lazy dog ILLINOIS 1111".split()
        for line in range(int(h / (30 * scale)) - 1):
            sentence = " ".join(rng.choice(words, 8))
            cv2.putText(page, sentence, (10, int(30 * scale * (line + 1))), cv2.FONT_HERSHEY_SIMPLEX,
                        scale, 20, 1, cv2.LINE_AA)
        image = page.astype(np.float32)
    elif kind == "checkerboard":
        square = rng.uniform(15, 50)
        image = np.where((np.floor(u / square) + np.floor(v / square)) % 2 == 0, 220.0, 40.0)
    image = image + rng.normal(0.0, 2.0, SHAPE)
    return Sample(f"{kind} #{k}", _to_uint8(image), None)


def without_code39(per_kind: int = PER_NONE_KIND) -> list[Sample]:
    """`per_kind` seeded images of each of `NONE_KINDS`, none with a Code 39 symbol in it."""
    return [_none_one(kind, k) for kind in NONE_KINDS for k in range(per_kind)]
