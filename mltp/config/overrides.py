"""`--set KEY=VALUE` overrides of the resolved run config (its car and track inlined).

KEY is a dotted path checked against the schemas, not against what the files happen to contain:
`mesh.spacing_m` may be set when the run config has no `mesh:` block, `car.brakes.balanc` may
not. VALUE is YAML (`0.62`, `false`, `null`, `1e-8`, `[1, 2]`); its type and range are checked
later, with the files, by the schemas.
"""
from __future__ import annotations

import copy
import difflib
import types
import typing
from collections.abc import Iterable, Mapping
from typing import Any

import yaml
from pydantic import BaseModel

from mltp.config.errors import OVERRIDE_SOURCE, InputError, Problem
from mltp.config.schemas import CarFile, RunBody, TrackFile
from mltp.config.yamlfile import parse_value

# The top level of a resolved run config: the run config's own keys plus the inlined car and track.
RESOLVED_TOP: dict[str, Any] = {
    "car": CarFile,
    "track": TrackFile,
    **{name: info.annotation for name, info in RunBody.model_fields.items()},
}

_ANY_KEY = object()  # a free-form mapping (e.g. solver.ipopt_options): every key is allowed


def parse_override(text: str) -> tuple[str, Any]:
    """`"car.brakes.balance=0.62"` -> `("car.brakes.balance", 0.62)`; InputError when malformed."""
    key, sep, raw = text.partition("=")
    key = key.strip()
    if not sep or not key:
        raise InputError(
            [Problem(OVERRIDE_SOURCE, "", "KEY=VALUE, e.g. car.brakes.balance=0.62", value=text)]
        )
    if any(not segment for segment in key.split(".")):
        raise InputError(
            [Problem(OVERRIDE_SOURCE, "", "a dotted key path like car.brakes.balance before '='", value=key)]
        )
    try:
        value = parse_value(raw)
    except yaml.YAMLError as exc:
        reason = getattr(exc, "problem", None) or str(exc)
        raise InputError([Problem(OVERRIDE_SOURCE, key, f"a YAML value ({reason})", value=raw)]) from None
    return key, value


def check_override_path(key: str) -> tuple[str, ...]:
    """Split a dotted key and check it names a key of the resolved run config's schema."""
    segments = tuple(key.split("."))
    level: Any = RESOLVED_TOP
    for depth, segment in enumerate(segments):
        parent = ".".join(segments[:depth]) or "the top level"
        if level is _ANY_KEY:
            level = None  # a free-form mapping's values are single values
            continue
        if level is None:
            raise InputError(
                [Problem(OVERRIDE_SOURCE, key, f"a known key path ({parent} is a single value, not a mapping)")]
            )
        if segment not in level:
            hint = difflib.get_close_matches(segment, list(level), n=1)
            suggestion = f"; did you mean {hint[0]}?" if hint else ""
            raise InputError(
                [
                    Problem(
                        OVERRIDE_SOURCE,
                        key,
                        f"a known key path ({parent} has keys: {', '.join(level)}{suggestion})",
                    )
                ]
            )
        level = _children(level[segment])
    return segments


def apply_overrides(resolved: Mapping[str, Any], overrides: Iterable[tuple[str, Any]]) -> dict[str, Any]:
    """A deep copy of `resolved` with each (dotted key, value) set, in order; InputError naming every
    unknown key path. Missing intermediate mappings are created."""
    result, problems = apply_overrides_collecting(resolved, overrides)
    if problems:
        raise InputError(problems)
    return result


def apply_overrides_collecting(
    resolved: Mapping[str, Any], overrides: Iterable[tuple[str, Any]]
) -> tuple[dict[str, Any], list[Problem]]:
    """Like `apply_overrides`, but return the problems with the result of the valid overrides."""
    result = copy.deepcopy(dict(resolved))
    problems: list[Problem] = []
    for key, value in overrides:
        try:
            segments = check_override_path(key)
        except InputError as exc:
            problems.extend(exc.problems)
            continue
        target = result
        for segment in segments[:-1]:
            child = target.get(segment)
            if not isinstance(child, dict):
                child = target[segment] = {}
            target = child
        target[segments[-1]] = copy.deepcopy(value)
    return result, problems


def _children(annotation: Any) -> Any:
    """What lies below a field: a dict of field name -> annotation, _ANY_KEY, or None (a value)."""
    origin = typing.get_origin(annotation)
    if origin is typing.Annotated:
        return _children(typing.get_args(annotation)[0])
    if origin in (typing.Union, types.UnionType):
        for member in typing.get_args(annotation):
            below = _children(member)
            if below is not None:
                return below
        return None
    if origin is dict or annotation is dict:
        return _ANY_KEY
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return {name: info.annotation for name, info in annotation.model_fields.items()}
    return None
