"""What the BAG arguments name: bags, directories of bags, globs, @list files (no Dask here)."""
import os

import pytest

from scalf_energy_ros.fleet.inputs import InputError, expand
from scalf_energy_ros.fleet.task import figure_stems


@pytest.fixture
def tree(tmp_path, monkeypatch):
    """fl/r1/d1/a (metadata.yaml), fl/r1/d2/b (an .mcap), fl/r2/c.db3 (a loose file in a
    directory: that directory is a bag, as rosbag2 reads it), fl/empty/, a link loop."""
    for d in ("fl/r1/d1/a", "fl/r1/d2/b", "fl/r2", "fl/empty/x"):
        (tmp_path / d).mkdir(parents=True)
    (tmp_path / "fl/r1/d1/a/metadata.yaml").write_text("rosbag2_bagfile_information: {}\n")
    (tmp_path / "fl/r1/d2/b/b_0.mcap").write_bytes(b"")
    (tmp_path / "fl/r2/c.db3").write_bytes(b"")
    os.symlink(tmp_path / "fl", tmp_path / "fl/r1/loop")
    monkeypatch.chdir(tmp_path)
    return tmp_path


def names(args):
    return [b.name for b in expand(args).bags]


def test_directories_globs_and_lists(tree):
    assert names(["fl"]) == ["fl/r1/d1/a", "fl/r1/d2/b", "fl/r2"]       # no loop followed
    assert names(["fl/r1/d*/*"]) == ["fl/r1/d1/a", "fl/r1/d2/b"]
    assert names(["fl/**/b"]) == ["fl/r1/d2/b"]
    (tree / "fl/list.txt").write_text("# today's\nr1/d2/b\n\n  r1/d1/a  \n")
    assert names(["@fl/list.txt"]) == ["fl/r1/d2/b", "fl/r1/d1/a"]     # relative to the list
    refs = expand(["fl/r2"]).bags
    assert refs[0].path == str(tree / "fl/r2") and os.path.isabs(refs[0].path)


def test_a_bag_named_twice_is_analysed_once(tree):
    got = expand(["fl/r1/d1/a", str(tree / "fl/r1/d1/a"), "fl"])
    assert [b.name for b in got.bags] == ["fl/r1/d1/a", "fl/r1/d2/b", "fl/r2"]
    assert len(got.notes) == 1 and "named twice" in got.notes[0]   # found again below: silent


@pytest.mark.parametrize("args, words", [
    (["fl/empty"], "not a rosbag2 bag, nor a directory of bags"),
    (["fl/zz*"], "matches no file"),
    (["@missing.txt"], "no such list file"),
    (["@fl"], "not a regular file"),
])
def test_names_of_nothing_are_one_clear_error(tree, args, words):
    with pytest.raises(InputError, match=words):
        expand(args)


def test_list_files_are_bounded(tree):
    (tree / "l1.txt").write_text("@l2.txt\n")
    with pytest.raises(InputError, match="list inside a list"):
        expand(["@l1.txt"])
    (tree / "l3.txt").write_text("x" * 5000 + "\n")
    with pytest.raises(InputError, match="not a path"):
        expand(["@l3.txt"])
    (tree / "l4.txt").write_bytes(b"\xff\xfe\x00")
    with pytest.raises(InputError, match="UTF-8"):
        expand(["@l4.txt"])


def test_a_missing_bag_is_passed_on_to_be_reported_in_its_row(tree):
    assert names(["nothing_here"]) == ["nothing_here"]


def test_figure_stems_are_unique(tree):
    bags = expand(["fl/r1/d1/a", "fl/r1/d2/b"]).bags
    assert figure_stems(bags) == ["a", "b"]
    (tree / "other/a").mkdir(parents=True)
    (tree / "other/a/metadata.yaml").write_text("x: 1\n")
    assert figure_stems(expand(["fl/r1/d1/a", "other/a"]).bags) == ["a", "00001_a"]
