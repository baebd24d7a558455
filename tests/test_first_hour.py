"""What a new user meets in the first hour (issue 24): messages that say what is wrong, values
as they were asked for, output folders without stale files, figures without misleading parts."""
import subprocess
import sys

import pytest

from bag_helpers import make_bag
from proc_helpers import interrupt_at_terminal, interrupt_when
from scalf_energy_ros.cli.main import main

CLI = [sys.executable, "-m", "scalf_energy_ros.cli"]


@pytest.fixture(scope="module")
def bag(tmp_path_factory, robot, gait):
    path = tmp_path_factory.mktemp("first_hour") / "walk"
    make_bag(path, robot, gait, "mcap", seconds=2.0)
    return path


def _one_error(capsys):
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("scalf-energy: error: "), err
    return err[0]


def test_a_window_that_cannot_hold_a_sample_says_why(bag, capsys):
    assert main(["analyze", str(bag), "--start", "5", "--end", "2"]) == 2
    assert "--start 5 s is not before --end 2 s" in _one_error(capsys)
    assert main(["analyze", str(bag), "--start", "500"]) == 2
    line = _one_error(capsys)
    assert "no sample in the window from 500 s to the last" in line
    assert "the bag's samples span 0-1.98" in line


def test_a_swept_range_is_the_values_asked_for(capsys):
    assert main(["sweep", "--param", "duty_cycle", "--range", "0.3:0.7:0.1", "--csv"]) == 0
    rows = capsys.readouterr().out.splitlines()[1:]
    assert [r.split(",")[0] for r in rows] == ["0.3", "0.4", "0.5", "0.6", "0.7"]
    assert main(["sweep", "--param", "step_height", "--range", "0:1e9:1e-9"]) == 2
    assert "more than 100,000" in _one_error(capsys)


def test_a_step_length_from_cmd_vel_reads_as_written(robot, gait):
    from scalf_energy_ros.monitor.speed import StepLengthForSpeed
    speed = StepLengthForSpeed(robot, 0.01, 1.0)
    s = speed.step_length(0.8, gait, "paper")
    assert s == pytest.approx(0.2) and repr(s) == "0.2"


def test_record_refuses_a_missing_parent_and_creates_nothing(tmp_path):
    out = tmp_path / "typo" / "deeper" / "bag"
    r = subprocess.run(CLI + ["record", "--out", str(out), "--duration", "1"],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "does not exist" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "typo").exists()


def test_a_second_demo_replaces_only_the_first_ones_output(tmp_path):
    from scalf_energy_ros.cli.demo import remove_previous_output
    (tmp_path / "bag_20260101_000000").mkdir()
    (tmp_path / "bag_20260101_000000" / "metadata.yaml").write_text("rosbag2_bagfile_information: {}\n")
    (tmp_path / "report").mkdir()
    (tmp_path / "report" / "report.md").write_text("old")
    for name in ("demo_summary.json", "demo_power.png", "scalf_physics_sim.log"):
        (tmp_path / name).write_text("old")
    (tmp_path / "bag_of_mine").mkdir()                 # not a bag: the user's, kept
    (tmp_path / "notes.txt").write_text("mine")
    assert remove_previous_output(tmp_path) == 5
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bag_of_mine", "notes.txt"]


def test_one_bag_gets_no_fleet_figures(bag, tmp_path, capsys):
    assert main(["analyze", str(bag), "--out", str(tmp_path / "out")]) == 0
    capsys.readouterr()
    names = sorted(p.name for p in (tmp_path / "out").glob("*.png"))
    assert names and not any(n.startswith("fleet_") for n in names), names
    md = (tmp_path / "out" / "report.md").read_text()
    assert "# Fleet" not in md              # one bag: no fleet section, no second E_cost
    assert "4 x RF" in md                   # the model's per-cycle figures say what they cover


def test_a_bag_figure_shows_its_start_as_a_date():
    from scalf_energy_ros.plots.bag import _clock_text
    assert _clock_text(1797534021.57) == "2026-12-17 19:00:21.57 UTC"
    assert _clock_text(12.5) == "t = 12.50 s"


def _interrupt_when(args, ready):
    """The CLI with ``args``, Ctrl-C once ``ready(psutil process)`` holds."""
    import psutil
    return interrupt_when(CLI + args, lambda proc: ready(psutil.Process(proc.pid)))


@pytest.mark.slow
def test_ctrl_c_in_optimize_prints_the_best_so_far():
    """Ctrl-C at a terminal once its progress bar shows a finished generation (a CI run's
    Ctrl-C at 4 s of CPU came during the imports): the best gait so far, said to be that and
    not the optimum, exit 130."""
    status, out, err = interrupt_at_terminal(
        CLI + ["optimize", "--velocity", "1.0", "--support", "physical"], r"\b[1-9]\d*/300\b")
    assert status == 130, err
    assert "energy cost J/m" in out and "interrupted after" in err and "best found so far" in err


@pytest.mark.slow
def test_ctrl_c_in_analyze_reports_the_bags_that_finished(tmp_path, robot, gait):
    """A short bag, then four long ones (hard links of one: seconds of work); Ctrl-C once a
    long one is open: the bags finished so far are reported and written, exit 130."""
    import os
    import re
    short = tmp_path / "short"
    make_bag(short, robot, gait, "mcap", seconds=2.0)
    long = tmp_path / "long_0"
    make_bag(long, robot, gait, "mcap", seconds=240.0)
    bags = [short, long]
    for k in range(1, 4):
        copy = tmp_path / f"long_{k}"
        copy.mkdir()
        for f in long.iterdir():
            os.link(f, copy / f.name)
        bags.append(copy)

    def on_a_long_one(p):
        try:
            return any(f.path.startswith(str(tmp_path / "long_")) for f in p.open_files())
        except Exception:  # noqa: BLE001 - the process may be between states
            return False
    status, out, err = _interrupt_when(["analyze", *map(str, bags), "--out",
                                        str(tmp_path / "out")], on_a_long_one)
    assert status == 130, err
    done = int(re.search(r"interrupted during \S+: (\d) of 5 bag\(s\) finished", err).group(1))
    assert 1 <= done <= 4, err
    assert str(short) in out and (tmp_path / "out" / "report.json").exists()
    assert "Traceback" not in err


@pytest.mark.slow
def test_ctrl_c_in_simulate_leaves_no_half_bag(tmp_path):
    out = tmp_path / "sim"
    # Ctrl-C while the twin walks: once the terminal's progress bar shows its simulated seconds
    status, _, err = interrupt_at_terminal(CLI + ["simulate", "--duration", "600", "--out",
                                                  str(out)], r"[1-9][0-9.]*/600")
    assert status == 130 and "interrupted (simulate)" in err, err
    assert not (out / "bag").exists() and "Traceback" not in err


def test_every_option_says_what_it_does():
    """--help of every sub-command: no option without a help text."""
    import argparse
    from scalf_energy_ros.cli.main import build_parser
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    bare = [(name, a.option_strings) for name, sp in sub.choices.items() for a in sp._actions
            if a.option_strings and not a.help]
    assert not bare, bare
