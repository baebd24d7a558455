"""The bus loop's rules in-process (seek.loop.SeekLoop), driven as the node drives it: the
candidate's cycles after its blend are measured; the robot is never left on an unmeasured gait
(a quiet monitor, a spoilt measurement, a pause, the end of the budget); a stalled node is not
a quiet monitor; a refused candidate is a failed trial."""
import pytest

from scalf_energy_ros.model.description.config import load_params
from scalf_energy_ros.seek.evaluation import EvaluationRule
from scalf_energy_ros.seek.loop import Estimate, SeekLoop, same_gait
from scalf_energy_ros.seek.seeker import EnergySeeker
from scalf_energy_ros.seek.space import SearchSpace
from scalf_energy_ros.studies.optimize import bounds_from_params

pytest.importorskip("optuna")
RULE = EvaluationRule(settle_cycles=1, eval_cycles=2)


class Robot:
    """A pretend bus: the publisher applies a commanded gait at once (begin = now, no blend);
    the monitor completes one cycle of ``period`` s per call of ``cycle``."""

    def __init__(self, loop, start, cost=lambda g: 800.0, speed=lambda g: 1.0):
        self.loop, self.gait, self.t = loop, start, 100.0
        self.cost, self.speed = cost, speed
        self.cycles = self.gaps = self.rejected = self.no_odom = 0
        self.commands = []
        loop.on_gait(start, self.t, 0.0)
        self.estimate()

    def estimate(self, **change):
        g = self.gait
        v = self.speed(g)
        self.loop.on_estimate(Estimate(
            cycles_completed=self.cycles, cycles_without_odometry=self.no_odom,
            gaps=self.gaps, samples_used=1000 * self.cycles, samples_rejected=self.rejected,
            cycle_start=self.t - g.gait_cycle, cycle_end=self.t, cycle_distance=v * g.gait_cycle,
            cycle_total_energy=self.cost(g) * v * g.gait_cycle, **change), self.t)

    def tick(self):
        gait = self.loop.tick(self.t)
        if gait is not None:
            self.commands.append(gait)
            self.gait = gait
            self.loop.on_gait(gait, self.t, 0.0)
        return gait

    def cycle(self, **change):
        self.t += float(self.gait.gait_cycle)
        self.cycles += 1
        self.estimate(**change)
        self.tick()


@pytest.fixture
def make(robot, gait):
    bounds = bounds_from_params(load_params(None))

    def build(budget=3, **kw):
        def seeker(start):
            space = SearchSpace(robot, start, bounds, 1.0, "physical", ("gait_cycle",))
            return EnergySeeker(space, budget, seed=1,
                                priors=[("in force", {"gait_cycle": start.gait_cycle})])
        return SeekLoop(seeker, RULE, monitor_timeout=2.0, resume_after=1.0, **kw)
    return build


def test_each_candidate_is_measured_after_settling_then_the_best_is_held(make, gait):
    loop = make(budget=3)
    bus = Robot(loop, gait, cost=lambda g: 700.0 + 500.0 * abs(g.gait_cycle - 0.5))
    bus.tick()
    assert loop.phase == "settling" and same_gait(bus.gait, loop.trial.gait)
    for _ in range(40):
        bus.cycle()
        if loop.phase == "done":
            break
    assert loop.phase == "done" and loop.seeker.evaluations == 3
    assert all(t.evaluation.cycles == 2 for t in loop.seeker.trials)
    assert same_gait(bus.gait, loop.seeker.best.gait)       # left on the best gait


def test_a_quiet_monitor_pauses_on_the_best_gait_and_the_search_goes_on(make, gait):
    loop = make(budget=10)
    bus = Robot(loop, gait)
    bus.tick()
    for _ in range(4):
        bus.cycle()                                         # the first trial measured
    assert loop.seeker.best is not None and loop.phase in ("settling", "commanding")
    best = loop.seeker.best.gait
    for _ in range(50):                                     # 2.5 s of ticks, no estimate
        bus.t += 0.05
        bus.tick()
    assert loop.phase == "paused" and "monitor" in loop.reason
    assert same_gait(bus.gait, best)
    assert loop.seeker.trials[1].evaluation.status == "the monitor went quiet"
    bus.cycle()                                             # estimates again
    for _ in range(22):
        bus.t += 0.05
        bus.tick()
    assert loop.phase == "settling" and loop.trial.number == 2


def test_a_stalled_node_is_not_a_quiet_monitor(make, gait):
    """The node blocks 2.5 s (computing a prior, a loaded machine) with estimates queued: the
    candidate is not failed for the monitor's silence (seen live: the first trial was lost)."""
    loop = make(budget=5)
    bus = Robot(loop, gait)
    bus.tick()                        # builds the search (slow on the bus) and commands
    bus.t += 2.5                      # so the next tick comes 2.5 s late
    bus.tick()
    assert loop.phase == "settling" and loop.reason == ""
    for _ in range(50):               # a monitor that is really quiet is still noticed
        bus.t += 0.05
        bus.tick()
    assert loop.phase == "paused"


def test_a_spoilt_measurement_pauses_on_the_best_gait(make, gait):
    loop = make(budget=10)
    bus = Robot(loop, gait)
    bus.tick()
    for _ in range(4):
        bus.cycle()
    best = loop.seeker.best.gait
    bus.cycle()
    bus.gaps += 1
    bus.cycle()
    bus.cycle()
    assert loop.phase == "paused" and "gap" in loop.reason and same_gait(bus.gait, best)


def test_a_fall_fails_the_trial_and_the_best_gait_is_held(make, gait):
    """The robot falls in the second trial (the twin's "falls" count grew): that trial fails,
    never becomes the best, the robot goes back to the best gait measured, and the search goes
    on after resume_after."""
    loop = make(budget=10)
    bus = Robot(loop, gait)
    bus.tick()
    for _ in range(4):
        bus.cycle()                                         # the first trial measured
    best = loop.seeker.best.gait
    assert loop.trial is not None and loop.trial.number == 1
    loop.on_fall("trunk tilted (roll 0.62, pitch 0.10 rad) beyond fall_pitch")
    bus.t += 0.05
    bus.tick()
    assert loop.phase == "paused" and "the robot fell" in loop.reason
    assert same_gait(bus.gait, best) and same_gait(bus.commands[-1], best)
    failed = loop.seeker.trials[1].evaluation
    assert failed.status.startswith("fell: trunk tilted") and not failed.valid
    assert loop.seeker.best.number == 0
    bus.cycle()
    for _ in range(22):
        bus.t += 0.05
        bus.tick()
    assert loop.phase == "settling" and loop.trial.number == 2


def test_a_refused_candidate_is_a_failed_trial_and_the_next_goes_out(make, gait):
    loop = make(budget=4)
    bus = Robot(loop, gait)
    gait0 = loop.tick(bus.t)
    assert gait0 is not None and loop.phase == "commanding"
    loop.on_refused("swing too short")
    assert loop.seeker.trials[0].evaluation.status == "refused: swing too short"
    assert loop.tick(bus.t + 0.05) is not None and loop.trial.number == 1


def test_a_user_pause_holds_the_gait_before_the_search_until_one_is_measured(make, gait):
    loop = make(budget=10)
    bus = Robot(loop, gait)
    bus.tick()
    bus.cycle()
    loop.pause(True)
    bus.tick()
    assert loop.phase == "paused" and same_gait(bus.gait, gait) and loop.seeker.best is None


def test_a_speed_no_gait_reaches_starts_no_search(robot, gait):
    from scalf_energy_ros.seek.seeker import SeekError

    def unreachable(start):
        raise SeekError("no feasible gait reaches 9 m/s inside the config's optimize box")
    loop = SeekLoop(unreachable, RULE)
    bus = Robot(loop, gait)
    assert bus.tick() is None
    assert loop.phase == "done" and "9 m/s" in loop.reason and bus.commands == []
