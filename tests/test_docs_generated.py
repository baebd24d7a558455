"""The docs' generated figures and examples are not stale: `tools/make_docs.py` regenerated into
a temporary directory gives the numbers that are committed (the reproduction report's table,
the twin sweeps' rows, the example analysis as printed and in JSON), compared as numbers, not
pixels; every figure the docs show exists and is a PNG."""
import json
import pathlib
import re
import subprocess
import sys

import pytest

REPO = pathlib.Path(__file__).resolve().parents[1]
DOCS = REPO / "docs"
NUMBER = re.compile(r"[-+]?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?")


@pytest.fixture(scope="module")
def fresh(tmp_path_factory):
    """The docs regenerated (11 twin walks of 20 s and the reproduction): every test that uses
    it is marked slow, so the fast lane has no twin walk."""
    out = tmp_path_factory.mktemp("docs")
    r = subprocess.run([sys.executable, str(REPO / "tools" / "make_docs.py"), "--out", str(out)],
                       capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stdout + r.stderr
    return out


def _numbers(text: str):
    return [float(v) for v in NUMBER.findall(text)]


def _same_numbers(a: str, b: str, what: str, rel: float = 1e-6) -> None:
    na, nb = _numbers(a), _numbers(b)
    assert len(na) == len(nb), f"{what}: {len(na)} numbers committed, {len(nb)} regenerated"
    for i, (x, y) in enumerate(zip(na, nb)):
        assert x == pytest.approx(y, rel=rel, abs=0.011), (
            f"{what} is stale (run `make docs`): number {i} is {x}, regenerated {y}")


def _same_rows(a, b, what, rel=1e-6):
    assert len(a) == len(b), what
    for ra, rb in zip(a, b):
        assert ra.keys() == rb.keys(), what
        for k in ra:
            if isinstance(ra[k], float) and isinstance(rb[k], float):
                assert ra[k] == pytest.approx(rb[k], rel=rel), (what, k)
            elif k != "bag":
                assert ra[k] == rb[k], (what, k)


@pytest.mark.slow
def test_the_reproduction_report_is_current(fresh):
    _same_numbers((DOCS / "figures" / "report.md").read_text(),
                  (fresh / "figures" / "report.md").read_text(), "docs/figures/report.md")


@pytest.mark.slow
@pytest.mark.parametrize("name", ["twin_duty_cycle", "twin_gait_cycle"])
def test_the_twin_sweeps_are_current(fresh, name):
    _same_rows(json.loads((DOCS / "figures" / f"{name}.json").read_text()),
               json.loads((fresh / "figures" / f"{name}.json").read_text()),
               f"docs/figures/{name}.json")


@pytest.mark.slow
def test_the_example_analysis_is_current_and_shown(fresh):
    committed = (DOCS / "examples" / "example.txt").read_text()
    _same_numbers(committed, (fresh / "examples" / "example.txt").read_text(),
                  "docs/examples/example.txt")
    a = json.loads((DOCS / "examples" / "example.json").read_text())
    b = json.loads((fresh / "examples" / "example.json").read_text())
    for part in ("summary", "prediction"):
        for k, v in a[part].items():
            if isinstance(v, float):
                assert v == pytest.approx(b[part][k], rel=1e-6), (part, k)
    shown = (DOCS / "bags.md").read_text().split("<!-- example -->", 1)[1].split(
        "<!-- /example -->", 1)[0]
    assert committed.strip() in shown, "docs/bags.md does not show docs/examples/example.txt"


def test_every_figure_the_docs_show_exists():
    shown = {(doc.name, m) for doc in [REPO / "README.md", *DOCS.glob("*.md")]
             for m in re.findall(r"!\[[^\]]*\]\(([^)]+\.png)\)", doc.read_text())}
    assert len(shown) >= 12
    for doc, path in shown:
        png = (DOCS / path) if doc != "README.md" else (REPO / path)
        assert png.is_file() and png.read_bytes()[:4] == b"\x89PNG", (doc, path)
