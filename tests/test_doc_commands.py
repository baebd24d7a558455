"""The command lines shown in README.md and docs/*.md cannot rot: every sub-command and option
they name exists, and each complete command (optional parts dropped, placeholders given real
values) runs with exit 0 and the output it promises. `demo` and `record` need a bus and are run
by the DDS tests (test_ros_energy.py, test_ros_record.py); `optimize` is run on a small budget."""
import pathlib
import re
import shlex
import subprocess
import sys

import numpy as np
import pytest

from bag_helpers import make_bag
from scalf_energy_ros.cli.main import main

REPO = pathlib.Path(__file__).resolve().parents[1]
DOCS = [REPO / "README.md", *sorted((REPO / "docs").glob("*.md"))]


def shown_commands():
    """(file, command text) of every `scalf-energy ...` in a bash block or inline code."""
    found = []
    for path in DOCS:
        text = path.read_text()
        for block in re.findall(r"```bash\n(.*?)```", text, re.S):
            for line in block.replace("\\\n", " ").splitlines():
                if "scalf-energy " in line:
                    found.append((path.name, line.split("scalf-energy ", 1)[1].split("#")[0]))
        for inline in re.findall(r"`(?:\.venv/bin/)?scalf-energy ([^`]+)`", text):
            found.append((path.name, inline.replace("\\|", "|")))
    return found


COMMANDS = shown_commands()


def options_of(sub: str, capsys) -> set:
    """The options `scalf-energy SUB --help` shows in its usage paragraph (what a user sees;
    argparse lists every option there); None if SUB is no sub-command (argparse exits 2)."""
    with pytest.raises(SystemExit) as stop:
        main([sub, "--help"])
    text = capsys.readouterr().out
    if stop.value.code != 0:
        return None
    usage = text.split("\n\n", 1)[0]
    return set(re.findall(r"(?<![\w-])(--[a-z][a-z-]*)", usage))


def test_docs_show_commands():
    assert len(COMMANDS) > 15 and {c.split()[0] for _, c in COMMANDS} >= {
        "predict", "reproduce", "sweep", "optimize", "demo", "record", "analyze", "recover"}


@pytest.mark.parametrize("where, command", COMMANDS, ids=[f"{w}:{c[:40]}" for w, c in COMMANDS])
def test_every_option_shown_exists(where, command, capsys):
    sub = command.split()[0]
    shown = options_of(sub, capsys)
    assert shown is not None, f"{where}: no sub-command {sub!r}"
    for flag in re.findall(r"(?<![\w-])(--[a-z][a-z-]*)", command):
        assert flag in shown, f"{where}: `{sub}` has no option {flag}"


# options the docs name that belong to other programs: ROS 2's, argparse's own, a benchmark's
NOT_OURS = {"--ros-args": "ros2 run", "--params-file": "ros2 run", "--help": "argparse"}


def benchmark_options() -> set:
    """The options the benchmarks' and the docs' tools' own --help lists (docs/performance.md
    and docs/physics.md name them)."""
    found = set()
    scripts = sorted((REPO / "benchmarks").glob("*.py")) + [REPO / "tools" / "twin_energy.py",
                                                           REPO / "tools" / "make_docs.py"]
    for script in scripts:
        r = subprocess.run([sys.executable, str(script), "--help"], capture_output=True,
                           text=True, timeout=120, cwd=REPO)
        assert r.returncode == 0, f"{script.name} --help: {r.stderr[-500:]}"
        found |= set(re.findall(r"(?<![\w-])(--[a-z][a-z-]*)", r.stdout))
    return found


def subcommands(capsys) -> list:
    """The sub-commands `scalf-energy --help` lists (its COMMAND section)."""
    with pytest.raises(SystemExit):
        main(["--help"])
    listing = capsys.readouterr().out.split("COMMAND\n", 1)[1].split("\n\n", 1)[0]
    return re.findall(r"^    ([a-z]+)", listing, re.M)


def test_every_option_named_in_prose_exists(capsys):
    """An option in inline code anywhere in the docs (`--path-pattern '{robot}/{date}/*'`,
    `--workers`) is an option of some sub-command: renaming one fails here too."""
    subs = subcommands(capsys)
    assert "analyze" in subs and "simulate" in subs
    ours = set().union(*(options_of(sub, capsys) for sub in subs)) | benchmark_options()
    named = {(path.name, flag) for path in DOCS
             for flag in re.findall(r"`(--[a-z][a-z-]*)", path.read_text())}
    assert len(named) > 30
    missing = sorted((where, flag) for where, flag in named
                     if flag not in ours and flag not in NOT_OURS)
    assert not missing, missing


PLACEHOLDERS = {"BAG...": "{bag}", "BAG": "{bag}", "walk_bag_fixed": "{tmp}/fixed",
                "walk_bag": "{bag}", "fleet/": "{bag}", "FLEET": "{bag}", "out/sim/bag": "{bag}", "DIR": "{tmp}/out", "a,b": "0.2,0.3", "NAME": "step_length",
                "beta.png": "{tmp}/beta.png", "heat.png": "{tmp}/heat.png",
                "config/variant.yaml": str(REPO / "config" / "variant.yaml"),
                # a calibrated config is a complete config (test_calibrate.py loads its own)
                "cal/calibrated.yaml": str(REPO / "config" / "scalf.yaml")}
EXPECT = {"predict": "energy cost", "reproduce": "Tables 5-8", "sweep": "",
          "analyze": "energy", "recover": "recovered", "optimize": "energy cost J/m"}


def concrete(command: str) -> str:
    """The command with its optional [...] parts dropped, the first of `a | b` alternatives
    taken, and placeholders replaced."""
    while re.search(r"\[[^\[\]]*\]", command):
        command = re.sub(r"\s*\[[^\[\]]*\]", "", command)
    command = command.split(">")[0]
    command = re.sub(r"\s*\|\s*--\S+\s+\S+", "", command)      # `--values a,b | --range a:b:s`
    words = [PLACEHOLDERS.get(w, w) for w in command.split()]
    return " ".join(words)


RUNNABLE = sorted({concrete(c) for _, c in COMMANDS
                   if c.split()[0] in EXPECT and "..." not in concrete(c)})


MAX_WALK = 4.0          # s a documented twin walk is run for here (the docs' 20 s: make docs)
MAX_GRID = 2500         # gaits of a documented sweep run here (coarser: the same code path)
MAX_WALKS = 4           # twin walks of a documented `--measure physics` sweep run here


def shortened(argv):
    """The documented command on a small budget: a twin walk of at most ``MAX_WALK`` s (the
    documented ones are regenerated and compared in full by test_docs_generated.py) and a 2-D
    range sweep of at most ``MAX_GRID`` gaits (the step scaled up); every option as written."""
    argv = list(argv)
    if "--duration" in argv:
        i = argv.index("--duration") + 1
        argv[i] = str(min(float(argv[i]), MAX_WALK))
    if argv[0] == "sweep" and "physics" in argv:     # each --values list to its first values
        lists = [i + 1 for i, a in enumerate(argv) if a == "--values"]
        keep = max(1, int(MAX_WALKS ** (1 / max(1, len(lists)))))
        for i in lists:
            argv[i] = ",".join(argv[i].split(",")[:keep])
    ranges = [i + 1 for i, a in enumerate(argv) if a == "--range"]
    counts = []
    for i in ranges:
        lo, hi, step = (float(v) for v in argv[i].split(":"))
        counts.append((hi - lo) / step + 1)
    if ranges and float(np.prod(counts)) > MAX_GRID:
        scale = 1.05 * (float(np.prod(counts)) / MAX_GRID) ** (1 / len(ranges))   # (the +1s)
        for i in ranges:
            lo, hi, step = (float(v) for v in argv[i].split(":"))
            argv[i] = f"{lo:g}:{hi:g}:{step * scale:.6g}"
    return argv


def test_commands_are_shortened_not_changed():
    assert shortened(["simulate", "--duration", "20"]) == ["simulate", "--duration", "4.0"]
    long = shortened(["sweep", "--range", "0.1:0.6:0.005", "--range", "0.3:1.3:0.01"])
    n = np.prod([(float(r.split(":")[1]) - float(r.split(":")[0])) / float(r.split(":")[2]) + 1
                 for r in (long[2], long[4])])
    assert n <= MAX_GRID and long[2].startswith("0.1:0.6:") and long[4].startswith("0.3:1.3:")
    assert shortened(["predict", "--duty-cycle", "0.4"]) == ["predict", "--duty-cycle", "0.4"]
    walks = shortened(["sweep", "--measure", "physics", "--param", "duty_cycle", "--values",
                       "0.35,0.45,0.5", "--param", "gait_cycle", "--values", "0.45,0.6,0.8"])
    assert walks[6] == "0.35,0.45" and walks[10] == "0.45,0.6"          # 2 x 2 walks
    assert shortened(["sweep", "--param", "duty_cycle", "--values", "0.3,0.4,0.5,0.6,0.7"])[4] \
        == "0.3,0.4,0.5,0.6,0.7"                                       # the model's: as written


@pytest.fixture(scope="module")
def doc_bag(tmp_path_factory, robot, gait):
    path = tmp_path_factory.mktemp("docbag") / "walk_bag"
    make_bag(path, robot, gait, "mcap", seconds=2.0)
    return path


@pytest.mark.parametrize("command", RUNNABLE)
@pytest.mark.slow
def test_documented_command_runs(command, doc_bag, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    argv = shortened(shlex.split(command.format(bag=doc_bag, tmp=tmp_path)))
    if argv[0] == "optimize":                      # the documented command on a small budget
        import functools
        from scalf_energy_ros.studies import optimize
        monkeypatch.setattr(optimize, "optimize_gait",
                            functools.partial(optimize.optimize_gait, maxiter=5))
    status = main(argv)
    out = capsys.readouterr()
    assert status == 0, out.err
    assert EXPECT[argv[0]] in out.out, out.out[-2000:]
    if "--plot" in argv:
        assert pathlib.Path(argv[argv.index("--plot") + 1]).read_bytes()[:4] == b"\x89PNG"
