"""The energy seeker: on a synthetic cost with a known minimum (and noise) it converges within
its budget; on the twin it never ends worse than where it started; every candidate it hands
out is feasible; bad input is one error line and exit 2."""
import json
import math
import subprocess
import sys

import numpy as np
import pytest

from conftest import REPO
from scalf_energy_ros.model.prediction.feasibility import check_feasible
from scalf_energy_ros.model.errors import InvalidParameterError
from scalf_energy_ros.seek.evaluation import Cycle, Evaluation, EvaluationRule, judge
from scalf_energy_ros.seek.seeker import EnergySeeker, SeekError
from scalf_energy_ros.seek.space import SearchSpace, parse_params
from scalf_energy_ros.studies.optimize import bounds_from_params
from scalf_energy_ros.model.description.config import load_params

pytest.importorskip("optuna")
CLI = [sys.executable, "-m", "scalf_energy_ros.cli"]


@pytest.fixture(scope="module")
def bounds():
    return bounds_from_params(load_params(None))


def space_of(robot, gait, bounds, velocity=1.0, params=("gait_cycle", "duty_cycle")):
    return SearchSpace(robot, gait, bounds, velocity, "physical", params)


MINIMUM = {"gait_cycle": 0.62, "duty_cycle": 0.47}


def synthetic(trial, rng, noise):
    """A bowl with its minimum (700 J/m) at MINIMUM, measured with relative noise."""
    g = trial.gait
    d = ((g.gait_cycle - MINIMUM["gait_cycle"]) / 0.3) ** 2 \
        + ((g.duty_cycle - MINIMUM["duty_cycle"]) / 0.2) ** 2
    cost = 700.0 * (1.0 + d) * (1.0 + noise * rng.standard_normal())
    return Evaluation(energy_cost=cost, velocity=1.0, cycles=6)


@pytest.mark.parametrize("noise", [0.0, 0.01])
def test_converges_on_a_known_minimum_within_its_budget(robot, gait, bounds, noise):
    rng = np.random.default_rng(7)
    seeker = EnergySeeker(space_of(robot, gait, bounds), 40, seed=3,
                          priors=[("config", {"gait_cycle": 0.5, "duty_cycle": 0.5})])
    while (trial := seeker.ask()) is not None:
        check_feasible(robot, trial.gait, "physical")          # every candidate is feasible
        assert trial.gait.step_length == pytest.approx(1.0 * trial.gait.gait_cycle
                                                       * trial.gait.duty_cycle / trial.speed_ratio)
        seeker.tell(trial, synthetic(trial, rng, noise))
    assert seeker.evaluations == 40
    best = seeker.best.gait
    true_cost = 700.0 * (1 + ((best.gait_cycle - 0.62) / 0.3) ** 2
                         + ((best.duty_cycle - 0.47) / 0.2) ** 2)
    assert true_cost < 700.0 * 1.03            # within 3 % of the minimum
    start = 700.0 * (1 + (0.12 / 0.3) ** 2 + (0.03 / 0.2) ** 2)
    assert true_cost < start


def test_a_speed_miss_is_measured_again_at_the_corrected_step(robot, gait, bounds):
    """The robot walks 8 % slower than the law: the first measurement misses the band, the
    retry scales S by the measured ratio and counts; later candidates start corrected."""
    seeker = EnergySeeker(space_of(robot, gait, bounds), 6, seed=1,
                          priors=[("config", {"gait_cycle": 0.5, "duty_cycle": 0.5})])
    speeds = []
    while (trial := seeker.ask()) is not None:
        v = 0.92 * seeker.space.law_velocity(trial.gait)
        speeds.append((trial.source, v))
        seeker.tell(trial, judge([Cycle(400.0, v * 0.5, 0.5)] * 9, 1.0, EvaluationRule(),
                                 samples_used=1000))
    assert speeds[0][0] == "config" and speeds[0][1] == pytest.approx(0.92)
    assert speeds[1][0] == "speed retry" and speeds[1][1] == pytest.approx(1.0)
    assert all(abs(v - 1.0) < 0.05 for _, v in speeds[2:])
    assert seeker.best is not None and seeker.best.source in ("speed retry", "search")


def test_falls_and_refusals_never_become_best_and_are_not_retried(robot, gait, bounds):
    seeker = EnergySeeker(space_of(robot, gait, bounds), 5, seed=2)
    first = seeker.ask()
    seeker.tell(first, judge([], 1.0, EvaluationRule(), failure="fell: pitch"))
    second = seeker.ask()
    seeker.refuse(second, "the publisher refused it")
    assert seeker.best is None
    rest = []
    while (trial := seeker.ask()) is not None:
        rest.append(trial.values)
        seeker.tell(trial, Evaluation(energy_cost=800.0, velocity=1.0, cycles=6))
    assert first.values not in rest and second.values not in rest
    assert seeker.best.evaluation.energy_cost == 800.0


def test_judge_counts_only_clean_measurements_at_the_speed():
    rule = EvaluationRule(settle_cycles=2, eval_cycles=3)
    good = [Cycle(400.0, 0.5, 0.5)] * 5
    assert judge(good, 1.0, rule).valid
    assert judge(good, 1.0, rule).energy_cost == pytest.approx(800.0)
    assert "only 2 of 3" in judge(good[:4], 1.0, rule).status
    assert "odometry" in judge(good[:4] + [Cycle(400.0, 0.5, 0.5, on_odometry=False)],
                               1.0, rule).status
    assert "speed 1.200" in judge([Cycle(400.0, 0.6, 0.5)] * 5, 1.0, rule).status
    assert "rejected" in judge(good, 1.0, rule, samples_used=900, samples_rejected=100).status


def test_parse_params_and_the_box():
    assert parse_params("beta,T") == ("gait_cycle", "duty_cycle")
    assert parse_params("H0, H") == ("step_height", "standing_height")
    for bad in ("", "T,T", "S", "T,speed"):
        with pytest.raises(InvalidParameterError):
            parse_params(bad)


def test_unknown_objective_and_no_budget(robot, gait, bounds):
    with pytest.raises(SeekError, match="budget"):
        EnergySeeker(space_of(robot, gait, bounds), 0)
    with pytest.raises(SeekError, match="objective"):
        EnergySeeker(space_of(robot, gait, bounds), 3, objective="pump")
    with pytest.raises(ValueError, match="objective"):
        EvaluationRule(objective="pump")


def test_the_supply_objective_judges_and_ranks_by_what_the_pump_paid(robot, gait, bounds):
    """Both costs are measured; the objective's decides. Cycles whose pump energy was not
    measured (the live monitor's) do not count for the supply objective."""
    rule = EvaluationRule(settle_cycles=1, eval_cycles=4, objective="supply")
    cycles = [Cycle(400.0, 0.5, 0.5, supply_energy=6000.0)] * 5
    ev = judge(cycles, 1.0, rule)
    assert ev.valid and ev.energy_cost == 800.0 and ev.supply_energy_cost == 12000.0
    assert ev.cost == 12000.0
    unmeasured = judge([Cycle(400.0, 0.5, 0.5)] * 5, 1.0, rule)
    assert "pump" in unmeasured.status and not unmeasured.valid
    assert judge([Cycle(400.0, 0.5, 0.5)] * 5, 1.0, EvaluationRule(1, 4)).valid
    seeker = EnergySeeker(space_of(robot, gait, bounds), 2, objective="supply")
    first, second = seeker.ask(), None
    seeker.tell(first, judge(cycles, 1.0, rule))                 # cheap joints, dear pump
    second = seeker.ask()
    dear_joints = [Cycle(500.0, 0.5, 0.5, supply_energy=5000.0)] * 5
    seeker.tell(second, judge(dear_joints, 1.0, rule))
    assert seeker.best is second
    row = second.row()
    assert row["measured_supply_energy_cost_j_per_m"] == 10000.0
    assert row["measured_energy_cost_j_per_m"] == 1000.0


def _cli(*args, timeout=300):
    return subprocess.run(CLI + ["tune", *map(str, args)], capture_output=True, text=True,
                          timeout=timeout)


@pytest.mark.parametrize("args, message", [
    (["--velocity", "9", "--budget", "3"], "no feasible gait reaches 9 m/s"),
    (["--velocity", "1", "--budget", "0"], "--budget"),
    (["--velocity", "1", "--params", "T,speed"], "--params"),
    (["--velocity", "-1"], "-1 is not a speed"),
    (["--velocity", "nan"], "nan is not a speed"),
    (["--velocity", "1", "--free-base", "--config", REPO / "config" / "variant.yaml"],
     "needs a rolling hip"),
    (["--velocity", "1", "--twin-config", REPO / "config" / "variant.yaml"],
     "its cylinders"),
    (["--velocity", "1", "--twin-config", REPO / "no" / "such.yaml"], "such.yaml"),
])
def test_bad_input_is_one_error_line(tmp_path, args, message):
    r = _cli(*args, "--out", tmp_path / "o")
    lines = [line for line in r.stderr.splitlines() if line.strip()]
    assert r.returncode == 2 and len(lines) == 1 and message in lines[0], r.stderr
    assert lines[0].startswith("scalf-energy: error:")


@pytest.mark.slow
def test_tune_on_the_free_base_measures_the_free_twin(tmp_path):
    """`tune --free-base`: the trials walk the free twin (its rolling hips work: the balance's
    share of the joint energy, 0.03 % on the rig's held hips, which only sensor noise reads),
    and a trial that falls is a failed one, never the best."""
    r = _cli("--velocity", "1.0", "--budget", "3", "--settle-cycles", "2", "--eval-cycles", "3",
             "--no-model-prior", "--free-base", "--json", "--out", tmp_path)
    assert r.returncode == 0, r.stderr
    result = json.loads(r.stdout)
    trials = json.loads((tmp_path / "trials.json").read_text())["trials"]
    start = trials[0]
    assert start["source"] == "config" and start["counts"]
    assert start["rolling_hip_share"] > 0.005, start
    best = min((t for t in trials if t["counts"]), key=lambda t: t["measured_energy_cost_j_per_m"])
    assert result["measured_energy_cost_j_per_m"] == pytest.approx(
        best["measured_energy_cost_j_per_m"])
    assert all(t["status"] != "ok" for t in trials if not t["counts"])


@pytest.mark.slow
def test_tune_on_the_twin_is_no_worse_than_where_it_started(tmp_path):
    """A small budget on the twin: the configured gait is measured first, so the best is never
    worse; the files are written, and the best gait loads as the publisher's parameters."""
    r = _cli("--velocity", "1.0", "--budget", "4", "--settle-cycles", "2", "--eval-cycles", "3",
             "--no-model-prior", "--json", "--out", tmp_path)
    assert r.returncode == 0, r.stderr
    result = json.loads(r.stdout)
    trials = json.loads((tmp_path / "trials.json").read_text())["trials"]
    assert result["evaluations"] == 4 and len(trials) >= 4
    # no --support: the installed config's support model (feed-forward, velocity law, priors)
    from scalf_energy_ros.model.description.config import load_params
    assert result["support_model"] == load_params(None)["support_model"] == "trunk"
    start = trials[0]
    assert start["source"] == "config" and start["counts"]
    assert 0.0 <= start["rolling_hip_share"] < 0.002, start     # the rig holds them: noise only
    assert result["measured_energy_cost_j_per_m"] <= start["measured_energy_cost_j_per_m"]
    assert abs(result["measured_velocity_m_s"] - 1.0) <= 0.05
    assert set(result["best_gait"]) == {"step_length", "gait_cycle", "step_height",
                                        "standing_height", "duty_cycle"}
    for name in ("trials.csv", "convergence.png", "measured_vs_predicted.png", "best_gait.yaml"):
        assert (tmp_path / name).stat().st_size > 0
    from scalf_energy_ros.model.description.config import gait_from_params, load_params
    loaded = gait_from_params(load_params(tmp_path / "best_gait.yaml", "trajectory_publisher"))
    assert loaded.as_dict() == pytest.approx(result["best_gait"])
    assert not (tmp_path / "bags").exists()
    assert math.isfinite(start["predicted_energy_cost_j_per_m"])


@pytest.mark.slow
def test_tune_at_the_pump_minimises_what_the_pump_paid(tmp_path):
    """`--objective supply`: every trial is measured at the pump on the twin, the best is
    the cheapest there among the trials that count, and the model's starts are its supply
    optima (the first start predicts less at the pump than the configured gait)."""
    r = _cli("--velocity", "1.0", "--objective", "supply", "--budget", "4", "--settle-cycles",
             "2", "--eval-cycles", "3", "--json", "--out", tmp_path)
    assert r.returncode == 0, r.stderr
    result = json.loads(r.stdout)
    trials = json.loads((tmp_path / "trials.json").read_text())["trials"]
    assert result["objective"] == "supply"
    counted = [t for t in trials if t["counts"]]
    assert counted and all(math.isfinite(t["measured_supply_energy_cost_j_per_m"])
                           for t in counted)
    assert result["measured_supply_energy_cost_j_per_m"] == min(
        t["measured_supply_energy_cost_j_per_m"] for t in counted)
    config, model = trials[0], next(t for t in trials if t["source"].startswith("model"))
    assert config["source"] == "config"
    assert model["predicted_supply_energy_cost_j_per_m"] < \
        config["predicted_supply_energy_cost_j_per_m"]
    assert "at the pump" in (tmp_path / "best_gait.yaml").read_text().splitlines()[0]


@pytest.mark.slow
def test_tune_walks_the_twin_config_and_models_the_config(tmp_path):
    """`--twin-config`: the twin walks a robot 30 kg heavier than the config says (its bag's
    feet carry it: `calibrate` finds 230 kg), while the prediction (and the feed-forward) stay
    the config's."""
    import yaml
    text = (REPO / "config" / "scalf.yaml").read_text()
    heavy = tmp_path / "heavy.yaml"
    heavy.write_text(text.replace("body_mass: 200.0", "body_mass: 230.0", 1))
    assert yaml.safe_load(heavy.read_text())["/**"]["ros__parameters"]["robot"][
        "body_mass"] == 230.0
    common = ["--velocity", "1.0", "--budget", "1", "--settle-cycles", "2", "--eval-cycles",
              "3", "--no-model-prior", "--json", "--keep-bags"]
    first = {}
    for name, extra in (("same", []), ("heavy", ["--twin-config", heavy])):
        r = _cli(*common, *extra, "--out", tmp_path / name)
        assert r.returncode == 0, r.stderr
        first[name] = json.loads((tmp_path / name / "trials.json").read_text())["trials"][0]
    same, loaded = first["same"], first["heavy"]
    assert loaded["predicted_energy_cost_j_per_m"] == pytest.approx(
        same["predicted_energy_cost_j_per_m"])
    assert loaded["measured_energy_cost_j_per_m"] != same["measured_energy_cost_j_per_m"]
    from scalf_energy_ros.cli.main import main
    for name, mass in (("same", 200.0), ("heavy", 230.0)):
        out = tmp_path / f"cal_{name}"
        # the trial settled for 2 cycles (--settle-cycles 2): calibrate leaves out as many
        assert main(["calibrate", str(tmp_path / name / "bags" / "trial_000"), "--out",
                     str(out), "--json", "--skip-cycles", "2"]) == 0
        fitted = json.loads((out / "calibration.json").read_text())["parameters"][
            "robot.body_mass"]["fitted"]
        assert fitted == pytest.approx(mass, abs=1.0)


@pytest.mark.slow
def test_ctrl_c_writes_what_was_found_and_leaves_no_bag(tmp_path):
    """SIGINT while a trial walks: the finished trials are written, the half-written bag of the
    interrupted one is removed, one note line, exit 130."""
    from proc_helpers import interrupt_when
    bags = tmp_path / "bags"

    def third_trial_walks(_proc):
        return any(p.name >= "trial_002" for p in (bags.iterdir() if bags.exists() else []))
    status, out, err = interrupt_when(CLI + ["tune", "--velocity", "1.0", "--budget", "50",
                                             "--no-model-prior", "--out", str(tmp_path)],
                                      third_trial_walks, stop_timeout=60)
    assert status == 130, err
    assert "interrupted after" in err and "Traceback" not in err
    trials = json.loads((tmp_path / "trials.json").read_text())["trials"]
    assert len([t for t in trials if t["status"] != "not measured"]) >= 2
    assert not (tmp_path / "bags").exists() or not any((tmp_path / "bags").iterdir())


@pytest.mark.slow                  # three quick differential evolutions: about 10 s
def test_the_model_starts_the_search_with_and_without_flight(robot, gait, bounds):
    """At 1 m/s the trunk model's best gait with flight phases and its best without cost the
    same within its accuracy (0.2 % apart), so the search starts from both, the model's better
    first; a box on one side of beta 0.5 gives one start."""
    from scalf_energy_ros.model.prediction.energy import predict_energy
    from scalf_energy_ros.seek.priors import model_priors
    space = SearchSpace(robot, gait, bounds, 1.0, "trunk", parse_params("T,beta,H,H0"))
    priors = model_priors(robot, space)
    assert sorted(name for name, _ in priors) == ["model, flight", "model, no flight"]
    beta = {name: values["duty_cycle"] for name, values in priors}
    assert beta["model, flight"] < 0.5 <= beta["model, no flight"] + 1e-6
    costs = [float(predict_energy(robot, space.gait(v), "trunk", samples_per_cycle=200)
                   .energy_cost) for _, v in priors]
    assert costs[0] <= costs[1] * (1 + 1e-3) and costs[1] < 1.02 * costs[0]
    one = SearchSpace(robot, gait, {**bounds, "duty_cycle": (0.5, 0.7)}, 1.0, "trunk",
                      parse_params("T,beta"))
    assert [name for name, _ in model_priors(robot, one)] == ["model"]
