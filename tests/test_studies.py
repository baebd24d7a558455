"""Parameter studies: sweeps (1-D, 2-D, infeasible marked), the optimiser against a grid."""
import json
import pathlib

import numpy as np
import pytest

from scalf_energy_ros.cli.main import main
from scalf_energy_ros.model.description.config import load_params
from scalf_energy_ros.model.prediction.energy import predict_energy
from scalf_energy_ros.model.errors import InvalidParameterError
from scalf_energy_ros.studies.optimize import (bounds_from_params, energy_cost_of,
                                               optimize_gait, parse_bounds)
from scalf_energy_ros.studies.sweep import parse_values, sweep

REPO = pathlib.Path(__file__).resolve().parents[1]


def test_sweep_1d_is_the_model(robot, gait):
    res = sweep(robot, gait, {"step_height": [0.04, 0.12, 0.2]}, samples_per_cycle=500)
    single = predict_energy(robot, gait.replace(step_height=0.12), samples_per_cycle=500)
    assert res.rows()[1]["energy_cost_j_per_m"] == pytest.approx(float(single.energy_cost), rel=1e-12)


def test_sweep_2d_marks_infeasible(robot, gait):
    res = sweep(robot, gait, {"standing_height": [0.4, 0.6, 0.9], "step_length": [0.2, 0.3]},
                samples_per_cycle=200)
    rows = res.rows()
    assert len(rows) == 6 and res.feasible.shape == (3, 2)
    bad = [r for r in rows if not r["feasible"]]
    assert {r["standing_height"] for r in bad} == {0.4, 0.9}
    assert all(r["energy_cost_j_per_m"] is None and r["reason"] for r in bad)


def test_parse_values_and_ranges():
    np.testing.assert_allclose(parse_values(None, "0.1:0.3:0.1", "x"), [0.1, 0.2, 0.3])
    np.testing.assert_allclose(parse_values("1,2.5", None, "x"), [1, 2.5])
    with pytest.raises(InvalidParameterError, match="step > 0"):
        parse_values(None, "0.3:0.1:0.1", "x")
    # a value that is not a finite number is named, whatever else is given
    with pytest.raises(InvalidParameterError, match=r"finite number \(nan is not\)"):
        parse_values("0.3,nan", None, "x")
    with pytest.raises(InvalidParameterError, match=r"inf is not"):
        parse_values(None, "0:inf:1", "x")


def test_sweep_cli_json_csv_and_plots(tmp_path, capsys):
    assert main(["sweep", "--param", "duty_cycle", "--values", "0.3,0.4,0.5", "--json",
                 "--support", "paper", "--plot", str(tmp_path / "a.png")]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert [r["duty_cycle"] for r in rows] == [0.3, 0.4, 0.5]
    assert min(rows, key=lambda r: r["energy_cost_j_per_m"])["duty_cycle"] == 0.4   # Sec. 5.3
    # the default (trunk) model counts the flight's bounce: beta 0.5 is cheapest, as on the twin
    assert main(["sweep", "--param", "duty_cycle", "--values", "0.3,0.4,0.5", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert min(rows, key=lambda r: r["energy_cost_j_per_m"])["duty_cycle"] == 0.5
    assert main(["sweep", "--param", "step_length", "--range", "0.2:0.3:0.05", "--param",
                 "standing_height", "--values", "0.4,0.6", "--fixed", "gait_cycle=0.6",
                 "--csv", "--plot", str(tmp_path / "b.png")]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert len(lines) == 1 + 3 * 2 and "False" in "".join(lines)
    for name in ("a.png", "b.png"):
        assert (tmp_path / name).read_bytes()[:4] == b"\x89PNG"


@pytest.mark.parametrize("args, message", [
    (["--param", "speed", "--values", "1"], "must be one of"),
    (["--param", "duty_cycle", "--values", "0.5,1.5"], "duty_cycle=1.5 is outside [0.01, 0.99]"),
    (["--param", "duty_cycle", "--range", "a:b:c"], "start:stop:step"),
    (["--param", "duty_cycle"], "one --values or --range per --param"),
])
def test_sweep_bad_input(args, message, capsys):
    assert main(["sweep"] + args) == 2
    assert message in capsys.readouterr().err


@pytest.mark.slow
def test_100x100_sweep_in_one_call(robot, gait):
    res = sweep(robot, gait, {"step_length": np.linspace(0.1, 0.5, 100),
                              "gait_cycle": np.linspace(0.3, 1.2, 100)}, samples_per_cycle=200)
    assert res.feasible.shape == (100, 100) and res.feasible.mean() > 0.9


@pytest.fixture(scope="module")
def bounds(config_path):
    return bounds_from_params(load_params(config_path))


@pytest.mark.parametrize("support", ["paper", "physical"])
@pytest.mark.slow
def test_optimum_beats_a_dense_grid(robot, bounds, support):
    spc = 200
    opt = optimize_gait(robot, 1.0, bounds, support, samples_per_cycle=spc)
    x = np.array([opt.gait.gait_cycle, opt.gait.step_height, opt.gait.standing_height,
                  opt.gait.duty_cycle])
    ours = float(energy_cost_of(robot, x, 1.0, bounds, support, spc)[0])
    axes = [np.linspace(*bounds["gait_cycle"], 25), np.linspace(*bounds["step_height"], 4),
            np.linspace(*bounds["standing_height"], 5), np.linspace(*bounds["duty_cycle"], 25)]
    grid = np.stack([a.ravel() for a in np.meshgrid(*axes, indexing="ij")])
    best = float(energy_cost_of(robot, grid, 1.0, bounds, support, spc).min())
    assert ours <= best * 1.005
    assert opt.prediction["velocity_m_s"] == pytest.approx(1.0)
    for name, (lo, hi) in bounds.items():
        assert lo - 1e-9 <= getattr(opt.gait, name) <= hi + 1e-9


@pytest.mark.slow
def test_optimize_finds_the_narrow_feasible_region_that_tunes_grid_holds(robot, bounds):
    """At 7 m/s one gait of the box's 7^4 grid is feasible (tune's reachability finds it) and
    no member of the search's Sobol population ever was: optimize used to say "no feasible
    gait reaches this speed". It now searches again from the grid's feasible gaits."""
    from scalf_energy_ros.model.description.config import gait_from_params
    from scalf_energy_ros.seek.space import SearchSpace
    from scalf_energy_ros.studies.optimize import PENALTY, SEARCHED, box_grid
    grid = box_grid(bounds, SEARCHED)
    cost = energy_cost_of(robot, grid, 7.0, bounds, "trunk", 100)
    assert (cost < PENALTY).sum() >= 1
    assert SearchSpace(robot, gait_from_params(load_params()), bounds, 7.0, "trunk").reachable()
    opt = optimize_gait(robot, 7.0, bounds, "trunk", samples_per_cycle=200)
    assert opt.prediction["velocity_m_s"] == pytest.approx(7.0)
    assert opt.prediction["energy_cost_j_per_m"] <= cost.min() + 1e-9
    assert predict_energy(robot, opt.gait, "trunk").extras["feasible"]
    for name, (lo, hi) in bounds.items():
        assert lo - 1e-9 <= getattr(opt.gait, name) <= hi + 1e-9


def test_a_ctrl_c_before_any_feasible_gait_is_not_no_feasible_gait(robot, bounds):
    """Interrupted in its first generation at a speed no gait reaches, the search says it was
    interrupted (it used to say "no feasible gait reaches this speed", which it never found
    out)."""
    def ctrl_c(generation, total):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        optimize_gait(robot, 9.0, bounds, "trunk", samples_per_cycle=50, progress=ctrl_c)


def test_the_coarse_grid_spans_the_box_corner_to_corner(bounds):
    from scalf_energy_ros.studies.optimize import SEARCHED, box_grid
    grid = box_grid(bounds, SEARCHED, 3)
    assert grid.shape == (4, 81)
    for row, name in zip(grid, SEARCHED):
        assert sorted(set(row)) == pytest.approx([bounds[name][0], sum(bounds[name]) / 2,
                                                  bounds[name][1]])


@pytest.mark.slow
def test_optimize_cli_json_and_bounds(capsys):
    assert main(["optimize", "--velocity", "1.0", "--bounds", "step_height=0.1:0.2",
                 "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("step_length", "gait_cycle", "step_height", "standing_height", "duty_cycle",
                "velocity_m_s", "energy_cost_j_per_m"):
        assert isinstance(out[key], float)
    assert out["step_height"] >= 0.1 - 1e-9          # the obstacle clearance holds
    assert out["paper_recommended"]["duty_cycle"] == 0.4
    assert out["energy_cost_j_per_m"] < out["paper_recommended"]["energy_cost_j_per_m"]


@pytest.mark.parametrize("args, message", [
    (["--velocity", "0"], "0 is not a speed"),
    (["--velocity", "nan"], "nan is not a speed"),
    (["--velocity", "1", "--bounds", "beta=0:1"], "NAME must be one of"),
    (["--velocity", "1", "--bounds", "duty_cycle=0.6:0.4"], "lo < hi"),
    (["--velocity", "9"], "no feasible gait"),
])
@pytest.mark.slow
def test_optimize_bad_input(args, message, capsys):
    try:
        status = main(["optimize"] + args)
    except SystemExit as exc:          # an option's value argparse refuses (one line, exit 2)
        status = exc.code
    assert status == 2
    assert message in capsys.readouterr().err


def test_parse_bounds_override(bounds):
    b = parse_bounds(["step_height=0.1:0.15"], bounds)
    assert b["step_height"] == (0.1, 0.15) and b["duty_cycle"] == bounds["duty_cycle"]


@pytest.mark.slow
def test_reproduce_renders_study_figures(tmp_path):
    assert main(["reproduce", "--out", str(tmp_path)]) == 0
    names = {p.name for p in tmp_path.glob("*.png")}
    assert {"fig08_foot_trajectory.png", "fig13_step_length.png", "fig17_duty_cycle.png",
            "fig17_duty_cycle_physical.png"} <= names
    assert "Fig. 8" in (tmp_path / "report.md").read_text()


def _trunk_law(robot, v, b, t, h0):
    """v = (S + r dphi(S)) / (beta T): S is what is left of v beta T once the roll is taken."""
    from scalf_energy_ros.model.description.params import Gait
    from scalf_energy_ros.model.equations.support import stance_roll
    travel = v * b * t
    lo, hi = 0.0, travel
    for _ in range(60):           # bisection, independent of the law's fixed point
        s = 0.5 * (lo + hi)
        if s + float(stance_roll(robot, Gait(s, t, 0.08, h0, b))) > travel:
            hi = s
        else:
            lo = s
    return 0.5 * (lo + hi)


@pytest.mark.parametrize("support,law", [
    ("trunk", _trunk_law),
    ("physical", lambda robot, v, b, t, h0: v * b * t),
    ("paper", lambda robot, v, b, t, h0: v * t / 2)])
def test_sweep_at_a_held_speed(capsys, robot, gait, support, law):
    """--velocity: every gait of the grid walks the speed by the support model's own law, its
    S in the row (trunk: the round feet's roll is the rest of v beta T, below 4 % of it); the
    model's cheapest duty cycle at 0.6 m/s is 0.5 (trunk)."""
    assert main(["sweep", "--velocity", "0.6", "--param", "duty_cycle", "--values",
                 "0.35,0.5,0.65", "--param", "gait_cycle", "--values", "0.45,1.0",
                 "--support", support, "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert len(rows) == 6
    for r in rows:
        b, t, h0 = r["duty_cycle"], r["gait_cycle"], gait.standing_height
        assert r["step_length"] == pytest.approx(law(robot, 0.6, b, t, h0), rel=1e-9)
        assert r["velocity_m_s"] == pytest.approx(0.6)
        if support == "trunk":
            assert 0.96 * 0.6 * b * t < r["step_length"] < 0.6 * b * t
    if support == "trunk":
        assert min(rows, key=lambda r: r["energy_cost_j_per_m"])["duty_cycle"] == 0.5


@pytest.mark.parametrize("args", [["--param", "step_length", "--values", "0.2,0.3"],
                                  ["--param", "duty_cycle", "--values", "0.4,0.5",
                                   "--fixed", "step_length=0.2"]])
def test_a_held_speed_refuses_a_step_length(capsys, args):
    assert main(["sweep", "--velocity", "0.6", *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--velocity" in err[0] and "step" in err[0]


@pytest.mark.parametrize("argv, message", [
    (["--free-base"], "--free-base is for --measure physics"),
    (["--free-base", "--measure", "physics", "--config", str(REPO / "config" / "variant.yaml")],
     "physics.base free needs a rolling hip"),
])
def test_optimize_free_base_refusals_are_one_line(capsys, argv, message):
    """Before any search: the free base without a twin to walk, or on a robot without the
    rolling hip that balances it."""
    assert main(["optimize", "--velocity", "1.0", *argv]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0], err


@pytest.mark.slow
def test_optimize_walks_its_answer_on_the_free_base(capsys, monkeypatch):
    """``--measure physics --free-base``: the optimum is walked on the free twin, whose rolling
    hips work (the balance's share of the joint energy), where the rig holds them (noise
    only); both judged as a `tune` trial."""
    import functools
    from scalf_energy_ros.studies import optimize
    monkeypatch.setattr(optimize, "optimize_gait",
                        functools.partial(optimize.optimize_gait, maxiter=5))
    measured = {}
    for base, extra in (("free", ["--free-base"]), ("rig", [])):
        assert main(["optimize", "--velocity", "1.0", "--measure", "physics", "--json",
                     *extra]) == 0
        measured[base] = json.loads(capsys.readouterr().out)["measured"]
    assert measured["free"]["base"] == "free" and measured["rig"]["base"] == "rig"
    assert measured["free"]["status"] == measured["rig"]["status"] == "ok"
    assert measured["free"]["rolling_hip_share"] > 0.005
    assert measured["rig"]["rolling_hip_share"] < 0.002
    # the same gait, walked free and on the rig: the model predicts both alike
    assert measured["free"]["predicted_energy_cost_j_per_m"] == pytest.approx(
        measured["rig"]["predicted_energy_cost_j_per_m"], rel=1e-12)
