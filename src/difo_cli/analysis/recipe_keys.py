"""A recipe as flat dotted keys, so two recipes compare key by key: the report groups runs by
them, and a sweep checks that a run it would skip or resume is the recipe it now resolves.
Plain data, as all of ``analysis``: the report stays free of the schema and of torch."""

from __future__ import annotations

import json
from typing import Any

# Keys that say how or where a run ran, not what it computes.
IGNORED_KEYS = ("name", "seeds", "torch_threads", "device", "checkpoint")


def flat_keys(node: Any, prefix: str = "") -> dict[str, str]:
    """``{dotted key: JSON text}`` of a recipe's plain data."""
    if isinstance(node, dict):
        return {k: v for key, value in node.items() for k, v in flat_keys(value, f"{prefix}{key}.").items()}
    return {prefix[:-1]: json.dumps(node, sort_keys=True)}


def counted(key: str) -> bool:
    """Whether ``key`` changes what a run computes (not one of :data:`IGNORED_KEYS`)."""
    return not any(key == k or key.startswith(f"{k}.") for k in IGNORED_KEYS)
