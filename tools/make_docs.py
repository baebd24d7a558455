"""Regenerate the figures and examples the docs show, from the package itself (`make docs`).

    python tools/make_docs.py [--out DIR]      # default: docs/ of this checkout

Writes, under DIR:

* ``figures/``: ``scalf-energy reproduce --out`` (Tables 5-8, Figs. 8 and 13-17, report.md) and
  the twin sweeps of docs/physics.md (``twin_duty_cycle.*``, ``twin_gait_cycle.*``: the PNG and
  the sweep's JSON rows);
* ``examples/``: one 20 s walk of the default gait on the twin (``scalf-energy simulate``, fixed
  seed and start time: deterministic) analysed by ``scalf-energy analyze``: its figures and
  ``example.txt``, the analysis as printed, which docs/bags.md shows between its
  ``<!-- example -->`` markers (updated when DIR is docs/).

tests/test_docs_generated.py regenerates into a temporary directory and compares the numbers
(report tables, rows, the printed analysis) with the committed ones, so stale docs fail.
"""
from __future__ import annotations

import argparse
import contextlib
import io
import json
import pathlib
import shutil
import sys
import tempfile

REPO = pathlib.Path(__file__).resolve().parents[1]
START = 1.8e9                     # the example walk's first stamp (2027-01-15 08:00 UTC)
TWIN_SWEEPS = {
    "twin_duty_cycle": ["--param", "duty_cycle", "--values", "0.3,0.4,0.5,0.6,0.7"],
    "twin_gait_cycle": ["--param", "gait_cycle", "--values", "0.4,0.5,0.6,0.8,1.0"],
}
EXAMPLE_FIGURES = ("rf_leg", "cycles", "energy_flow")


def cli(argv) -> str:
    """Run ``scalf-energy argv`` in this process; its standard output (fails on exit != 0)."""
    from scalf_energy_ros.cli.main import main
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        status = main([str(a) for a in argv])
    if status != 0:
        raise SystemExit(f"make_docs: scalf-energy {' '.join(map(str, argv))} exited {status}")
    return buf.getvalue()


def figures(out: pathlib.Path) -> None:
    """The paper's tables and figures, and the twin sweeps."""
    out.mkdir(parents=True, exist_ok=True)
    cli(["reproduce", "--out", out, "--overwrite"])
    for name, grid in TWIN_SWEEPS.items():
        rows = cli(["sweep", *grid, "--measure", "physics", "--duration", "20",
                    "--start-time", START, "--plot", out / f"{name}.png", "--json"])
        (out / f"{name}.json").write_text(rows)


def examples(out: pathlib.Path) -> str:
    """The example walk and its analysis; returns the printed analysis."""
    out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="scalf_docs_") as tmp:
        walk = pathlib.Path(tmp, "walk")
        cli(["simulate", "--duration", "20", "--start-time", START, "--seed", "1", "--out", walk])
        bag = walk / "bag"
        text = cli(["analyze", bag, "--out", pathlib.Path(tmp, "report")])
        text = text.replace(str(bag), "walk/bag").replace(tmp + "/", "")
        for kind in EXAMPLE_FIGURES:
            shutil.copyfile(pathlib.Path(tmp, "report", f"bag_{kind}.png"),
                            out / f"walk_{kind}.png")
        report = json.loads(pathlib.Path(tmp, "report", "report.json").read_text())
    (out / "example.txt").write_text(text)
    (out / "example.json").write_text(json.dumps({"summary": report["summary"],
                                                  "prediction": report["prediction"]},
                                                 indent=1, sort_keys=True) + "\n")
    return text


def embed(doc: pathlib.Path, text: str) -> None:
    """Put ``text`` between the ``<!-- example -->`` and ``<!-- /example -->`` markers."""
    body = doc.read_text()
    head, rest = body.split("<!-- example -->", 1)
    _, tail = rest.split("<!-- /example -->", 1)
    doc.write_text(f"{head}<!-- example -->\n```\n{text.rstrip()}\n```\n<!-- /example -->{tail}")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=pathlib.Path, default=REPO / "docs",
                        help="where to write figures/ and examples/ (default docs/)")
    args = parser.parse_args(argv)
    figures(args.out / "figures")
    text = examples(args.out / "examples")
    if args.out.resolve() == (REPO / "docs").resolve():
        embed(REPO / "docs" / "bags.md", text)
    print(f"make_docs: wrote {args.out}/figures and {args.out}/examples", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
