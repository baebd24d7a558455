"""YAML as the package reads it: the safe loader, in libyaml's C form where PyYAML has it (a
config, a bag's metadata.yaml and its QoS text parse 5-10x faster than in pure Python; the
same documents, the same ``yaml.YAMLError`` on bad text)."""
from __future__ import annotations

import re

import yaml

LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


class ParamLoader(LOADER):
    """The safe loader that types a plain number as ``ros2 param`` does (rcl's parser reads a
    plain scalar that ``strtod`` takes whole as a double). PyYAML follows YAML 1.1, whose
    floats need a dot and a signed exponent: ``1e-3``, ``25e-2`` and ``1.0e300`` were text to
    it, doubles to a node. Quoted text stays text for both."""


ParamLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)[eE][-+]?[0-9]+$"),
    list("-+0123456789."))


def safe_load(text: str):
    """``yaml.safe_load``, by the fastest safe loader there is."""
    return yaml.load(text, Loader=LOADER)


def load_params_text(text: str):
    """A ``ros2 param`` file's document, its numbers typed as a node types them."""
    return yaml.load(text, Loader=ParamLoader)
