"""Classification among three candidates beside zxing-cpp's decoding, below decodability.

    PYTHONPATH=. python scripts/benchmarks/below_decodability.py [--data tests/data/real_code39]
        [--trials 3] [--rendered 20] [--seed 0]

**Pixels per period.** A period is one narrow bar plus one narrow space, two narrow modules at
Code 39's nominal 3:1 wide:narrow ratio: ρ = 2 × W / M px per period, where W is the printed width
in px (first bar's leading edge to last bar's trailing edge) and M the symbol's module count at 3:1
(`barcodes.code39_modules`). This is the reader's `px_per_period` for a decoded symbol and, for a
pattern of one candidate class, the classifier's f·T/Z (`classifier.NYQUIST_PX_PER_PERIOD` = 2 is
its gate). A real print of a lower wide:narrow ratio has a wider narrow module than W / M.

**Symbols.**

- *real*: every image of the real set (`expected.json`) in which `reader.read_barcode` finds the
  symbol and decodes the expected text. The reader's corners (first bar to last bar, top to
  bottom; the reader run once more on that symbol rectified, where it decodes, refines them) are
  grown outward by a 10-module quiet zone and 4 modules more on the left and right
  (border replicated where the image ends) and by 10 % of the bar height on top and bottom, and
  that quadrilateral is
  rectified at the image's own resolution; a seeded sub-pixel shift of up to one target pixel is
  applied; the rectified crop is area-averaged down (`cv2.INTER_AREA`) to each density. Densities
  above the symbol's own ρ are skipped for it (n per density is printed).
- *rendered*: `synthetic.synthesize_view` of seeded random plain Code 39 texts of 4-8 characters,
  each on the simulated label (`barcodes.label_pattern`, fitted to its distractors), fronto-parallel
  at the depth that gives the density, its centre offset by a seeded sub-pixel amount.

Both then get the camera model's blur, noise and 8-bit quantisation
(`camera_model.apply_camera_model` with the default `CameraModel`, seeded per trial; the rendered
view through `synthesize_view`'s `camera`). Per symbol, density and trial:

- *zxing-cpp*: `zxingcpp.read_barcodes` (Code 39) on the degraded image; `zxing ×3` on it enlarged
  three times with cubic interpolation. Correct when a returned text is the expected one (as
  full-ASCII or plain symbol characters); wrong when a text is returned and none is.
- *ours*: the interval-string classifier (`classifier.match_intervals`) among three candidates —
  the true text and two seeded random texts of the same number of symbol characters (so the same
  module count and width) — on the known mid-height scanline from 1.5 px before the first bar to
  1.5 px after the last, read both ways as the reader does (the paper's setting: where the label
  is is known, its text is not decoded); unreadable below 2 px/period. The candidates' print is
  unknown (`Pattern.print_known` False, as `dexter-drake read` gives them): the classifier
  estimates the wide:narrow ratio and bar bias and scores stretch-tolerant templates of that print
  (classifier module docstring, 5a-5d). Correct, wrong (a readable pick that is not the true text)
  or unreadable. *3:1*: the same with the candidates' print taken as known, ideal 3:1 templates
  and the 0.25 limit (the classifier for the robot's own labels).
- *reader*: `reader.read_barcode(image, candidates)` with no pose (print unknown): found,
  classified correctly, wrong picks.

A second table gives, per set and density, the distribution of the true text's score (warped MSE)
and of the best distractor's, and of the relative margin (runner-up − winner) / runner-up where a
distractor won; the classifier's accept limits (`FITTED_MAX_MSE`, `FITTED_MIN_MARGIN`) are read off
it, and a third counts what a grid of limits would accept, over all scored trials — also with the
true text taken out of the pool (the two distractors alone: an accepted one is a wrong pick of a
label that is none of the candidates).

Deterministic for a given `--seed`.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
from pathlib import Path

import cv2
import numpy as np
import zxingcpp

from dexter_drake.app.commands.read import picture_pattern
from dexter_drake.perception.barcodes import code39_modules, code39_pattern, label_pattern
from dexter_drake.perception.camera_model import CameraModel, apply_camera_model, luma
from dexter_drake.perception.classifier import (
    FITTED_MAX_MSE,
    FITTED_MIN_MARGIN,
    NYQUIST_PX_PER_PERIOD,
    match_intervals,
    sample_scanline,
)
from dexter_drake.perception.decoder import symbol_characters
from dexter_drake.perception.reader import read_barcode
from dexter_drake.perception.synthetic import synthesize_view

DATA = Path(__file__).resolve().parents[2] / "tests" / "data" / "real_code39"
DENSITIES = (1.5, 2.0, 2.5, 3.0, 4.0, 5.0)
QUIET_MODULES = 10
EXTRA_MODULES = 4  # crop beyond the quiet zone, so the scanline's rows stay inside the image
ALPHABET = "0123456789ABCDEFGHIJKLMNOPQRSTUVWXYZ-. $/+%"
TEXT_ALPHABET = "0123456789ABCDEFGHIJKLMNOPQRSTUVWXYZ"
CAMERA = CameraModel()


def distractors(symbols: str, rng: np.random.Generator, count: int = 2) -> list[str]:
    """`count` distinct random plain Code 39 texts of len(symbols) characters, none `symbols`."""
    out: list[str] = []
    while len(out) < count:
        text = "".join(rng.choice(list(TEXT_ALPHABET), len(symbols)))
        if text != symbols and text not in out:
            out.append(text)
    return out


def pool(symbols: str, others: list[str]):
    """The three candidates as picture patterns (1 mm module, 10-module quiet zones)."""
    return tuple(picture_pattern(t) for t in [symbols, *others])


def zxing_texts(gray: np.ndarray) -> list[str]:
    results = zxingcpp.read_barcodes(np.ascontiguousarray(gray), formats=zxingcpp.BarcodeFormat.Code39)
    return [r.text for r in results if r.valid]


def grown_quad(corners: np.ndarray, quiet_px: float, pad_px: float) -> np.ndarray:
    """The bars' quadrilateral (TL, TR, BR, BL) grown by `quiet_px` along its width at both ends
    and by `pad_px` along its height at both ends."""
    c = np.asarray(corners, float)
    tl, tr, br, bl = c
    top_dir = (tr - tl) / np.linalg.norm(tr - tl)
    bottom_dir = (br - bl) / np.linalg.norm(br - bl)
    left_dir = (bl - tl) / np.linalg.norm(bl - tl)
    right_dir = (br - tr) / np.linalg.norm(br - tr)
    tl, tr = tl - quiet_px * top_dir, tr + quiet_px * top_dir
    bl, br = bl - quiet_px * bottom_dir, br + quiet_px * bottom_dir
    return np.array([tl - pad_px * left_dir, tr - pad_px * right_dir,
                     br + pad_px * right_dir, bl + pad_px * left_dir])


def _crop(gray: np.ndarray, corners: np.ndarray, printed_px: float, bar_px: float, modules: int):
    """The bars' quadrilateral grown by the quiet zones and `EXTRA_MODULES`, rectified: (crop, its
    homography from the picture, module, quiet zone and extra widths in px, crop width, height)."""
    module_px = printed_px / modules
    quiet_px, extra_px, pad_px = QUIET_MODULES * module_px, EXTRA_MODULES * module_px, 0.1 * bar_px
    quad = grown_quad(corners, quiet_px + extra_px, pad_px)
    width, height = printed_px + 2 * (quiet_px + extra_px), bar_px + 2 * pad_px
    target = np.float32([[0, 0], [width, 0], [width, height], [0, height]])
    H = cv2.getPerspectiveTransform(quad.astype(np.float32), target)
    crop = cv2.warpPerspective(gray, H, (int(round(width)), int(round(height))), flags=cv2.INTER_LINEAR,
                               borderMode=cv2.BORDER_REPLICATE)
    return crop, H, module_px, quiet_px, extra_px, width, height


def real_symbols(data: Path) -> tuple[list[dict], list[str]]:
    """Each decodable real symbol: its rectified crop (quiet zones included), native ρ, texts."""
    kept, skipped = [], []
    for entry in json.loads((data / "expected.json").read_text()):
        image = cv2.imread(str(data / entry["file"]), cv2.IMREAD_COLOR)
        gray = luma(image[..., ::-1])
        text = entry["text"]
        symbols = symbol_characters(text)
        reading = read_barcode(gray)
        if not reading.found or reading.decoded not in (text, symbols):
            skipped.append(entry["file"])
            continue
        modules = len(code39_modules(symbols))
        corners, printed_px, bar_px = reading.corners_px, reading.printed_width_px, reading.bar_height_px
        for refine in (True, False):
            crop, H, module_px, quiet_px, extra_px, width, height = _crop(
                gray, corners, printed_px, bar_px, modules)
            if not refine:
                break
            # The reader once more on the rectified crop (an outer bar it missed in the picture is
            # often found there); its corners, mapped back, crop the symbol again.
            framed = cv2.copyMakeBorder(crop, 12, 12, 12, 12, cv2.BORDER_REPLICATE)
            again = read_barcode(framed)
            if not again.found or again.decoded not in (text, symbols):
                break
            inside = (again.corners_px - 12.0).reshape(-1, 1, 2).astype(np.float32)
            corners = cv2.perspectiveTransform(inside, np.linalg.inv(H)).reshape(4, 2).astype(float)
            c = corners
            printed_px = 0.5 * float(np.linalg.norm(c[1] - c[0]) + np.linalg.norm(c[2] - c[3]))
            bar_px = 0.5 * float(np.linalg.norm(c[3] - c[0]) + np.linalg.norm(c[2] - c[1]))
        kept.append({"file": entry["file"], "text": text, "symbols": symbols, "crop": crop,
                     "rho": 2.0 * module_px, "width": width, "height": height, "extra": extra_px,
                     "quiet": quiet_px})
    return kept, skipped


def degrade_real(symbol: dict, rho: float, rng: np.random.Generator):
    """The crop at `rho` px/period through the camera model: (uint8 image, the same framed for the
    reader, the first bar's leading edge and the last bar's trailing edge at mid-height, px)."""
    scale = rho / symbol["rho"]
    shift = rng.uniform(0.0, 1.0, 2) / scale  # up to one target pixel, in crop pixels
    crop = symbol["crop"]
    M = np.float32([[1, 0, shift[0]], [0, 1, shift[1]]])
    shifted = cv2.warpAffine(crop, M, (crop.shape[1], crop.shape[0]), flags=cv2.INTER_LINEAR,
                             borderMode=cv2.BORDER_REPLICATE)
    w, h = symbol["width"] * scale, symbol["height"] * scale
    small = cv2.resize(shifted, (max(int(round(w)), 8), max(int(round(h)), 8)), interpolation=cv2.INTER_AREA)
    # Crop pixel (x, y) (edges at integers) lands at x*sx - 0.5 in the small image's centre convention.
    sx, sy = small.shape[1] / crop.shape[1], small.shape[0] / crop.shape[0]
    v = (0.5 * symbol["height"] + shift[1]) * sy - 0.5
    bars = symbol["extra"] + symbol["quiet"]  # crop px from its left edge to the first bar
    start = np.array([(bars + shift[0]) * sx - 0.5, v])
    end = np.array([(symbol["width"] - bars + shift[0]) * sx - 0.5, v])
    degraded = apply_camera_model(small, CAMERA, rng)
    # A 12 px light frame of the crop's own replicated border around it, for the reader's search.
    framed = cv2.copyMakeBorder(degraded, 12, 12, 12, 12, cv2.BORDER_REPLICATE)
    return degraded, framed, start, end


def rendered_texts(count: int, rng: np.random.Generator) -> list[tuple[str, list[str]]]:
    out = []
    for _ in range(count):
        length = int(rng.integers(4, 9))
        text = "".join(rng.choice(list(TEXT_ALPHABET), length))
        out.append((text, distractors(text, rng)))
    return out


def degrade_rendered(text: str, others: list[str], rho: float, rng: np.random.Generator):
    """A label of `text` rendered at `rho` px/period through the camera model: (gray image, the
    first bar's leading edge and the last bar's trailing edge at mid-height in px, candidates at
    the label's module and square)."""
    label = label_pattern(text, others)
    candidates = tuple(code39_pattern(t, label.module_mm, label.size_mm, name=t) for t in [text, *others])
    f_px = 837.0
    depth_m = f_px * label.period_mm / (1000.0 * rho)
    side_px = label.size_mm * f_px / depth_m / 1000.0
    size = (int(side_px + 40), int(side_px + 40))
    centre = (0.5 * (size[1] - 1) + rng.uniform(-0.5, 0.5), 0.5 * (size[0] - 1) + rng.uniform(-0.5, 0.5))
    view = synthesize_view(label, depth_m, f_px, size, centre, CAMERA, rng)
    gray = np.clip(np.rint(luma(view.image)), 0, 255).astype(np.uint8)
    quiet = np.array([label.quiet_zone_mm * view.px_per_mm, 0.0])
    return gray, view.scanline_px[0] + quiet, view.scanline_px[1] - quiet, candidates


def classify_known(gray: np.ndarray, start: np.ndarray, end: np.ndarray, candidates, rho: float):
    """The classifier on the known mid-height scanline, as the reader runs it on a found symbol:
    the profile from 1.5 px before the first bar to 1.5 px after the last (5 rows 1 px apart), read
    both ways, the lower least MSE kept; unreadable below `NYQUIST_PX_PER_PERIOD`."""
    if rho < NYQUIST_PX_PER_PERIOD:
        return None
    direction = (end - start) / np.linalg.norm(end - start)
    sampled = sample_scanline(luma(gray), start - 1.5 * direction, end + 1.5 * direction)
    if sampled is None:
        return None
    profile, spacing = sampled
    results = [match_intervals(p, spacing, candidates, rho) for p in (profile, profile[::-1])]
    return min(results, key=lambda r: min(r.mse.values(), default=np.inf))


class Tally:
    def __init__(self):
        self.n = 0
        self.counts: dict[str, int] = {}
        self.scores: list[tuple[float, ...]] = []  # (true text's, the distractors' ascending)

    def add(self, **outcome: bool) -> None:
        for key, value in outcome.items():
            self.counts[key] = self.counts.get(key, 0) + int(value)

    def share(self, key: str) -> str:
        return f"{100.0 * self.counts.get(key, 0) / max(self.n, 1):.0f} %"

    def count(self, key: str) -> int:
        return self.counts.get(key, 0)


def trial(gray, framed, start, end, rho, candidates, accepted: set[str], true_name: str,
          tally: Tally) -> None:
    tally.n += 1
    texts = zxing_texts(gray)
    big = cv2.resize(gray, None, fx=3, fy=3, interpolation=cv2.INTER_CUBIC)
    texts3 = zxing_texts(big)
    unknown = tuple(dataclasses.replace(c, print_known=False) for c in candidates)
    known = tuple(dataclasses.replace(c, print_known=True) for c in candidates)
    result = classify_known(gray, start, end, unknown, rho)
    picked = result is not None and result.readable
    ideal = classify_known(gray, start, end, known, rho)
    ideal_picked = ideal is not None and ideal.readable
    reading = read_barcode(framed, unknown)
    if result is not None and len(result.mse) == len(candidates):
        others = sorted(m for name, m in result.mse.items() if name != true_name)
        tally.scores.append((result.mse[true_name], *others))
    tally.add(
        zx=any(t in accepted for t in texts),
        zx_wrong=bool(texts) and not any(t in accepted for t in texts),
        zx3=any(t in accepted for t in texts3),
        zx3_wrong=bool(texts3) and not any(t in accepted for t in texts3),
        ours=picked and result.classified_as == true_name,
        ours_wrong=picked and result.classified_as != true_name,
        ideal=ideal_picked and ideal.classified_as == true_name,
        ideal_wrong=ideal_picked and ideal.classified_as != true_name,
        reader_found=reading.found,
        reader=reading.readable and reading.classified_as == true_name,
        reader_wrong=reading.readable and reading.classified_as != true_name,
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=DATA)
    parser.add_argument("--trials", type=int, default=3, help="seeded draws per symbol and density")
    parser.add_argument("--rendered", type=int, default=20, help="rendered texts")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)

    real, skipped = real_symbols(args.data)
    tallies = {("real", rho): Tally() for rho in DENSITIES}
    tallies.update({("rendered", rho): Tally() for rho in DENSITIES})
    for symbol in real:
        candidates = pool(symbol["symbols"], distractors(symbol["symbols"], rng))
        true_name = candidates[0].name
        accepted = {symbol["text"], symbol["symbols"]}
        for rho in DENSITIES:
            if rho > symbol["rho"]:
                continue
            for _ in range(args.trials):
                gray, framed, start, end = degrade_real(symbol, rho, rng)
                trial(gray, framed, start, end, rho, candidates, accepted, true_name, tallies["real", rho])
    for text, others in rendered_texts(args.rendered, rng):
        for rho in DENSITIES:
            for _ in range(args.trials):
                gray, start, end, candidates = degrade_rendered(text, others, rho, rng)
                framed = cv2.copyMakeBorder(gray, 12, 12, 12, 12, cv2.BORDER_REPLICATE)
                trial(gray, framed, start, end, rho, candidates, {text}, text, tallies["rendered", rho])

    print(f"real: {len(real)} symbols read and decoded as given (skipped: {', '.join(skipped) or 'none'}); "
          f"rendered: {args.rendered} texts; {args.trials} seeded draws each; seed {args.seed}")
    print("| set | px/period | n | zxing-cpp | zxing ×3 | ours: correct | ours: wrong | 3:1: correct | "
          "3:1: wrong | reader: found | reader: correct | reader: wrong |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for (name, rho), t in tallies.items():
        print(f"| {name} | {rho:g} | {t.n} | {t.share('zx')} ({t.count('zx_wrong')} wrong) | "
              f"{t.share('zx3')} ({t.count('zx3_wrong')} wrong) | "
              f"{t.share('ours')} | {t.count('ours_wrong')} | "
              f"{t.share('ideal')} | {t.count('ideal_wrong')} | "
              f"{t.share('reader_found')} | {t.share('reader')} | {t.count('reader_wrong')} |")
    print_score_distribution(tallies)


def _q(values, q) -> str:
    return f"{np.percentile(values, q):.3f}" if len(values) else "–"


def print_score_distribution(tallies: dict) -> None:
    """The true text's and the best distractor's warped MSE, and the relative margins of the
    distractors that won, per set and density; then what a grid of accept limits accepts."""
    print()
    print("| set | px/period | scored | true: median | true: 90th % | true: max | best distractor: min | "
          "best distractor: 10th % | distractor won | its MSE: min | its relative margin: max |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for (name, rho), t in tallies.items():
        if not t.scores:
            continue
        true, other = (np.array(v) for v in list(zip(*t.scores, strict=True))[:2])
        lost = other < true
        rel = (true[lost] - other[lost]) / true[lost]
        print(f"| {name} | {rho:g} | {len(true)} | {_q(true, 50)} | {_q(true, 90)} | {true.max():.3f} | "
              f"{other.min():.3f} | {_q(other, 10)} | {int(lost.sum())} | "
              f"{other[lost].min() if lost.any() else float('nan'):.3f} | "
              f"{rel.max() if lost.any() else float('nan'):.3f} |")
    everything = [s for t in tallies.values() for s in t.scores]
    at = {key: t.scores for key, t in tallies.items() if key[1] == 2.5}
    print()
    print("| accept: MSE ≤ | and margin ≥ | correct, all scored | wrong, all scored | "
          "correct at 2.5 px/period, real | rendered | true text absent: a distractor accepted |")
    print("|---|---|---|---|---|---|---|")
    for limit in (0.25, FITTED_MAX_MSE, 0.35):
        for margin in (0.0, 0.1, FITTED_MIN_MARGIN, 0.2):
            def accepted(scores, limit=limit, margin=margin, absent=False):
                out = []
                for true, *others in scores:
                    ranked = sorted(others if absent else [true, *others])
                    win, run = ranked[0], ranked[1]
                    out.append((win <= limit and run - win >= margin * run, true <= others[0]))
                return out
            every = accepted(everything)
            absent = accepted([s for s in everything if len(s) > 2], absent=True)
            shares = []
            for key in (("real", 2.5), ("rendered", 2.5)):
                a = accepted(at.get(key, []))
                shares.append(f"{100.0 * sum(x and ok for x, ok in a) / max(len(a), 1):.0f} %")
            print(f"| {limit:g} | {margin:g} | "
                  f"{100.0 * sum(x and ok for x, ok in every) / max(len(every), 1):.0f} % | "
                  f"{sum(x and not ok for x, ok in every)} | {shares[0]} | {shares[1]} | "
                  f"{100.0 * sum(x for x, _ in absent) / max(len(absent), 1):.0f} % |")


if __name__ == "__main__":
    main()
