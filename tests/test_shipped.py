"""The shipped files (config/, msg_defs/) are found one way (shipped.py) by every reader, in
an install and in a checkout."""
import pathlib

from scalf_energy_ros import shipped
from scalf_energy_ros.bag.typestore import msg_dir
from scalf_energy_ros.loopback import profile_path
from scalf_energy_ros.model.description.config import default_config_path


def test_the_checkout_is_one_of_the_places():
    root = shipped.REPOSITORY
    assert (root / "package.xml").is_file() and (root / "scalf_energy_ros").is_dir()
    assert root / "config" / "scalf.yaml" in shipped.candidates("config", "scalf.yaml")


def test_every_reader_finds_its_file_where_shipped_finds_it(monkeypatch):
    monkeypatch.delenv("SCALF_ENERGY_CONFIG", raising=False)
    assert default_config_path() == shipped.shipped("config", "scalf.yaml")
    assert msg_dir() == shipped.shipped("msg_defs", "msg", "CylinderState.msg").parent
    assert profile_path() == shipped.shipped("config", "fastdds_loopback.xml")


def test_a_checkout_without_an_install_reads_its_own_files(monkeypatch):
    """With no share/ under the prefix (a fresh clone, before make setup), the repository's."""
    import sys
    monkeypatch.setattr(sys, "prefix", "/nonexistent-prefix")
    monkeypatch.setenv("AMENT_PREFIX_PATH", "/nonexistent-prefix")   # no ament index either
    monkeypatch.delenv("SCALF_ENERGY_CONFIG", raising=False)
    assert pathlib.Path(default_config_path()) == shipped.REPOSITORY / "config" / "scalf.yaml"
    assert msg_dir() == shipped.REPOSITORY / "msg_defs" / "msg"
    assert shipped.shipped("config", "no_such.yaml") is None
