"""The scalf-energy console script: predict, reproduce, and every invalid input (exit 2)."""
import json
import os
import pathlib
import shutil
import subprocess
import sys

import pytest

from scalf_energy_ros.cli.main import main

REPO = pathlib.Path(__file__).resolve().parents[1]


def run_cli(*args):
    """The installed console script when present, else the module (same code)."""
    exe = shutil.which("scalf-energy", path=os.path.dirname(sys.executable))
    cmd = [exe] if exe else [sys.executable, "-m", "scalf_energy_ros.cli"]
    return subprocess.run(cmd + list(args), capture_output=True, text=True, timeout=300)


def test_predict_json_keys_and_values():
    r = run_cli("predict", "--step-length", "0.25", "--gait-cycle", "0.5", "--step-height", "0.08",
                "--standing-height", "0.6", "--duty-cycle", "0.4", "--support", "paper", "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    for key in ("stance_energy_j", "swing_energy_j", "total_energy_j", "energy_cost_j_per_m",
                "mean_power_w", "velocity_m_s"):
        assert isinstance(out[key], float)
    assert out["energy_cost_j_per_m"] == pytest.approx(639.68, rel=0.03)
    assert out["velocity_m_s"] == pytest.approx(1.0)
    assert out["total_energy_j"] == pytest.approx(out["stance_energy_j"] + out["swing_energy_j"])


def test_predict_defaults_from_config(capsys):
    assert main(["predict", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["step_length"] == 0.25 and out["duty_cycle"] == 0.5
    assert out["support_model"] == "trunk"          # the trunk's motion (docs/model.md)
    # at beta 0.5 no flight: the physical model's feet carrying the whole robot (225.36 kg)
    assert main(["predict", "--json", "--support", "physical"]) == 0
    physical = json.loads(capsys.readouterr().out)
    assert physical["velocity_m_s"] == pytest.approx(1.0)          # S / (beta T)
    # the trunk's round feet roll 8.9 mm a stance (0.443 rad of shank times 2 cm): 3.5 % more
    assert out["velocity_m_s"] == pytest.approx(1.0354, abs=5e-4)
    assert out["total_energy_j"] > physical["total_energy_j"]


def test_predict_with_other_config(tmp_path, capsys, config_path):
    text = config_path.read_text().replace("duty_cycle: 0.5 ", "duty_cycle: 0.4 ")
    other = tmp_path / "other.yaml"
    other.write_text(text)
    assert main(["predict", "--json", "--config", str(other)]) == 0
    assert json.loads(capsys.readouterr().out)["duty_cycle"] == 0.4


def test_predict_physical_text(capsys):
    assert main(["predict", "--support", "physical", "--duty-cycle", "0.3"]) == 0
    out = capsys.readouterr().out
    assert "support=physical" in out and "energy cost" in out


@pytest.mark.parametrize("args, message", [
    (["--duty-cycle", "1.0"], r"duty_cycle=1\.0 is outside \[0\.01, 0\.99\] \(see"),
    (["--duty-cycle", "0"], r"duty_cycle=0\.0 is outside \[0\.01, 0\.99\]"),
    (["--step-length", "-0.1"], r"step_length=-0\.1 is outside \[0\.01, 1\] m"),
    (["--gait-cycle", "0"], r"gait_cycle=0\.0 is outside \[0\.1, 5\] s"),
    (["--standing-height", "nan"], r"standing_height must be a finite number in \[0\.2, 0\.95\] m"),
    (["--step-height", "inf"], r"step_height must be a finite number in \[0, 0\.4\] m"),
    (["--standing-height", "0.95"], r"unreachable"),
    (["--standing-height", "0.4"], r"outside its stroke"),
])
def test_invalid_input_one_line_exit_2(args, message, capsys):
    try:
        code = main(["predict"] + args)
    except SystemExit as exc:             # a value outside the rule table: argparse refuses it
        code = exc.code
    assert code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err
    assert err.startswith("scalf-energy: error: ")
    import re
    assert re.search(message, err), err


def test_invalid_input_from_process_has_no_traceback():
    r = run_cli("predict", "--duty-cycle", "1.5")
    assert r.returncode == 2
    assert "Traceback" not in r.stderr and "duty_cycle" in r.stderr
    r = run_cli("predict", "--duty-cycle", "abc")
    assert r.returncode == 2 and "not a number" in r.stderr


def test_bad_config_file(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("just: [a, list")
    assert main(["predict", "--config", str(bad)]) == 2
    assert "not valid YAML" in capsys.readouterr().err
    assert main(["predict", "--config", str(tmp_path / "missing.yaml")]) == 2
    assert "cannot read config" in capsys.readouterr().err


@pytest.mark.slow
def test_reproduce_json_and_report(tmp_path):
    r = run_cli("reproduce", "--json", "--out", str(tmp_path))
    assert r.returncode == 0, r.stderr
    rows = json.loads(r.stdout)
    assert {"table", "parameter", "value", "paper", "ours", "error_pct"} <= set(rows[0])
    tables = {row["table"] for row in rows}
    assert {"Table 5", "Table 6", "Table 7", "Table 8"} <= tables
    assert any(t.startswith("Sec. 5.1") for t in tables) and any("5.3" in t for t in tables)
    assert (tmp_path / "report.md").read_text().count("![Table") == 4
    for n in (5, 6, 7, 8):
        png = tmp_path / f"table_{n}.png"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_version_is_the_packages():
    """--version prints the version package.xml and setup.py give (issue 24)."""
    import re
    import subprocess
    import sys
    from scalf_energy_ros import __version__
    r = subprocess.run([sys.executable, "-m", "scalf_energy_ros.cli", "--version"],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 0 and r.stdout.strip() == f"scalf-energy {__version__}"
    root = __import__("pathlib").Path(__file__).resolve().parents[1]
    assert re.search(rf"<version>{re.escape(__version__)}</version>",
                     (root / "package.xml").read_text())
    assert f'version="{__version__}"' in (root / "setup.py").read_text()


def test_the_demo_figure_shows_the_measured_cost():
    """demo_power.png's energy-cost axis spans what was measured, not only the model +-10 %
    (the twin measures 770-990 J/m against a model of 660: the measured curve was off the
    scale; issue 24 item 1)."""
    import numpy as np
    from scalf_energy_ros.plots.live import cost_axis_limits
    cost = np.r_[[np.nan] * 20, np.linspace(990.0, 770.0, 200), [3000.0]]   # a start-up spike
    predicted = np.full(cost.size, 660.06)
    lo, hi = cost_axis_limits(cost, predicted)
    assert lo <= 660.06 and hi >= 990.0 and hi < 3000.0
    assert cost_axis_limits([np.nan], [0.0]) is None
    assert cost_axis_limits([np.nan], [660.0]) == (0.9 * 660.0, 1.1 * 660.0)
