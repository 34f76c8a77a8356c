"""Every Python block of the README and docs/ runs as written, in a fresh interpreter; on a page
marked `IN_SEQUENCE` (a tutorial, whose steps build on each other) its blocks run one after the
other in one interpreter."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

from dexter_drake.robots.loading import example_robot_data_dir

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
BLOCK = re.compile(r"^```python\n(.*?)^```", re.S | re.M)
IN_SEQUENCE = "<!-- the python blocks of this page run in sequence -->"


def python_blocks():
    for page in PAGES:
        text = page.read_text()
        blocks = [match.group(1) for match in BLOCK.finditer(text)]
        if IN_SEQUENCE in text:
            yield pytest.param("\n".join(blocks), id=f"{page.relative_to(ROOT)}#all")
            continue
        for k, block in enumerate(blocks):
            yield pytest.param(block, id=f"{page.relative_to(ROOT)}#{k}")


@pytest.mark.parametrize("code", list(python_blocks()))
def test_python_block_runs(code, tmp_path):
    # example_robot(...) and example_robot_data_dir() both need the wheel of the [robots] extra.
    if "example_robot" in code and example_robot_data_dir() is None:
        pytest.skip("example-robot-data not installed (the [robots] extra)")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600,
                            cwd=tmp_path)
    assert result.returncode == 0, result.stderr[-2000:]


def test_the_pages_have_python_blocks():
    assert len(list(python_blocks())) >= 1


def test_the_api_reference_lists_every_module():
    import importlib.util

    script = ROOT / "scripts" / "generate_api_docs.py"
    spec = importlib.util.spec_from_file_location("generate_api_docs", script)
    generator = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(generator)
    for layer in generator.LAYERS:
        path = ROOT / "docs" / "api" / f"{layer}.md"
        assert path.read_text() == generator.page(layer), f"{path} is stale: run scripts/generate_api_docs.py"


@pytest.mark.parametrize("anchor,fails", [("#no-such-heading", True), ("#a-heading", False)])
def test_the_strict_build_fails_on_a_link_to_a_missing_heading(anchor, fails, tmp_path):
    """mkdocs.yml's own `strict` and `validation` settings, on a two-page site whose link names a
    heading the other page has (built) or has not (a failed build naming the anchor). Built as
    .ci/run builds the site, without -q: mkdocs 1.6 under -q drops the warnings before strict mode
    counts them, and the build passes."""
    yaml = pytest.importorskip("yaml", reason="mkdocs not installed (the [docs] extra)")
    pytest.importorskip("mkdocs", reason="mkdocs not installed (the [docs] extra)")
    settings = yaml.safe_load((ROOT / "mkdocs.yml").read_text())
    (tmp_path / "docs").mkdir()
    (tmp_path / "docs" / "index.md").write_text(f"# Home\n\nSee [the other page](other.md{anchor}).\n")
    (tmp_path / "docs" / "other.md").write_text("# Other\n\n## A heading\n\ntext\n")
    site = {"site_name": "t", "docs_dir": "docs", "site_dir": "site", "strict": settings["strict"],
            "validation": settings["validation"], "nav": ["index.md", "other.md"]}
    (tmp_path / "mkdocs.yml").write_text(yaml.safe_dump(site))
    result = subprocess.run([sys.executable, "-m", "mkdocs", "build"], cwd=tmp_path,
                            capture_output=True, text=True, timeout=120)
    assert (result.returncode != 0) == fails, result.stderr
    assert ("no-such-heading" in result.stderr) == fails


def _ci_script():
    import importlib.util

    spec = importlib.util.spec_from_file_location("readme_commands", ROOT / ".ci" / "readme_commands.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_ci_runs_the_readmes_two_commands_and_then_what_they_skipped(tmp_path):
    """.ci/run takes the README's commands from its first code block (the install and inspect
    line, the test line), and from the junit report of that test run the tests skipped for a
    missing extra, by node id; a test skipped for another reason is not run again."""
    ci = _ci_script()
    commands = ci.readme_commands((ROOT / "README.md").read_text())
    assert len(commands) == 2 and commands[0].startswith("python3 -m venv .venv && .venv/bin/pip install")
    assert commands[1] == ".venv/bin/python -m pytest -q"
    report = tmp_path / "report.xml"
    report.write_text(
        '<testsuites><testsuite>'
        '<testcase classname="tests.test_docs" name="test_python_block_runs[docs/tutorial.md#all]">'
        '<skipped message="example-robot-data not installed (the [robots] extra)"/></testcase>'
        '<testcase classname="tests.test_limits" name="test_panda"><skipped message="could not import '
        "'cmeel': No module named 'cmeel'\"/></testcase>"
        '<testcase classname="tests.test_bad_input" name="test_x">'
        '<skipped message="root may write anywhere"/></testcase>'
        '<testcase classname="tests.test_cli" name="test_ok"/></testsuite></testsuites>')
    assert ci.skipped_for_an_extra(str(report)) == [
        "tests/test_docs.py::test_python_block_runs[docs/tutorial.md#all]",
        "tests/test_limits.py::test_panda"]
