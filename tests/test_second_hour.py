"""What a user meets in the second hour (issue 31): Ctrl-C at any moment, one --out rule."""
import json
import os
import pathlib
import signal
import subprocess
import sys
import time

import pytest

from conftest import REPO
from proc_helpers import interrupt_on_lines, stop_all

CLI = [sys.executable, "-m", "scalf_energy_ros.cli"]


# -- Ctrl-C ------------------------------------------------------------------------------------
def test_ctrl_c_inside_an_extensions_import_is_the_interrupt(monkeypatch, capsys):
    """A Ctrl-C while an extension module imports (numpy's C core, importing ``datetime``)
    comes out of the import as an ImportError ("PyCapsule_Import could not import module"): the
    console script takes it for the interrupt it was, one line and 130, no traceback. Here a
    finder stands in for the C code: it takes the signal and raises what the C code raises."""
    import os
    from scalf_energy_ros.cli import entry

    class InterruptedImport:
        def find_spec(self, name, path=None, target=None):
            if name != "scalf_energy_ros.cli.main":
                return None
            try:
                os.kill(os.getpid(), signal.SIGINT)
                time.sleep(5)                   # the handler raises during the sleep
            except KeyboardInterrupt:
                raise ImportError('PyCapsule_Import could not import module "datetime"')
            raise AssertionError("no SIGINT came")

    monkeypatch.delitem(sys.modules, "scalf_energy_ros.cli.main", raising=False)
    monkeypatch.setattr(sys, "meta_path", [InterruptedImport()] + sys.meta_path)
    assert entry.main(["predict"]) == 130
    err = capsys.readouterr().err
    assert err.strip() == "scalf-energy: interrupted: nothing finished to report"
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler   # given back


def test_ctrl_c_while_the_handler_is_set_up_is_one_line(monkeypatch, capsys):
    """A suite run beside two busy loops sent SIGINT 0.15 s after the start, while the handler's
    own set-up imported ``signal``: Python's default handler raised there, outside every
    ``try`` of main, and a traceback came out."""
    from scalf_energy_ros.cli import entry

    def interrupted_enter(self):
        raise KeyboardInterrupt                   # what the default handler raises there

    monkeypatch.setattr(entry.NotedInterrupts, "__enter__", interrupted_enter)
    assert entry.main(["predict"]) == 130
    assert capsys.readouterr().err.strip() == "scalf-energy: interrupted: nothing finished to report"


def test_ctrl_c_in_the_package_import_is_one_line(tmp_path):
    """The same in the import of the command line itself (``python -m scalf_energy_ros.cli``):
    a KeyboardInterrupt raised while ``cli/__init__`` imports is exit 130 and one line. The
    interrupt is raised by a ``sitecustomize`` that makes ``signal``'s import raise it."""
    import subprocess
    site = tmp_path / "site"
    site.mkdir()
    (site / "sitecustomize.py").write_text(
        "import builtins\n"
        "_real = builtins.__import__\n"
        "def _imp(name, *a, **k):\n"
        "    if name == 'threading' and k.get('level', 0) == 0 and _imp.armed:\n"
        "        import sys\n"
        "        if 'scalf_energy_ros.cli' in sys.modules:\n"
        "            _imp.armed = False\n"
        "            raise KeyboardInterrupt\n"
        "    return _real(name, *a, **k)\n"
        "_imp.armed = True\n"
        "builtins.__import__ = _imp\n")
    import os
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [str(site), str(pathlib.Path(__file__).resolve().parents[1])]))
    r = subprocess.run([sys.executable, "-m", "scalf_energy_ros.cli", "predict"], env=env,
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 130, r.stderr
    assert "Traceback" not in r.stderr
    assert r.stderr.strip() == "scalf-energy: interrupted: nothing finished to report"


def test_ctrl_c_wrapped_by_a_libraries_class_body_is_the_interrupt(monkeypatch, capsys):
    """Python 3.11 wraps what ``__set_name__`` raises in a RuntimeError: a Ctrl-C while
    matplotlib builds its Axes class came out as one, with a traceback."""
    import os
    from scalf_energy_ros.cli import main as cli_main
    from scalf_energy_ros.cli import entry

    def interrupted_run(argv):
        try:
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(5)                       # the handler raises during the sleep
        except KeyboardInterrupt as exc:
            raise RuntimeError("Error calling __set_name__ on '_axis_method_wrapper'") from exc
        raise AssertionError("no SIGINT came")

    monkeypatch.setattr(cli_main, "main", interrupted_run)
    assert entry.main(["reproduce"]) == 130
    assert capsys.readouterr().err.strip() == "scalf-energy: interrupted: nothing finished to report"


FINALIZER_RUN = """
import os, signal, sys, time
from scalf_energy_ros.cli import main as cli_main
from scalf_energy_ros.cli import entry
unraisable, reached = [], []

class Bar:
    def __del__(self):
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(2)                  # the handler raises here, inside the finalizer

def run(argv):
    Bar()                              # collected at once
    time.sleep(10)                     # the interrupt, sent again, lands here
    reached.append(True)
    return 0

cli_main.main = run
sys.unraisablehook = unraisable.append
status = entry.main(["reproduce"])
print(status, bool(reached), len(unraisable), sys.unraisablehook == unraisable.append)
"""


def test_ctrl_c_inside_a_finalizer_is_neither_printed_nor_lost():
    """A SIGINT that lands in a finalizer is one Python can only print ("Exception ignored in",
    a traceback) and drop: a suite run saw it in tqdm's ``__del__`` as calibrate's progress
    bar was collected, and the Ctrl-C was lost. The console script's hook does not print it and
    sends the interrupt again, to land in the code that runs: one line, 130.

    It runs in a process of its own, as the console script does: in pytest's worker a signal
    may go to another of its threads, and then no sleep of the main thread is interrupted (a
    suite run beside two busy loops returned 0)."""
    r = subprocess.run([sys.executable, "-c", FINALIZER_RUN], capture_output=True, text=True,
                       timeout=60, cwd=REPO)           # this checkout's package, as in process
    status, reached, unraisable, given_back = r.stdout.split()
    assert status == "130", r.stdout + r.stderr
    assert reached == "False", "the Ctrl-C was lost in the finalizer"
    assert unraisable == "0" and "Exception ignored" not in r.stderr, r.stderr
    assert given_back == "True"                                  # the hook given back
    assert r.stderr.strip() == "scalf-energy: interrupted: nothing finished to report"


def test_a_real_import_error_is_not_taken_for_an_interrupt(monkeypatch):
    from scalf_energy_ros.cli import entry

    class Missing:
        def find_spec(self, name, path=None, target=None):
            if name == "scalf_energy_ros.cli.main":
                raise ImportError("no module")
            return None

    monkeypatch.delitem(sys.modules, "scalf_energy_ros.cli.main", raising=False)
    monkeypatch.setattr(sys, "meta_path", [Missing()] + sys.meta_path)
    with pytest.raises(ImportError):
        entry.main(["predict"])


@pytest.mark.parametrize("delay", [0.0, 0.15, 0.4, 0.8])
def test_ctrl_c_while_starting_is_never_a_traceback(delay, tmp_path):
    """SIGINT at moments of the start-up (the interpreter, the package's imports, the model):
    exit 130 (or the signal's own death before Python installs its handler), no traceback."""
    proc = subprocess.Popen(CLI + ["reproduce", "--out", str(tmp_path / "r")],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + delay
        while time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.01)               # the moment of the Ctrl-C is what is tested
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=60)
    finally:
        stop_all([proc], signal.SIGKILL, 10.0)
    if "Fatal Python error: init_import_site" in err:
        # the interpreter's own start-up, before any of the package runs: CPython reports a
        # KeyboardInterrupt in site.py (its .pth files) this way, and nothing can catch it yet
        # (a suite run beside two busy loops took >0.15 s there); none of it is the package's
        assert "scalf_energy_ros" not in err.replace(str(tmp_path), ""), err
        assert proc.returncode != 0
        return
    assert "Traceback" not in err, err
    assert proc.returncode in (130, -signal.SIGINT, 0), (proc.returncode, err)
    if proc.returncode == 130:
        assert len(err.strip().splitlines()) <= 2, err


def test_a_ctrl_c_inside_a_librarys_exec_still_exits_130(tmp_path):
    """A Ctrl-C that lands inside a library's ``exec`` of a string (SciPy's import runs
    ``exec("from numpy import *")``; tune's model priors import it) is caught and said as any
    other, and ``python -m`` ends with 130. CPython notes such an interrupt as unhandled and
    used to end the process by SIGINT at exit (status -2: one tune run in six, Ctrl-C'd there)."""
    (tmp_path / "interrupted_in_exec.py").write_text(
        "import sys\n"
        "import scalf_energy_ros.cli.main as commands\n"
        "from scalf_energy_ros.cli import entry\n"
        "def interrupted(argv):\n"
        "    exec('import os, signal, time\\nos.kill(os.getpid(), signal.SIGINT)\\n'\n"
        "         'time.sleep(30)')\n"
        "commands.main = interrupted\n"
        "sys.argv = ['scalf-energy', 'predict']\n"
        "raise SystemExit(entry.main())\n")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(REPO), str(tmp_path)])}
    r = subprocess.run([sys.executable, "-m", "interrupted_in_exec"], capture_output=True,
                       text=True, timeout=60, env=env, cwd=tmp_path)
    assert r.returncode == 130, (r.returncode, r.stderr)
    assert "Traceback" not in r.stderr and "interrupted" in r.stderr


@pytest.mark.slow
def test_ctrl_c_in_tunes_model_prior_stops_the_command(tmp_path):
    """During the model's optima (the search's next starts): no trial runs afterwards, no
    directory is left, exit 130 (it used to return a half-finished optimum and run on)."""
    out = tmp_path / "t"
    status, _, err = interrupt_on_lines(
        CLI + ["tune", "--velocity", "0.8", "--budget", "6", "--out", str(out)],
        ["the model's optima"])
    assert status == 130, err
    assert "Traceback" not in err and "interrupted" in err
    assert not out.exists()


SWALLOWING_IMPORT = """
import os, signal, sys, time
from scalf_energy_ros.cli import entry

class SwallowingImport:
    # what SciPy did in 1 of 140 interrupted tune runs: the Ctrl-C came inside an extension's
    # import, which made it an ImportError, and the importing module fell back from that
    def find_spec(self, name, path=None, target=None):
        if name == "scipy.optimize":
            sys.meta_path.remove(self)
            try:
                os.kill(os.getpid(), signal.SIGINT)
                time.sleep(30)
            except KeyboardInterrupt:
                print("test: the Ctrl-C swallowed", file=sys.stderr, flush=True)
        return None

sys.meta_path.insert(0, SwallowingImport())
sys.argv = ["scalf-energy"] + sys.argv[1:]
raise SystemExit(entry.main())
"""


@pytest.mark.slow
def test_a_ctrl_c_a_library_swallowed_still_stops_tune(tmp_path):
    """A Ctrl-C that SciPy's import swallowed during the model's optima: no trial runs, no
    directory is left, exit 130 (it used to walk every trial and exit 0)."""
    out = tmp_path / "t"
    r = run_swallowing(tmp_path, "tune", "--velocity", "0.8", "--budget", "6", "--out", out)
    lines = r.stderr.splitlines()
    assert lines.index("test: the Ctrl-C swallowed") > next(
        i for i, line in enumerate(lines) if "the model's optima" in line)
    assert r.returncode == 130, r.stderr
    assert "Traceback" not in r.stderr and "trial 1/" not in r.stderr
    assert not out.exists()


@pytest.mark.slow
def test_a_ctrl_c_a_library_swallowed_still_stops_optimize(tmp_path):
    """The same in ``optimize``: it stops after the first generation, with the best so far."""
    r = run_swallowing(tmp_path, "optimize", "--velocity", "1.0", "--json")
    assert r.returncode == 130, r.stderr
    assert json.loads(r.stdout)["interrupted"] is True
    assert "Traceback" not in r.stderr


def run_swallowing(tmp_path, *args):
    (tmp_path / "swallowing.py").write_text(SWALLOWING_IMPORT)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(REPO), str(tmp_path)])}
    r = subprocess.run([sys.executable, "-m", "swallowing", *map(str, args)],
                       capture_output=True, text=True, timeout=120, env=env, cwd=tmp_path)
    assert "test: the Ctrl-C swallowed" in r.stderr.splitlines(), r.stderr   # it came
    return r


def test_a_checkpoint_raises_only_for_a_ctrl_c_since_it_was_made():
    import signal as signals
    from scalf_energy_ros.cli import interrupts
    assert interrupts.interrupts_noted() == 0             # no handler in place: nothing noted
    with interrupts.NotedInterrupts():
        earlier = interrupts.interrupt_checkpoint()
        try:
            os.kill(os.getpid(), signals.SIGINT)
            time.sleep(5)                                 # the handler raises in the sleep
        except KeyboardInterrupt:                         # a library's fallback swallows it
            pass
        later = interrupts.interrupt_checkpoint()
        later()                                           # none since: goes on
        with pytest.raises(KeyboardInterrupt):
            earlier()
        earlier()                                         # said once, not at every step
    assert interrupts.interrupts_noted() == 0


@pytest.mark.slow
def test_ctrl_c_while_tune_writes_keeps_the_files_whole(tmp_path):
    """A Ctrl-C in a trial, and a second one while the results are written: the files are
    whole (trials.json parses, one row per trial), exit 130."""
    status, _, err = interrupt_on_lines(
        CLI + ["tune", "--velocity", "1.0", "--budget", "50", "--no-model-prior", "--out",
               str(tmp_path)], ["tune: trial 1/50", "writing the results"], timeout=180)
    assert status == 130, err
    assert "Traceback" not in err
    assert "tune: trial 50/50" not in err          # the first Ctrl-C stopped the search
    trials = json.loads((tmp_path / "trials.json").read_text())["trials"]
    rows = (tmp_path / "trials.csv").read_text().strip().splitlines()
    assert len(rows) == len(trials) + 1


# -- one --out rule ----------------------------------------------------------------------------
def run(*args):
    return subprocess.run(CLI + [str(a) for a in args], capture_output=True, text=True,
                          timeout=300)


@pytest.mark.parametrize("command", [["reproduce"], ["tune", "--velocity", "1.0"],
                                     ["simulate", "--duration", "1"]])
def test_a_non_empty_out_is_refused_without_overwrite(command, tmp_path):
    (tmp_path / "trials.csv").write_text("an earlier run's\n")
    r = run(*command, "--out", tmp_path)
    assert r.returncode == 2, r.stderr
    assert "not empty" in r.stderr and "--overwrite" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1
    assert (tmp_path / "trials.csv").read_text() == "an earlier run's\n"


@pytest.mark.slow
def test_overwrite_replaces_the_commands_files_and_keeps_the_rest(tmp_path):
    (tmp_path / "report.md").write_text("old report")
    (tmp_path / "table_5.png").write_text("old figure")
    (tmp_path / "notes.txt").write_text("mine")
    r = run("reproduce", "--out", tmp_path, "--overwrite")
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "report.md").read_text().startswith("# Reproduction")
    assert (tmp_path / "table_5.png").read_bytes()[:4] == b"\x89PNG"
    assert (tmp_path / "notes.txt").read_text() == "mine"


@pytest.mark.slow
def test_a_bad_input_leaves_no_directory(tmp_path):
    for args in (["tune", "--velocity", "50"], ["tune", "--velocity", "-1"],
                 ["simulate", "--duration", "1", "--duty-cycle", "1.5"]):
        out = tmp_path / args[0]
        r = run(*args, "--out", out)
        assert r.returncode == 2, r.stderr
        assert len(r.stderr.strip().splitlines()) == 1, r.stderr
        assert not out.exists(), args


@pytest.mark.slow
def test_a_speed_the_twin_cannot_hold_writes_what_it_measured(tmp_path):
    """5 m/s: a gait of the box reaches it on paper, the twin's first trial shows it does not,
    and no proposal is left: the measured trial is written, then the reason, exit 2."""
    r = run("tune", "--velocity", "5", "--out", tmp_path / "t")
    assert r.returncode == 2, r.stderr
    assert "no feasible gait" in r.stderr and "written in" in r.stderr
    assert json.loads((tmp_path / "t" / "trials.json").read_text())["trials"]


def test_reproduce_checks_its_path_before_printing(tmp_path):
    (tmp_path / "file").write_text("x")
    r = run("reproduce", "--out", tmp_path / "file")
    assert r.returncode == 2 and r.stdout == "", r.stdout
    assert "not a directory" in r.stderr


# -- the URDF has a command ---------------------------------------------------------------------
def test_urdf_command_prints_what_the_launch_files_give():
    import xml.etree.ElementTree as ET
    from scalf_energy_ros.launching import default_params_file, robot_description
    r = run("urdf")
    assert r.returncode == 0, r.stderr
    assert r.stdout == robot_description(default_params_file())
    root = ET.fromstring(r.stdout)
    assert root.tag == "robot" and len(root.findall("joint")) >= 8


# -- recover keeps what it does not know, and says when it recovered nothing ---------------------
def _unknown_type_mcap(path, n=10):
    """An MCAP by the mcap package's writer (ros2 profile) of a type this package never saw."""
    import struct
    from mcap.writer import Writer
    with open(path, "wb") as f:
        w = Writer(f)
        w.start(profile="ros2", library="another writer")
        sid = w.register_schema(name="example_msgs/msg/Unknown", encoding="ros2msg",
                                data=b"int32 a")
        cid = w.register_channel(topic="/example", message_encoding="cdr", schema_id=sid)
        for i in range(n):
            w.add_message(channel_id=cid, log_time=10 ** 9 + i * 1000,
                          publish_time=10 ** 9 + i * 1000,
                          data=b"\x00\x01\x00\x00" + struct.pack("<i", i))
        w.finish()
    return path


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_recover_keeps_a_type_it_never_saw_with_its_schema(tmp_path, storage):
    src = _unknown_type_mcap(tmp_path / "TenMessages.mcap")
    r = run("recover", src, "--out", tmp_path / "out", "--storage", storage)
    assert r.returncode == 0 and "Traceback" not in r.stderr, r.stderr
    assert "recovered 10 messages" in r.stdout
    from rosbags.highlevel import AnyReader
    with AnyReader([tmp_path / "out"]) as bag:
        conns = [c for c in bag.connections if c.topic == "/example"]
        assert conns and conns[0].msgtype == "example_msgs/msg/Unknown"
        assert "int32 a" in conns[0].msgdef
        values = [bag.deserialize(raw, c.msgtype).a for c, _, raw in bag.messages()]
    assert values == list(range(10))
    a = run("analyze", src)                      # analyze says in one line what is missing
    assert a.returncode == 2 and len(a.stderr.strip().splitlines()) <= 2, a.stderr
    assert "example_msgs/msg/Unknown" in a.stderr


def test_recover_that_recovers_nothing_is_one_error_line(tmp_path):
    from mcap.writer import Writer
    with open(tmp_path / "none.mcap", "wb") as f:
        w = Writer(f)
        w.start(profile="ros2", library="t")
        w.finish()
    (tmp_path / "garbage.mcap").write_bytes(b"not an mcap at all")
    for name in ("none.mcap", "garbage.mcap"):
        out = tmp_path / f"out_{name}"
        r = run("recover", tmp_path / name, "--out", out)
        assert r.returncode == 2, r.stdout + r.stderr
        assert len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr
        assert not out.exists(), name


@pytest.mark.slow
def test_a_bag_of_another_robot_says_why_and_what_to_do(tmp_path):
    """The variant robot's bag analysed with the default configuration: the rejections counted
    by reason, the bag's names, and --config; with --config it analyses."""
    import pathlib
    variant = pathlib.Path(__file__).resolve().parents[1] / "config" / "variant.yaml"
    r = run("simulate", "--config", variant, "--duration", "1", "--out", tmp_path / "v")
    assert r.returncode == 0, r.stderr
    a = run("analyze", tmp_path / "v" / "bag")
    assert a.returncode == 2
    lines = a.stderr.strip().splitlines()
    assert len(lines) == 1, a.stderr
    assert "1000 missing actuator" in lines[0] and "fl_hip_cylinder" in lines[0]
    assert "--config" in lines[0]
    assert run("analyze", tmp_path / "v" / "bag", "--config", variant).returncode == 0
