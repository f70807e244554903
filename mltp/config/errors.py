"""Input errors: every problem found in the YAML files and `--set` overrides, with where it is.

`str(InputError)` renders one line per problem, e.g.

    cars/fsae.yaml:33: brakes.balance = 1.4: expected a number <= 1 (front share of the brake torque [-])
    --set mesh.nodes = 'many': expected an integer (number of mesh intervals N ...)
"""
from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

import yaml


class _Nothing:
    """Marks a problem that has no offending value (a missing key, a file that is not there)."""

    def __repr__(self) -> str:
        return "NOTHING"


NOTHING: Any = _Nothing()

OVERRIDE_SOURCE = "--set"  # the source of problems in command-line overrides


def show_value(value: Any, limit: int = 60) -> str:
    """A short YAML-like rendering of a value for error messages; a longer one keeps its start and
    its end (a path's file name), the middle cut."""
    if isinstance(value, str):
        text = repr(value)
    elif isinstance(value, (bool, int, float)) or value is None:
        text = yaml.safe_dump(value, default_flow_style=True).split("\n", 1)[0]
    else:
        try:
            text = yaml.safe_dump(value, default_flow_style=True, width=10_000).strip()
        except yaml.YAMLError:
            text = repr(value)
    if len(text) <= limit:
        return text
    head = (limit - 3) // 2
    return text[:head] + "..." + text[len(text) - (limit - 3 - head):]


@dataclass(frozen=True)
class Problem:
    """One thing wrong with the input.

    source: the file (as the user would name it), OVERRIDE_SOURCE for a `--set` override, or ""
    key: dotted key path inside that source ("" when the problem is the file itself); for an
        override, the path in the resolved run config (`car.brakes.balance`)
    line, column: 1-based position in the file, where known
    value: the offending value (NOTHING when there is none, e.g. a missing key)
    expected: what would have been accepted, phrased to follow "expected "
    """

    source: str
    key: str
    expected: str
    line: int | None = None
    column: int | None = None
    value: Any = NOTHING

    def __str__(self) -> str:
        where = self.source
        if self.line is not None:
            where += f":{self.line}"
            if self.column is not None:
                where += f":{self.column}"
        subject = self.key
        if self.value is not NOTHING:
            subject = f"{subject} = {show_value(self.value)}" if subject else show_value(self.value)
        parts = [p for p in (where, subject) if p]
        if where == OVERRIDE_SOURCE and subject:
            parts = [f"{where} {subject}"]
        return ": ".join([*parts, f"expected {self.expected}"])


class InputError(Exception):
    """Bad input: one or more problems in the run config, car, track or command-line overrides."""

    def __init__(self, problems: Iterable[Problem]):
        unique: dict[str, Problem] = {}
        for problem in problems:
            unique.setdefault(str(problem), problem)
        if not unique:
            raise ValueError("an InputError needs at least one problem")
        self.problems: tuple[Problem, ...] = tuple(unique.values())
        super().__init__(str(self))

    def __str__(self) -> str:
        return "\n".join(str(p) for p in self.problems)
