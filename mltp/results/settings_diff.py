"""The setup values of result files: what a set of runs varied, read from their resolved configs.

Every result stores its fully resolved run config (`config_yaml`, car and track inlined). Its scalar
leaves, as dotted paths (the `--set` keys, e.g. `car.brakes.balance`), say what each run was; the
paths whose values differ between files are what a sweep or a comparison varied. Lists (track
samples, tyre tables) are left out: they are data, not settings.
"""
from __future__ import annotations

from pathlib import Path

import h5py
import yaml

from mltp.results.h5io import text


def scalar_settings(config_yaml: str) -> dict[str, object]:
    """Dotted path -> value of every scalar leaf of a resolved config (lists left out)."""
    flat: dict[str, object] = {}

    def walk(node, prefix: str) -> None:
        if isinstance(node, dict):
            for key, value in node.items():
                walk(value, f"{prefix}.{key}" if prefix else str(key))
        elif not isinstance(node, list):
            flat[prefix] = node
    walk(yaml.safe_load(config_yaml), "")
    return flat


def file_settings(path: str | Path) -> dict[str, object]:
    """`scalar_settings` of a result file's stored config."""
    with h5py.File(path, "r") as f:
        return scalar_settings(text(f.attrs["config_yaml"]))


def varied_settings(settings: list[dict[str, object]]) -> list[str]:
    """The paths whose values are not the same in every one of `settings` (in first-seen order);
    a path missing from some counts as varied."""
    paths = list(dict.fromkeys(p for s in settings for p in s))
    return [p for p in paths if len({repr(s.get(p)) for s in settings}) > 1]
