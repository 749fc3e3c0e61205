"""The documentation: no internal notes named, no dead links, a runnable API example."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

# Names of notes that live outside the repository. Built from parts so that
# this file does not contain them itself.
FORBIDDEN = tuple(stem + ".md" for stem in ("PHYSICS", "CONTRACT", "STYLE", "REFERENCES")) \
    + (".." + "/" + "shared",)

TEXT_PATTERNS = ("README.md", "CHANGELOG.md", "docs/**/*.md", "bedsim/**/*.py", "tests/**/*.py",
                 "scripts/**/*.py", "configs/*.yaml", "Makefile")

LINK = re.compile(r"\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")
FENCE = re.compile(r"^(```|~~~).*?^\1", re.S | re.M)


def text_files():
    files = set()
    for pattern in TEXT_PATTERNS:
        files.update(p for p in ROOT.glob(pattern) if p.is_file() and "__pycache__" not in p.parts)
    return sorted(files)


def markdown_pages():
    return [ROOT / "README.md"] + sorted((ROOT / "docs").glob("*.md"))


def test_no_file_names_the_internal_notes():
    files = text_files()
    assert ROOT / "README.md" in files and ROOT / "Makefile" in files
    bad = []
    for path in files:
        text = path.read_text(encoding="utf-8", errors="replace")
        for word in FORBIDDEN:
            if word in text:
                bad.append(f"{path.relative_to(ROOT)}: {word}")
    assert not bad, "\n".join(bad)


@pytest.mark.parametrize("page", markdown_pages(), ids=lambda p: str(p.relative_to(ROOT)))
def test_relative_links_point_at_files(page):
    assert page.is_file(), page
    text = FENCE.sub("", page.read_text(encoding="utf-8"))
    dead = []
    for target in LINK.findall(text):
        if re.match(r"^[a-z][a-z0-9+.-]*:", target, re.I) or target.startswith("#"):
            continue  # a URL, mailto: or an anchor on the same page
        path = target.split("#", 1)[0].split("?", 1)[0]
        if not (page.parent / path).exists():
            dead.append(target)
    assert not dead, f"{page.relative_to(ROOT)}: dead links {dead}"


def test_every_docs_page_is_linked_from_the_readme():
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    for page in sorted((ROOT / "docs").glob("*.md")):
        assert f"](docs/{page.name})" in text, page.name
    assert "](CHANGELOG.md)" in text


def api_example() -> str:
    text = (ROOT / "docs" / "api.md").read_text(encoding="utf-8")
    match = re.search(r"^```python\n(.*?)^```", text, re.S | re.M)
    assert match, "docs/api.md has no python block"
    return match.group(1)


@pytest.mark.slow
def test_api_example_runs(tmp_path):
    code = api_example()
    demo = ROOT / "configs" / "demo.yaml"
    assert "configs/demo.yaml" in code
    code = code.replace("configs/demo.yaml", demo.as_posix())
    res = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True,
                         text=True, timeout=900)
    assert res.returncode == 0, res.stderr[-4000:]
    run = tmp_path / "run.nc"
    assert run.is_file()
    import xarray as xr

    with xr.open_dataset(run) as ds:
        assert ds.sizes["particle"] == 60
        assert ds.sizes["time"] >= 2
    float(res.stdout.strip().splitlines()[-1])  # the example prints the mean height [m]
    assert (tmp_path / "pictures" / "run_000002.png").is_file()  # the last of 3 frames
    assert len(list((tmp_path / "vis").glob("run_*.vtu"))) == 3
    assert (tmp_path / "vis" / "run.pvd").is_file()
