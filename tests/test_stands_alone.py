"""The repository stands alone: no file refers to material outside it (a user's clone has only
the repository)."""
import pathlib
import subprocess

REPO = pathlib.Path(__file__).resolve().parents[1]
OUTSIDE = ("../shared", "shared/PAPER_ERRATA", "PAPER_ERRATA.md", "ROS_TOOLCHAIN.md",
           "ros-jazzy-pins.txt", "STYLE.md")
# CI may use the project's ROS tool installer where it sits beside the checkout (it installs the
# real ros2 tools, which PyPI lacks, so the launch tests run); it runs only if it is there
OPTIONAL = {".ci/run": ("../shared",)}


def test_no_file_points_outside_the_repository():
    files = subprocess.run(["git", "ls-files"], cwd=REPO, capture_output=True, text=True,
                           check=True).stdout.split()
    me = pathlib.Path(__file__).relative_to(REPO).as_posix()
    hits = []
    for name in files:
        if name == me:
            continue
        try:
            text = (REPO / name).read_text(errors="ignore")
        except (IsADirectoryError, FileNotFoundError):
            continue
        hits += [f"{name}: {needle}" for needle in OUTSIDE
                 if needle in text and needle not in OPTIONAL.get(name, ())]
    assert not hits, hits
