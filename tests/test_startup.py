"""`dexter-drake --help`, `--version` and `read IMAGE` start without Drake, numba or matplotlib:
the command line imports a command's heavy dependencies only when that command runs."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import dexter_drake

TREE = Path(dexter_drake.__file__).resolve().parents[1]
IMAGE = Path(__file__).parent / "data" / "real_code39" / "zxing-code39-1-3.png"
HEAVY = ("pydrake", "numba", "matplotlib")

# Runs main(argv) and prints, on the last line of stderr, which of HEAVY were imported.
PROBE = f"""
import json, sys
from dexter_drake.app.cli import main
try:
    code = main(json.loads(sys.argv[1]))
finally:
    print(json.dumps([m for m in {HEAVY!r} if m in sys.modules]), file=sys.stderr)
sys.exit(code)
"""


def run_cli(*argv: str) -> tuple[int, str, list[str]]:
    """Exit code, stdout and the heavy modules loaded of `main(argv)` in a fresh interpreter."""
    done = subprocess.run([sys.executable, "-P", "-c", PROBE, json.dumps(list(argv))], cwd=TREE,
                          env={**os.environ, "PYTHONPATH": str(TREE)}, capture_output=True, text=True,
                          timeout=120)
    return done.returncode, done.stdout, json.loads(done.stderr.strip().splitlines()[-1])


def test_help_imports_no_heavy_module():
    code, out, loaded = run_cli("--help")
    assert code == 0 and "usage: dexter-drake" in out
    assert loaded == []


def test_read_imports_no_heavy_module():
    code, out, loaded = run_cli("read", str(IMAGE), "--json")
    assert code == 0 and json.loads(out)["found"] is True
    assert loaded == []


def test_version_is_the_packages():
    code, out, loaded = run_cli("--version")
    assert code == 0 and out == f"dexter-drake {dexter_drake.__version__}\n"
    assert loaded == []
