"""The reader's targets measured on its test sets, written as data and as a page generated from it.

    PYTHONPATH=. python scripts/benchmarks/reader_targets.py            # measure, write both
    PYTHONPATH=. python scripts/benchmarks/reader_targets.py --report   # only the page, from the data

Measured (docs/reader_sets.json), then rendered (docs/reader_sets.md):

1. **Open set.** Every real sample (tests/data/real_code39) as given and turned 90°, 180°, 270°,
   read with candidates (their prints unknown, as `dexter-drake read` gives them): the true text
   and two random texts of its length; the two random texts alone; one random text alone; the true
   text alone. Seeded. For each read the classifier's own scores are kept (the winner's warped MSE,
   its excess over the best text of its length, the runner-up margin), so the page shows what the
   classifier alone would accept at each excess limit — the decoder's text, which settles the class
   wherever it reads one, left out — beside what the reader answers.
2. **Degradations.** `tests/reader_sets.degraded` (32 prints per class): decoded correctly and
   wrong texts, ours (`read_barcode`) beside zxing-cpp on the same pixels.
3. **Without Code 39.** `tests/reader_sets.without_code39`: how many are reported found, ours and
   zxing-cpp.
4. **Speed.** CPU seconds (`time.process_time`) per 640 × 480 image of the degraded sets and the
   real set's 640 × 480 images, ours and zxing-cpp, medians; and the ratio. One image read from
   the shell: wall and CPU seconds of a fresh interpreter.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests"))
DATA = ROOT / "tests" / "data" / "real_code39"
OUT_JSON = ROOT / "docs" / "reader_sets.json"
OUT_MD = ROOT / "docs" / "reader_sets.md"
ALPHABET = "0123456789ABCDEFGHIJKLMNOPQRSTUVWXYZ"
SEED = 26
EXCESS_GRID = (0.01, 0.02, 0.05, 0.1, 1.0)
CHARACTER_GRID = (0.03, 0.05, 0.1, 0.2)


def _real():
    import cv2

    from dexter_drake.perception.camera_model import luma
    from dexter_drake.perception.decoder import symbol_characters

    for entry in json.loads((DATA / "expected.json").read_text()):
        image = cv2.imread(str(DATA / entry["file"]), cv2.IMREAD_COLOR)
        gray = np.clip(np.rint(luma(image[..., ::-1])), 0, 255).astype(np.uint8)
        yield entry["file"], gray, symbol_characters(entry["text"])


def _scores(reading) -> dict:
    mse = reading.mse
    ranked = sorted(mse, key=mse.get)
    return {"winner": ranked[0] if ranked else None, "mse": mse[ranked[0]] if ranked else None,
            "margin": None if not np.isfinite(reading.margin) else float(reading.margin),
            "runner_up": mse[ranked[1]] if len(ranked) > 1 else None,
            "excess": None if not np.isfinite(reading.excess) else float(reading.excess),
            "character_excess": (None if not np.isfinite(reading.character_excess)
                                 else float(reading.character_excess)),
            "answer": reading.classified_as, "decoded": reading.decoded}


OPEN_SET_DEGRADED = ("small", "blur across", "jpeg 10")


def _open_set_items():
    """(set, name, image, text): the real samples as given and turned, and the degraded prints of
    `OPEN_SET_DEGRADED` (where the decoder often fails and the classifier decides)."""
    import reader_sets

    for name, gray, text in _real():
        for turns in range(4):
            yield "real", f"{name} turned {90 * turns}", np.ascontiguousarray(np.rot90(gray, turns)), text
    for kind in OPEN_SET_DEGRADED:
        for sample in reader_sets.degraded(kind):
            yield kind, sample.name, sample.image, sample.text


def measure_open_set() -> list[dict]:
    from dexter_drake.app.commands.read import picture_pattern
    from dexter_drake.perception.reader import read_barcode

    trials = []
    rng = np.random.default_rng(SEED)
    for set_name, name, image, text in _open_set_items():
        others = ["".join(rng.choice(list(ALPHABET), len(text))) for _ in range(2)]
        k = int(rng.integers(len(text)))  # one character changed: a near miss
        near = text[:k] + rng.choice([c for c in ALPHABET if c != text[k]]) + text[k + 1:]
        pools = {"true + 2 random": [text, *others], "2 random": others, "1 random": others[:1],
                 "1 near miss": [near], "true + near miss": [text, near], "true alone": [text]}
        for pool_name, texts in pools.items():
            reading = read_barcode(image, tuple(picture_pattern(t) for t in texts))
            trials.append({"set": set_name, "file": name, "pool": pool_name, "true": text,
                           "true_in_pool": text in texts, **_scores(reading)})
    return trials


def _zxing_texts(gray: np.ndarray) -> list[str]:
    import zxingcpp

    return [r.text for r in zxingcpp.read_barcodes(gray, formats=zxingcpp.BarcodeFormat.Code39) if r.valid]


def measure_degradations() -> dict:
    import reader_sets

    from dexter_drake.perception.reader import read_barcode

    table, times = {}, {"ours": [], "zxing-cpp": []}
    for kind in reader_sets.DEGRADATIONS:
        row = {"n": 0, "ours": 0, "ours_wrong": 0, "zxing": 0, "zxing_wrong": 0}
        for sample in reader_sets.degraded(kind):
            start = time.process_time()
            reading = read_barcode(sample.image)
            times["ours"].append(time.process_time() - start)
            start = time.process_time()
            texts = _zxing_texts(sample.image)
            times["zxing-cpp"].append(time.process_time() - start)
            row["n"] += 1
            row["ours"] += reading.decoded == sample.text
            row["ours_wrong"] += reading.decoded not in (None, sample.text)
            row["zxing"] += sample.text in texts
            row["zxing_wrong"] += any(t != sample.text for t in texts)
        table[kind] = row
    return {"classes": table, "cpu_s": times}


def measure_without_code39() -> dict:
    import reader_sets

    from dexter_drake.perception.reader import read_barcode

    table = {}
    for sample in reader_sets.without_code39():
        kind = sample.name.split(" #")[0]
        row = table.setdefault(kind, {"n": 0, "ours_found": 0, "ours_decoded": 0, "zxing": 0})
        reading = read_barcode(sample.image)
        row["n"] += 1
        row["ours_found"] += reading.found
        row["ours_decoded"] += reading.decoded is not None
        row["zxing"] += bool(_zxing_texts(sample.image))
    return table


def measure_real_speed(passes: int = 3) -> dict:

    from dexter_drake.perception.reader import read_barcode

    images = [g for _, g, _ in _real() if g.shape == (480, 640)]
    times = {"ours": [], "zxing-cpp": []}
    for _ in range(passes):
        for gray in images:
            start = time.process_time()
            read_barcode(gray)
            times["ours"].append(time.process_time() - start)
            start = time.process_time()
            _zxing_texts(gray)
            times["zxing-cpp"].append(time.process_time() - start)
    return {"images": len(images), "cpu_s": times}


def measure_shell(runs: int = 5) -> dict:
    """`dexter-drake read IMAGE` from the shell (a fresh interpreter each run): wall seconds and the
    child's CPU seconds (user + system), per run."""
    import resource
    import subprocess

    image = DATA / "zxing-code39-3-01.png"  # 640 × 480
    wall, cpu = [], []
    for _ in range(runs):
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        start = time.perf_counter()
        subprocess.run([sys.executable, "-m", "dexter_drake.app.cli", "read", str(image)], cwd=ROOT,
                       env={**os.environ, "PYTHONPATH": str(ROOT)}, capture_output=True, check=True)
        wall.append(time.perf_counter() - start)
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu.append(after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime)
    return {"image": image.name, "wall_s": wall, "cpu_s": cpu}


def accepted(trial: dict, excess_limit: float, character_limit: float = float("inf")) -> str | None:
    """What the classifier alone (`classifier._match_unknown_print`'s rule) accepts at an excess
    limit and a worst-character limit: the winner or None."""
    from dexter_drake.perception.classifier import FITTED_MAX_MSE, FITTED_MIN_MARGIN

    if trial["winner"] is None or trial["excess"] is None:
        return None
    runner_up = trial["runner_up"] if trial["runner_up"] is not None else float("inf")
    margin = runner_up - trial["mse"]
    worst = trial.get("character_excess")
    ok = (trial["mse"] <= FITTED_MAX_MSE and trial["excess"] <= excess_limit
          and margin >= FITTED_MIN_MARGIN * runner_up and not (worst is not None and worst > character_limit))
    return trial["winner"] if ok else None


def render(data: dict) -> str:
    from dexter_drake.perception.classifier import FITTED_MAX_CHARACTER_EXCESS, FITTED_MAX_EXCESS

    lines = ["# The reader on its test sets", "",
             "Generated by `scripts/benchmarks/reader_targets.py` from `docs/reader_sets.json` (do not edit "
             "by hand). The sets: `tests/data/real_code39` (SOURCES.md: zxing's and zxing-cpp's samples, "
             "Apache-2.0) and `tests/reader_sets.py` (prints from python-barcode's Code 39 module strings, "
             "degraded in code, seeded; images without Code 39).", "",
             f"Measured at commit `{data['commit']}`, load average {data['load']} (2 shared cores).", ""]
    lines += ["## Open set: candidates that do not hold the printed text", "", (
        "Read with candidates (prints unknown, as `dexter-drake read` gives them): the true text and "
        "two random texts of its length, the two alone, one alone, the true text with one character "
        "changed (a near miss) alone and beside the true text, the true text alone. *Reader*: what "
        "`read_barcode` answers (a decoded text settles the class: the candidate it is, else "
        "`no_match`). *Classifier alone*: what the interval classifier would accept with the decoder "
        "left out, at each limit on the winner's warped MSE above the best Code 39 text of its length "
        f"(*excess*, `classifier.FITTED_MAX_EXCESS` = {FITTED_MAX_EXCESS:g}) and then, at that, on its "
        "worst character's MSE above the best character's at the same place (*worst character*, "
        f"`classifier.FITTED_MAX_CHARACTER_EXCESS` = {FITTED_MAX_CHARACTER_EXCESS:g}). Each cell: "
        "accepted as the true text / accepted as another candidate (a false accept, or with the "
        "true text in the pool a wrong pick). The real samples are read as given and turned 90°, "
        "180°, 270°; the degraded prints are those of the section below."), ""]
    limits = {f"excess ≤ {x:g}": (x, float("inf")) for x in EXCESS_GRID}
    limits |= {f"and worst character ≤ {c:g}": (FITTED_MAX_EXCESS, c) for c in CHARACTER_GRID}
    for set_name in dict.fromkeys(t["set"] for t in data["open_set"]):
        trials = [t for t in data["open_set"] if t["set"] == set_name]
        lines += _open_set_table(set_name, trials, limits)
    lines += _excess_quantiles(data["open_set"], "excess")
    lines += _excess_quantiles(data["open_set"], "character_excess")
    deg = data["degradations"]["classes"]
    lines += ["## Degradations: decoded correctly, ours and zxing-cpp", "",
              "| class | n | ours | ours wrong | zxing-cpp | zxing-cpp wrong |", "|---|---|---|---|---|---|"]
    for kind, row in deg.items():
        lines.append(f"| {kind} | {row['n']} | {row['ours']} | {row['ours_wrong']} | {row['zxing']} | "
                     f"{row['zxing_wrong']} |")
    none = data["without_code39"]
    lines += ["", "## Images without Code 39: reported found", "",
              "| kind | n | ours found | ours decoded | zxing-cpp |", "|---|---|---|---|---|"]
    for kind, row in none.items():
        lines.append(f"| {kind} | {row['n']} | {row['ours_found']} | {row['ours_decoded']} | "
                     f"{row['zxing']} |")
    lines += ["", "## CPU time per 640 × 480 image (median, ms, in process)", "",
              "| set | images | ours | zxing-cpp | ratio |", "|---|---|---|---|---|"]
    for name, block in (("degraded prints", data["degradations"]), ("real samples", data["real_speed"])):
        ours, zx = (1e3 * float(np.median(block["cpu_s"][k])) for k in ("ours", "zxing-cpp"))
        count = len(block["cpu_s"]["ours"])
        lines.append(f"| {name} | {count} | {ours:.1f} | {zx:.1f} | {ours / zx:.1f} |")
    shell = data.get("shell")
    if shell:
        lines += ["", f"One image from the shell (`dexter-drake read {shell['image']}`, a fresh interpreter, "
                  f"{len(shell['wall_s'])} runs): median {float(np.median(shell['wall_s'])):.2f} s wall, "
                  f"{float(np.median(shell['cpu_s'])):.2f} s CPU."]
    return "\n".join(lines) + "\n"


def _open_set_table(set_name: str, trials: list[dict], limits: dict[str, tuple[float, float]]) -> list[str]:
    pools = list(dict.fromkeys(t["pool"] for t in trials))
    n = len(trials) // len(pools)
    lines = [f"**{set_name}** ({n} images)", "",
             "| pool | reader | " + " | ".join(limits) + " |", "|---|---|" + "---|" * len(limits)]
    for pool in pools:
        rows = [t for t in trials if t["pool"] == pool]
        true_answers = sum(t["answer"] == t["true"] for t in rows)
        other = sum(t["answer"] not in (t["true"], "unreadable") for t in rows)
        cells = []
        for excess, character in limits.values():
            picks = [accepted(t, excess, character) for t in rows]
            good = sum(p == t["true"] for p, t in zip(picks, rows, strict=True))
            bad = sum(p is not None and p != t["true"] for p, t in zip(picks, rows, strict=True))
            cells.append(f"{good} / {bad}")
        lines.append(f"| {pool} | {true_answers} / {other} | " + " | ".join(cells) + " |")
    return lines + [""]


def _excess_quantiles(trials: list[dict], key: str) -> list[str]:
    what = {"excess": "excess (warped MSE above the best text of its length)",
            "character_excess": "worst character (its piece's MSE above the best character's there)"}[key]
    lines = [f"The winner's {what}, quantiles over every set:", "",
             "| winner | n | min | 5 % | 50 % | 95 % | max |", "|---|---|---|---|---|---|---|"]
    kinds = (("the true text", lambda t: t["winner"] == t["true"]),
             ("a near miss (one character changed)", lambda t: t["pool"] == "1 near miss"),
             ("a random text", lambda t: t["pool"] in ("1 random", "2 random")))
    for name, chosen in kinds:
        values = [t[key] for t in trials if t["winner"] is not None and t.get(key) is not None and chosen(t)]
        if values:
            q = np.percentile(values, [0, 5, 50, 95, 100])
            lines.append(f"| {name} | {len(values)} | " + " | ".join(f"{v:.4f}" for v in q) + " |")
    return lines + [""]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--report", action="store_true", help="only render the page from the data")
    args = parser.parse_args()
    if not args.report:
        import subprocess

        commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True,
                                text=True).stdout.strip()
        data = {"commit": commit, "load": " ".join(f"{x:.2f}" for x in os.getloadavg()),
                "open_set": measure_open_set(), "degradations": measure_degradations(),
                "without_code39": measure_without_code39(), "real_speed": measure_real_speed(),
                "shell": measure_shell()}
        OUT_JSON.write_text(json.dumps(data, indent=1) + "\n")
    if not OUT_JSON.is_file():
        print(f"error: {OUT_JSON.relative_to(ROOT)} not measured yet; run without --report", file=sys.stderr)
        sys.exit(2)
    OUT_MD.write_text(render(json.loads(OUT_JSON.read_text())))
    print(f"wrote {OUT_MD.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
