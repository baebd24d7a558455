"""The log-time merge: linear in the number of chunks, the same answer at every chunk size,
and the order it promises (exact for ``recover``, spans around barriers for the analysis).

The work is counted (``LogTimeMerge.work``: held batches touched by releases), never timed: the
old merge re-scanned every held batch at each chunk, 1.76 M scans for 5,348 chunks."""
import numpy as np
import pytest

from bag_helpers import make_bag, rewrite_mcap
from scalf_energy_ros.bag import merge as merge_mod, reader
from scalf_energy_ros.analysis.analyze import analyze_bag
from scalf_energy_ros.bag.batch import RawBatch
from scalf_energy_ros.bag.merge import SPAN_NS, LogTimeMerge


@pytest.fixture(scope="module")
def walk_bag(tmp_path_factory, robot, gait):
    path = tmp_path_factory.mktemp("walk") / "bag"
    make_bag(path, robot, gait, seconds=6.0, rate=500.0)
    return next(path.glob("*.mcap"))


def _counted(monkeypatch):
    works = []
    finish = LogTimeMerge.finish

    def counting(self):
        yield from finish(self)
        works.append(self.work)
    monkeypatch.setattr(LogTimeMerge, "finish", counting)
    return works


def _chunks(bag) -> int:
    """The chunk records of the bag's file, counted by the ``mcap`` package's reader."""
    from mcap.reader import make_reader
    with open(next(bag.glob("*.mcap")), "rb") as f:
        return len(make_reader(f).get_summary().chunk_indexes)


def _groups(bag) -> int:
    with reader.BagReader(bag) as r:
        return len({b.group for b in r.batches()})


def test_the_merge_is_linear_in_chunks_with_one_answer(walk_bag, tmp_path, robot, monkeypatch):
    works = _counted(monkeypatch)
    answers = {}
    for kib in (4096, 64, 4, 1):
        bag = rewrite_mcap(walk_bag, tmp_path / f"c{kib}", chunk_size=kib << 10)
        res = analyze_bag(bag, robot)
        assert res.complete, res.problems
        chunks = _chunks(bag)
        if kib == 1:
            assert chunks > 500
            # small chunks are parsed together (bag/mcap_group.py): far fewer pieces
            assert _groups(bag) < chunks / 50, (_groups(bag), chunks)
        # each chunk holds a batch per topic; a batch is split at most once per release it
        # spans: a few touches per chunk, whatever the chunk count (was ~ chunks x held)
        assert works[-1] <= 4 * chunks + 16, (kib, works[-1], chunks)
        s = res.summary
        answers[kib] = (s["samples_used"], s["energy_j"], s["energy_cost_j_per_m"],
                        s["whole_cycles"], s["cycles_without_odometry"])
    first = answers[4096]
    assert first[4] == 0 and first[3] >= 5
    for kib, a in answers.items():
        assert a == pytest.approx(first, rel=1e-12), kib


def _batch(topic, log, group, msgtype="t/msg/X"):
    log = np.asarray(log, dtype=np.int64)
    data = b"".join(int(x).to_bytes(8, "little") for x in log)
    return RawBatch(topic, msgtype, log, np.arange(log.size) * 8, np.full(log.size, 8),
                    data, group)


def _random_batches(rng, n_groups=40):
    out, t = [], 0
    for g in range(n_groups):
        for topic in ("/a", "/b", "/c"):
            k = int(rng.integers(0, 30))
            log = t + np.sort(rng.integers(0, 400_000_000, k))
            out.append(_batch(topic, log, g, "gait" if topic == "/c" and k % 3 == 0 else "x"))
        t += int(rng.integers(50_000_000, 300_000_000))
    return out


def _messages(batches):
    return [(b.topic, int(x)) for b in batches for x in b.log_time]


@pytest.mark.parametrize("seed", range(5))
def test_exact_order_is_the_sorted_order(seed):
    rng = np.random.default_rng(seed)
    batches = _random_batches(rng)
    got = _messages(LogTimeMerge().merge(batches))
    assert len(got) == sum(len(b) for b in batches)
    assert [x for _, x in got] == sorted(x for _, x in got)
    # ties by topic name
    assert got == sorted(got, key=lambda m: (m[1], m[0]))


@pytest.mark.parametrize("seed", range(5))
def test_barrier_spans_keep_every_topic_in_order_and_every_barrier_in_place(seed):
    rng = np.random.default_rng(seed)
    batches = _random_batches(rng)
    out = list(LogTimeMerge(barrier=lambda b: b.msgtype == "gait",
                            leading=lambda b: b.topic == "/b").merge(batches))
    msgs = [(b.topic, int(x), b.msgtype == "gait") for b in out for x in b.log_time]
    assert sorted(m[:2] for m in msgs) == sorted(_messages(batches))
    for topic in ("/a", "/b", "/c"):                    # each topic in its own log order
        own = [x for t, x, _ in msgs if t == topic]
        assert own == sorted(own)
    for i, (t, x, barrier) in enumerate(msgs):          # a barrier after all logged before it
        if barrier:
            assert all(y <= x for _, y, _ in msgs[:i])
            assert all(y >= x for _, y, _ in msgs[i + 1:])
    # no topic runs more than a span ahead of another: log times seen so far stay within a
    # span of each other's newest
    newest = {}
    for t, x, _ in msgs:
        newest[t] = x
        assert max(newest.values()) - x <= 2 * SPAN_NS + merge_mod.WINDOW_NS
