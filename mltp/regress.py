"""Lap-time regression: re-solve reference cases and compare their sector times with stored ones.

A baselines file lists cases:

    cases:
      - name: short-dt-40
        config: ../../configs/demo.yaml     # relative to the baselines file
        overrides: [mesh.nodes=40, mesh.spacing_m=null]
        model: dt
        expected_s: 8.6732                  # sector time [s]; null until --update fills it in
        tolerance_s: 1.0e-3

A case passes when it converges and |got - expected| <= tolerance. `update_baselines` rewrites
the expected values of the converged cases in place: every other line, comments included, stays.
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from mltp.atomic import replacing
from mltp.config import InputError, Problem, load_run
from mltp.config.yamlfile import dotted, read_yaml


class _Case(BaseModel):
    model_config = ConfigDict(extra="forbid")
    name: str = Field(min_length=1)
    config: str
    overrides: list[str] = Field(default_factory=list)
    model: str = "dt"
    expected_s: float | None = None
    tolerance_s: float = Field(gt=0)


class _Baselines(BaseModel):
    model_config = ConfigDict(extra="forbid")
    cases: list[_Case] = Field(min_length=1)


@dataclass(frozen=True)
class Case:
    name: str
    config: Path  # resolved against the baselines file's folder
    config_text: str  # as written in the file
    overrides: tuple[str, ...]
    model: str
    expected_s: float | None
    tolerance_s: float


@dataclass(frozen=True)
class CaseOutcome:
    case: Case
    status: str  # the solver's status ("converged" or IPOPT's)
    got_s: float

    @property
    def difference_s(self) -> float | None:
        return None if self.case.expected_s is None else self.got_s - self.case.expected_s

    @property
    def passed(self) -> bool:
        d = self.difference_s
        return self.status == "converged" and d is not None and abs(d) <= self.case.tolerance_s


def load_baselines(path: Path) -> list[Case]:
    """Read and validate a baselines file; InputError naming the file, key and line of each problem."""
    document = read_yaml(path)
    try:
        spec = _Baselines.model_validate(document.data)
    except ValidationError as exc:
        problems = [Problem(document.label, dotted(tuple(e["loc"])), e["msg"][:1].lower() + e["msg"][1:],
                            line=document.line_of(tuple(e["loc"]))) for e in exc.errors(include_url=False)]
        raise InputError(problems) from None
    names = [c.name for c in spec.cases]
    problems = [Problem(document.label, f"cases[{i}].name", "a name no other case has", value=c.name,
                        line=document.line_of(("cases", i, "name")))
                for i, c in enumerate(spec.cases) if names.count(c.name) > 1]
    problems += [Problem(document.label, f"cases[{i}].config", "an existing run config, relative to this file",
                         value=c.config, line=document.line_of(("cases", i, "config")))
                 for i, c in enumerate(spec.cases) if not (path.parent / c.config).is_file()]
    if problems:
        raise InputError(problems)
    return [Case(c.name, path.parent / c.config, c.config, tuple(c.overrides), c.model, c.expected_s, c.tolerance_s)
            for c in spec.cases]


def run_case(case: Case) -> CaseOutcome:
    from mltp.pipeline import solve_case

    run = load_run(case.config, case.overrides)
    result = solve_case(run, model=case.model)
    res = result.models[case.model]
    return CaseOutcome(case, res.status, res.lap_time)


def run_regression(cases: list[Case], on_case: Callable[[CaseOutcome], None] | None = None) -> list[CaseOutcome]:
    """Re-solve every case (input errors of every case first, before any solve)."""
    problems = []
    for case in cases:
        try:
            load_run(case.config, case.overrides)
        except InputError as exc:
            problems += [Problem(f"{p.source} (case {case.name})", p.key, p.expected, p.line, p.column, p.value)
                         for p in exc.problems]
    if problems:
        raise InputError(problems)
    outcomes = []
    for case in cases:
        outcome = run_case(case)
        outcomes.append(outcome)
        if on_case is not None:
            on_case(outcome)
    return outcomes


def update_baselines(path: Path, outcomes: list[CaseOutcome]) -> int:
    """Write the sector times of the converged outcomes into `path` as expected values (atomically);
    returns how many were updated. Only each case's `expected_s` value changes (a case without the
    key gets one after its name); comments and layout stay. Cases that did not converge keep theirs."""
    document = read_yaml(path)
    lines = path.read_text().splitlines(keepends=True)
    index = {c["name"]: i for i, c in enumerate(document.data["cases"])}
    inserts = []
    updated = 0
    for o in outcomes:
        if o.status != "converged":
            continue
        i = index[o.case.name]
        value = f"{round(o.got_s, 6)}"
        line = document.lines.get(("cases", i, "expected_s"))
        if line is not None:
            lines[line - 1] = _with_value(lines[line - 1], "expected_s", value)
        else:
            name_line = document.lines[("cases", i, "name")]
            text = lines[name_line - 1]
            column = text.index("name:")
            inserts.append((name_line, " " * column + f"expected_s: {value}\n"))
        updated += 1
    for after, text in sorted(inserts, reverse=True):
        lines.insert(after, text)
    with replacing(path, keep_mode=True) as tmp:
        tmp.write_text("".join(lines))
    return updated


def _with_value(line: str, key: str, value: str) -> str:
    """`line` (holding `key: old  # comment`) with the value replaced, the comment kept."""
    head, rest = line.split(f"{key}:", 1)
    old = rest.split("#", 1)[0].rstrip("\n").strip()
    comment = rest[rest.index("#"):].rstrip("\n") if "#" in rest else ""
    padding = " " * max(1, len(old) - len(value) + 1) if comment else ""
    return f"{head}{key}: {value}{padding}{comment}\n"
