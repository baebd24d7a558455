"""One bag analysed: the unit of work of ``scalf-energy analyze``, run in the command's process
or on a Dask worker. Its outcome holds everything the reports need and the lines the command
prints for the bag, so the output is the same whichever ran it and in whatever order tasks end.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable, List, Optional, Tuple

from ..analysis.analyze import BagResult
from ..model.description.params import RobotParameters
from .inputs import BagRef


@dataclass(frozen=True)
class Window:
    """What to analyse of each bag (the options of ``analyze``)."""

    topic: Optional[str] = None
    start: Optional[float] = None
    end: Optional[float] = None

    def problem(self) -> Optional[str]:
        """Why the window can hold no sample (None when it can): the one rule of --start/--end."""
        if self.start is not None and self.end is not None and self.start >= self.end:
            return (f"--start {self.start:g} s is not before --end {self.end:g} s (both are "
                    "seconds from each bag's first sample)")
        if self.end is not None and self.end < 0:
            return f"--end {self.end:g} s is before every bag's first sample"
        return None

    def describe(self) -> str:
        """The window in words, for a message."""
        lo = "the first sample" if self.start is None else f"{self.start:g} s"
        hi = "the last" if self.end is None else f"{self.end:g} s"
        return f"the window from {lo} to {hi} (from the first sample)"


@dataclass
class Outcome:
    """A bag's analysis: the result (None when nothing could be analysed), the lines to print
    (("error" | "note", text)), whether the bag counts as failed (exit 2), and its figures."""

    bag: BagRef
    result: Optional[BagResult] = None
    lines: List[Tuple[str, str]] = field(default_factory=list)
    failed: bool = False
    messages: int = 0                 # messages read (the progress bar's rate)
    seconds: float = 0.0              # wall time of the task
    figures: dict = field(default_factory=dict)

    @property
    def error(self) -> str:
        """The bag's error lines, joined ("" when it was analysed completely)."""
        return "; ".join(text for kind, text in self.lines if kind == "error")


def analyze_one(bag: BagRef, robot: RobotParameters, window: Window = Window(), *,
                figures_to: Optional[str] = None, stem: str = "bag",
                progress: Optional[Callable[[int, int], None]] = None,
                observers=(), keep_bookkeeping: bool = False) -> Outcome:
    """Analyse one bag (every expected failure becomes an error line, never an exception);
    with ``figures_to`` also draw its figures there, named ``stem_*.png`` (on the worker,
    beside the analysis: the directory must be the same path there). ``observers`` see the
    sensor blocks (:func:`analysis.analyze.analyze_bag`); ``keep_bookkeeping`` keeps the
    result's accumulator (its gait schedule: ``calibrate``)."""
    from ..analysis.analyze import analyze_bag
    from ..bag.errors import BagError
    from ..model.errors import ModelError
    from ..runtime import tune_allocator
    tune_allocator()                    # a Dask worker is a process of its own: as the CLI does
    out = Outcome(bag)
    t0 = time.perf_counter()
    try:
        res = analyze_bag(bag.path, robot, topic=window.topic, start=window.start,
                          end=window.end, progress=progress, observers=observers)
    except BagError as exc:
        out.lines.append(("error", _named(str(exc), bag)))
        out.failed = True
        return _timed(out, t0)
    except (ModelError, ValueError) as exc:
        out.lines.append(("error", f"{bag.name}: {exc}"))
        out.failed = True
        return _timed(out, t0)
    res.path = bag.name
    for problem in res.problems:
        out.lines.append(("error" if problem.fatal else "note", _named(str(problem), bag)))
    out.failed = not res.complete
    s = res.summary
    out.messages = int(s.get("samples_used", 0) + s.get("samples_rejected", 0))
    if not res.analysed:
        if res.complete:
            span = s.get("sample_span_s")
            if span is not None and (window.start is not None or window.end is not None):
                text = (f"no sample in {window.describe()}: the bag's samples span "
                        f"0-{span:.3f} s")
            else:
                text = _why_none(s)
            out.lines.append(("error", f"{bag.name}: {text}"))
        out.failed = True
        return _timed(out, t0)          # no all-zero report
    if figures_to is not None:
        import pathlib
        from ..plots.bag import plot_bag
        out.figures = plot_bag(res, robot, pathlib.Path(figures_to), stem)
    if not keep_bookkeeping:
        res.acc = None                  # the live bookkeeping and the decimated series (up to
    res.series = {}                     # ~8 MB a bag): only the figures need them, drawn above
    out.result = res
    return _timed(out, t0)


def _named(text: str, bag: BagRef) -> str:
    """A message that names the bag by the absolute path as the user named it."""
    return text.replace(bag.path, bag.name) if bag.path != bag.name else text


def _timed(out: Outcome, t0: float) -> Outcome:
    """The outcome as it is printed: its notes, then one error line (the first error, with
    the others after it)."""
    out.seconds = time.perf_counter() - t0
    notes = [line for line in out.lines if line[0] != "error"]
    errors = [text for kind, text in out.lines if kind == "error"]
    if len(errors) > 1:
        rest = "; ".join(errors[1:4]) + ("; ..." if len(errors) > 4 else "")
        errors = [f"{errors[0]} (and {len(errors) - 1} more: {rest})"]
    out.lines = notes + [("error", text) for text in errors]
    return out


def figure_stems(bags: List[BagRef]) -> List[str]:
    """A file-name stem per bag for its figures: the bag's own name, numbered when two bags of
    a fleet share it (robot1/day1/bag and robot2/day1/bag)."""
    import pathlib
    stems, seen = [], set()
    for i, bag in enumerate(bags):
        stem = pathlib.Path(bag.name).name or f"bag{i}"
        if stem in seen:
            stem = f"{i:05d}_{stem}"
        seen.add(stem)
        stems.append(stem)
    return stems


def _why_none(summary: dict) -> str:
    """Why no sample of a bag could be analysed: the rejections counted by reason, and, where
    the actuator names did not fit, what the bag has and what to do."""
    counts = summary.get("rejections") or {}
    text = (f"no sample could be analysed: {summary.get('samples_rejected', 0)} rejected ("
            + ", ".join(f"{n} {why}" for why, n in sorted(counts.items(), key=lambda kv: -kv[1]))
            + ")")
    problem = summary.get("actuator_name_problem")
    if problem:
        names = problem.get("bag_names") or []
        text += (f"; the bag's CylinderState names ({', '.join(names[:8])}"
                 f"{', ...' if len(names) > 8 else ''}) do not fit the configuration "
                 f"({problem['reason']}: {problem['detail'][:120]}): a bag of another robot? "
                 "analyse it with that robot's configuration, --config FILE")
    return text

