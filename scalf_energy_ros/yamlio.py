"""YAML as the package reads it: the safe loader, in libyaml's C form where PyYAML has it (a
config, a bag's metadata.yaml and its QoS text parse 5-10x faster than in pure Python; the
same documents, the same ``yaml.YAMLError`` on bad text)."""
from __future__ import annotations

import yaml

LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


def safe_load(text: str):
    """``yaml.safe_load``, by the fastest safe loader there is."""
    return yaml.load(text, Loader=LOADER)
