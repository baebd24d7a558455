"""Every expected failure of the command line: exit status 2 and exactly one line
``scalf-energy: error: ...`` naming what is wrong; never a traceback or a usage block."""
import os
import pathlib
import resource
import subprocess
import sys

import pytest

from bag_helpers import make_bag
from scalf_energy_ros.cli.main import main

REPO = pathlib.Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def files(tmp_path_factory, robot, gait):
    d = tmp_path_factory.mktemp("cli_errors")
    make_bag(d / "bag", robot, gait, "mcap", seconds=1.0, odom=False)
    (d / "empty.mcap").write_bytes(b"")
    (d / "no_robot.yaml").write_text("/**:\n  ros__parameters:\n    step_length: 0.2\n")
    (d / "bad_names.yaml").write_text((REPO / "config" / "scalf.yaml").read_text().replace(
        "leg_names: [rf, lf, rh, lh]", "leg_names: 5"))
    (d / "not_yaml.yaml").write_text("/**: [unclosed\n")
    (d / "existing").mkdir()
    os.mkfifo(d / "fifo.mcap")
    return d


CASES = [  # (arguments, words the one error line must contain)
    (["predict", "--step-length", "nan"], "step_length must be a finite number in [0.01, 1] m"),
    (["predict", "--step-length", "5"], "step_length=5.0 is outside [0.01, 1] m"),
    (["predict", "--standing-height", "0.9"], "unreachable"),
    (["predict", "--gait-cycle", "0.1", "--duty-cycle", "0.99"], "swing"),
    (["predict", "--gait-cycle", "1e-9"], "gait_cycle=1e-09 is outside [0.1, 5] s"),
    (["predict", "--samples", "0"], "--samples"),
    (["predict", "--samples", "many"], "not a whole number"),
    (["predict", "--config", "/usr/bin/true"], "not a text"),
    (["predict", "--config", "/nonexistent.yaml"], "No such file"),
    (["predict", "--config", "{d}/existing"], "not a regular file"),
    (["predict", "--config", "{d}/fifo.mcap"], "not a regular file"),
    (["predict", "--config", "{d}/no_robot.yaml"], "missing"),
    (["predict", "--config", "{d}/bad_names.yaml"], "malformed"),
    (["predict", "--config", "{d}/not_yaml.yaml"], "not valid YAML"),
    (["predict", "--support", "moon"], "invalid choice"),
    (["sweep", "--param", "step_length", "--values", "a,b"], "step_length"),
    (["sweep", "--param", "nope", "--values", "1"], "nope"),
    (["sweep", "--param", "step_length", "--values", "0.2", "--samples", "0"], "--samples"),
    (["sweep", "--param", "step_length", "--values", "0.2,0.3", "--plot", "/proc/x.png"],
     "/proc/x.png"),
    (["optimize", "--velocity", "-1"], "velocity"),
    (["optimize", "--velocity", "1", "--seed", "-1"], "--seed"),
    (["optimize", "--velocity", "1", "--bounds", "nope=1:2"], "nope"),
    (["reproduce", "--out", "/proc/x"], "/proc/x"),
    (["analyze", "/nonexistent"], "no such file"),
    (["analyze", "{d}/fifo.mcap"], "not a regular file"),
    (["analyze", "{d}/bag", "--out", "/proc/x"], "/proc/x"),
    (["analyze", "{d}/bag", "--start", "nan"], "--start"),
    (["analyze"], "BAG"),
    (["record", "--out", "{d}/r", "--flush-interval", "nan"], "--flush-interval"),
    (["record", "--out", "{d}/r", "--duration", "-1"], "--duration"),
    (["record", "--out", "{d}/existing"], "exists already"),
    (["recover", "{d}/empty.mcap", "--out", "{d}/rec"], "empty.mcap"),
    (["recover", "{d}/bag", "--out", "/proc/x"], "/proc/x"),
    (["demo", "--duration", "0"], "--duration"),
    (["demo", "--domain-id", "500"], "--domain-id"),
    (["demo", "--free-base", "--robot", "kinematic"], "--free-base is the physics twin's"),
    (["demo", "--foxglove", "0"], "give --dashboard PORT too"),
    (["demo", "--dashboard", "0", "--foxglove", "70000"], "--foxglove"),
    (["dashboard", "--foxglove", "70000"], "--foxglove 70000: must be a TCP port"),
    (["fly"], "invalid choice"),
]


@pytest.mark.parametrize("args, words", CASES, ids=[" ".join(c[0])[:50] for c in CASES])
def test_one_error_line(files, capsys, args, words):
    argv = [a.format(d=files) for a in args]
    try:
        status = main(argv)
    except SystemExit as exc:
        status = exc.code
    out = capsys.readouterr()
    lines = [line for line in out.err.splitlines() if line.strip()]
    errors = [line for line in lines if line.startswith("scalf-energy: error:")]
    assert status == 2, out.err
    assert len(errors) == 1 and "Traceback" not in out.err and "usage:" not in out.err, out.err
    assert words in errors[0], errors[0]


@pytest.mark.slow
def test_full_disk_is_one_error_line(files, tmp_path):
    """A disk that fills up while the report is written (RLIMIT_FSIZE: writes fail EFBIG)."""
    def small_disk():
        resource.setrlimit(resource.RLIMIT_FSIZE, (20_000, 20_000))
    exe = [sys.executable, "-m", "scalf_energy_ros.cli", "analyze", str(files / "bag"),
           "--out", str(tmp_path / "report")]
    r = subprocess.run(exe, capture_output=True, text=True, timeout=120, cwd=REPO,
                       preexec_fn=small_disk)
    errors = [line for line in r.stderr.splitlines() if line.startswith("scalf-energy: error:")]
    assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr[-3000:]
    assert len(errors) == 1 and "File too large" in errors[0], r.stderr
