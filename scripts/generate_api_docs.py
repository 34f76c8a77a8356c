"""Write docs/api/<layer>.md: one API reference page per layer, every module of it, for mkdocstrings.

    python scripts/generate_api_docs.py          # tests/test_docs.py keeps the pages current
"""

from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
LAYERS = {
    "control": ("The control basis", "The library for any `MultibodyPlant`, one folder per concept: "
                "conditioning fields and kinematics, primitives, limits, composers, the law "
                "language, drivers and the closed loop on any robot."),
    "perception": ("Perception", "Pixels in, findings out."),
    "estimation": ("Estimation", "The Kalman filter and its consistency checks."),
    "robots": ("Robot models", "Loading any URDF or SDFormat model."),
    "dexter": ("Dexter", "Dexter and its world, as one configuration of the control basis."),
    "phases": ("Phases", "The reusable phases of a run."),
    "experiments": ("Experiments", "One module per paper artefact or study; plain data out."),
    "app": ("Application", "The command line, its reports and plots."),
}


def page(layer: str) -> str:
    title, blurb = LAYERS[layer]
    package = ROOT / "dexter_drake" / layer
    modules = sorted(".".join(p.relative_to(package).with_suffix("").parts)
                     for p in package.rglob("*.py") if not p.stem.startswith("_"))
    text = f"# {title}\n\n{blurb}\n\n::: dexter_drake.{layer}\n    options:\n      members: false\n\n"
    folder = None
    for m in modules:
        inner = m.rpartition(".")[0]
        if inner and inner != folder:  # a sub-package: its docstring heads its modules
            text += f"::: dexter_drake.{layer}.{inner}\n    options:\n      members: false\n\n"
        folder = inner
        level = "\n    options:\n      heading_level: 3" if inner else ""
        text += f"::: dexter_drake.{layer}.{m}{level}\n\n"
    return text


if __name__ == "__main__":
    for layer in LAYERS:
        path = ROOT / "docs" / "api" / f"{layer}.md"
        path.write_text(page(layer))
        print(f"wrote {path.relative_to(ROOT)}")
