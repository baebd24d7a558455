"""One family of exceptions: every expected failure of the package is a ScalfError, and none is
also a built-in exception that a caller's ``except ValueError`` (meant for ``float("x")``)
would swallow."""
import importlib
import inspect
import pkgutil

import pytest

import scalf_energy_ros
from scalf_energy_ros.errors import ScalfError
from scalf_energy_ros.monitor.monitor import EnergyMonitorCore, MonitorConfig
from scalf_energy_ros.monitor.schedule import GaitSegment

BUILT_INS = (ValueError, TypeError, KeyError, IndexError, RuntimeError, LookupError,
             ArithmeticError, OSError)


def package_exceptions():
    found = {}
    for info in pkgutil.walk_packages(scalf_energy_ros.__path__, "scalf_energy_ros."):
        if info.name.endswith("__main__"):          # importing it runs the command line
            continue
        module = importlib.import_module(info.name)
        for _, cls in inspect.getmembers(module, inspect.isclass):
            if issubclass(cls, BaseException) and cls.__module__.startswith("scalf_energy_ros"):
                found[f"{cls.__module__}.{cls.__qualname__}"] = cls
    return found


def test_every_exception_is_a_scalf_error_and_no_built_in():
    found = package_exceptions()
    assert len(found) >= 12, sorted(found)          # the walk did find the package's classes
    outside = sorted(name for name, cls in found.items() if not issubclass(cls, ScalfError))
    assert outside == []
    doubled = sorted(name for name, cls in found.items() if issubclass(cls, BUILT_INS))
    assert doubled == []


def test_a_gait_the_model_refuses_has_no_prediction_and_says_why(robot, gait):
    core = EnergyMonitorCore(robot, MonitorConfig())
    core.set_gait(GaitSegment(gait.replace(standing_height=0.9), "paper", 0.0, 0.0))
    assert core.predicted_energy_cost() == 0.0          # the message's "0 if unknown"
    assert "unreachable" in core.prediction_problem
    core.set_gait(GaitSegment(gait, "paper", 0.0, 0.0))
    assert core.predicted_energy_cost() > 0.0 and core.prediction_problem is None


def test_a_bug_in_the_prediction_is_not_swallowed(robot, gait, monkeypatch):
    import scalf_energy_ros.monitor.monitor as monitor
    core = EnergyMonitorCore(robot, MonitorConfig())
    core.set_gait(GaitSegment(gait, "paper", 0.0, 0.0))

    def broken(*args, **kwargs):
        raise ValueError("operands could not be broadcast together")
    monkeypatch.setattr(monitor, "judged", broken)
    with pytest.raises(ValueError, match="broadcast"):
        core.predicted_energy_cost()
