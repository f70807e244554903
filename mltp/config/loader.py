"""Load a run config with its car and track: validate everything, report every problem at once.

`load_run` reads the run config, reads the car and track files it names (or takes them inline),
puts them in place of their paths (the *resolved* config), applies `--set` overrides, validates
the three parts against their schemas and builds the physics objects. Every problem in any of the
files or overrides is collected into one `InputError`, each naming its file and YAML line, or
`--set` for a value that came from the command line.
"""
from __future__ import annotations

import difflib
import hashlib
import os
import typing
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml
from pydantic import BaseModel, ValidationError

from mltp.config.build import build_car, build_ribbon, build_settings
from mltp.config.errors import NOTHING, OVERRIDE_SOURCE, InputError, Problem
from mltp.config.overrides import apply_overrides_collecting, parse_override
from mltp.config.schemas import CarFile, RunBody, RunFile, TrackFile
from mltp.config.tir import read_tir
from mltp.config.yamlfile import KeyPath, YamlDocument, dotted, read_yaml
from mltp.ocp.settings import RunSettings
from mltp.track.ribbon import Ribbon
from mltp.vehicle.params import CarParams, MagicFormula

Override = str | tuple[str, Any]  # "KEY=VALUE" as typed, or an already parsed (key, value)

_PARTS = {"car": ("car", CarFile), "track": ("track", TrackFile)}


@dataclass(frozen=True)
class LoadedRun:
    config_path: Path
    run: RunFile  # car / track: the path as written, or the inline (validated, overridden) mapping
    car_file: CarFile
    track_file: TrackFile
    car_source: Path  # the file the car came from (the run config when inline)
    track_source: Path
    settings: RunSettings
    car: CarParams
    ribbon: Ribbon
    resolved: dict[str, Any]  # car and track inlined, overrides applied, defaults filled in
    resolved_yaml: str
    sha256: str  # of resolved_yaml


def read_car_file(path: str | Path) -> CarFile:
    document = read_yaml(path)
    car = _validated(CarFile, document.data, _file_locator(document))
    return resolve_tyre_file(car, Path(path).parent, document.label, document.line_of(("tyre", "tir")))


def resolve_tyre_file(car: CarFile, base: Path, label: str, line: int | None) -> CarFile:
    """The car with its `tyre.tir` path made absolute (relative to `base`, the car file's folder);
    InputError when there is no such file."""
    if car.tyre.tir is None:
        return car
    path = Path(os.path.normpath(base / car.tyre.tir))
    if not path.is_file():
        raise InputError([Problem(label, "tyre.tir", f"the path of a .tir file, relative to this file ({path} not "
                                  "found)", line=line, value=car.tyre.tir)])
    return car.model_copy(update={"tyre": car.tyre.model_copy(update={"tir": str(path.resolve())})})


def load_tyre(path: str | Path) -> MagicFormula:
    """The Magic Formula of a .tir property file, or of a car YAML's tyre."""
    path = Path(path)
    if path.suffix.lower() == ".tir":
        if not path.is_file():
            raise InputError([Problem(str(path), "", "an existing .tir file")])
        return read_tir(path)
    return load_car(path).tyre


def read_track_file(path: str | Path) -> TrackFile:
    document = read_yaml(path)
    return _validated(TrackFile, document.data, _file_locator(document))


def load_car(path: str | Path) -> CarParams:
    return build_car(read_car_file(path))


def load_track(path: str | Path) -> Ribbon:
    document = read_yaml(path)
    track = _validated(TrackFile, document.data, _file_locator(document))
    return build_ribbon(track, document.label, line=document.line_of(("centerline",)))


def load_run(path: str | Path, overrides: Sequence[Override] = ()) -> LoadedRun:
    config_path = Path(path)
    run_doc = read_yaml(config_path)
    problems: list[Problem] = []

    pairs: list[tuple[str, Any]] = []
    for override in overrides:
        if isinstance(override, str):
            try:
                pairs.append(parse_override(override))
            except InputError as exc:
                problems.extend(exc.problems)
        else:
            pairs.append(override)

    # Car and track: read the files named by the run config, or take the inline mappings.
    part_docs: dict[str, tuple[YamlDocument, KeyPath]] = {}
    resolved_raw: dict[str, Any] = {}
    for key, (what, _schema) in _PARTS.items():
        found = _read_part(run_doc, key, what, problems)
        if found is not None:
            part_docs[key] = found
            document, prefix = found
            resolved_raw[key] = document.data if not prefix else run_doc.data[key]
    resolved_raw.update({k: v for k, v in run_doc.data.items() if k not in _PARTS})

    resolved_raw, override_problems = apply_overrides_collecting(resolved_raw, pairs)
    problems.extend(override_problems)
    overridden = [tuple(key.split(".")) for key, _ in pairs]

    def locator_for(top: str | None) -> Callable[[KeyPath], tuple[str, str, int | None]]:
        def locate(loc: KeyPath) -> tuple[str, str, int | None]:
            full = loc if top is None else (top, *loc)
            if any(_is_prefix(key, full) for key in overridden):
                return OVERRIDE_SOURCE, dotted(full), None
            if top is not None and top in part_docs:
                document, prefix = part_docs[top]
                inner = (*prefix, *loc)
                return document.label, dotted(inner), document.line_of(inner)
            return run_doc.label, dotted(full), run_doc.line_of(full)

        return locate

    validated: dict[str, Any] = {}
    for key, (_what, schema) in _PARTS.items():
        if key in resolved_raw:
            try:
                validated[key] = _validated(schema, resolved_raw[key], locator_for(key))
            except InputError as exc:
                problems.extend(exc.problems)
    body_raw = {k: v for k, v in resolved_raw.items() if k not in _PARTS}
    try:
        body = _validated(RunBody, body_raw, locator_for(None))
    except InputError as exc:
        problems.extend(exc.problems)
    if problems:
        raise InputError(problems)

    car_doc, car_prefix = part_docs["car"]
    car_base = car_doc.path.parent if car_doc.path is not None else config_path.parent
    car_file: CarFile = resolve_tyre_file(validated["car"], car_base, car_doc.label,
                                          car_doc.line_of((*car_prefix, "tyre", "tir")))
    track_file: TrackFile = validated["track"]
    track_doc, track_prefix = part_docs["track"]
    track_source = _source_path(track_doc, config_path)
    ribbon = build_ribbon(
        track_file, track_doc.label, line=track_doc.line_of((*track_prefix, "centerline"))
    )

    run = RunFile(
        car=run_doc.data["car"] if isinstance(run_doc.data["car"], str) else car_file,
        track=run_doc.data["track"] if isinstance(run_doc.data["track"], str) else track_file,
        **{name: getattr(body, name) for name in RunBody.model_fields},
    )
    resolved = {
        "car": car_file.model_dump(mode="json"),
        "track": track_file.model_dump(mode="json"),
        **body.model_dump(mode="json"),
    }
    resolved_yaml = yaml.safe_dump(resolved, sort_keys=False, default_flow_style=None, allow_unicode=True)
    return LoadedRun(
        config_path=config_path,
        run=run,
        car_file=car_file,
        track_file=track_file,
        car_source=_source_path(part_docs["car"][0], config_path),
        track_source=track_source,
        settings=build_settings(run),
        car=build_car(car_file),
        ribbon=ribbon,
        resolved=resolved,
        resolved_yaml=resolved_yaml,
        sha256=hashlib.sha256(resolved_yaml.encode("utf-8")).hexdigest(),
    )


def _read_part(
    run_doc: YamlDocument, key: str, what: str, problems: list[Problem]
) -> tuple[YamlDocument, KeyPath] | None:
    """The document holding the car or track and the key path of its root in that document."""
    value = run_doc.data.get(key, NOTHING)
    line = run_doc.line_of((key,))
    if value is NOTHING:
        problems.append(
            Problem(run_doc.label, key, f"the path of the {what} YAML file, relative to this file (missing)", line=line)
        )
        return None
    if isinstance(value, dict):
        return run_doc, (key,)
    if not isinstance(value, str):
        problems.append(
            Problem(
                run_doc.label,
                key,
                f"the path of the {what} YAML file (a string), or the {what} as a mapping",
                line=line,
                value=value,
            )
        )
        return None
    base = run_doc.path.parent if run_doc.path is not None else Path()
    part_path = Path(os.path.normpath(base / value))
    if not part_path.is_file():
        problems.append(
            Problem(
                run_doc.label,
                key,
                f"the path of an existing {what} file, relative to this file ({part_path} not found)",
                line=line,
                value=value,
            )
        )
        return None
    try:
        return read_yaml(part_path), ()
    except InputError as exc:
        problems.extend(exc.problems)
        return None


def _source_path(document: YamlDocument, config_path: Path) -> Path:
    return document.path if document.path is not None else config_path


def _is_prefix(short: tuple[Any, ...], long: tuple[Any, ...]) -> bool:
    return len(short) <= len(long) and tuple(str(s) for s in long[: len(short)]) == short


_M = typing.TypeVar("_M", bound=BaseModel)


def _file_locator(document: YamlDocument) -> Callable[[KeyPath], tuple[str, str, int | None]]:
    def locate(loc: KeyPath) -> tuple[str, str, int | None]:
        return document.label, dotted(loc), document.line_of(loc)

    return locate


def _validated(
    schema: type[_M], data: Any, locate: Callable[[KeyPath], tuple[str, str, int | None]]
) -> _M:
    """schema.model_validate(data), with its errors as Problems placed by `locate`."""
    try:
        return schema.model_validate(data)
    except ValidationError as exc:
        problems = []
        for error in exc.errors(include_url=False):
            loc = tuple(error["loc"])
            source, key, line = locate(loc)
            whole_mapping = error["type"] == "value_error" and isinstance(error["input"], dict)
            value = NOTHING if error["type"] == "missing" or whole_mapping else error["input"]
            problems.append(Problem(source, key, _expected(schema, loc, error), line=line, value=value))
        raise InputError(problems) from None


def _expected(schema: type[BaseModel], loc: KeyPath, error: Any) -> str:
    kind = error["type"]
    ctx = error.get("ctx", {})
    if kind == "extra_forbidden":
        keys = _field_names(schema, loc[:-1])
        hint = difflib.get_close_matches(str(loc[-1]), keys, n=1)
        where = dotted(loc[:-1]) or "the top level"
        suggestion = f"; did you mean {hint[0]}?" if hint else ""
        return f"a known key ({where} has keys: {', '.join(keys)}{suggestion})"
    text = _MESSAGES.get(kind)
    if text is None:
        text = str(ctx["error"]) if kind == "value_error" else error["msg"][:1].lower() + error["msg"][1:]
    else:
        text = text.format(**{k: _number(v) for k, v in ctx.items()})
    description = _description(schema, loc)
    return f"{text} ({description})" if description else text


_MESSAGES = {
    "missing": "a value for this required key",
    "float_type": "a number",
    "int_type": "an integer",
    "int_from_float": "an integer",
    "bool_type": "true or false",
    "string_type": "a string",
    "list_type": "a list",
    "dict_type": "a mapping",
    "model_type": "a mapping of keys",
    "model_attributes_type": "a mapping of keys",
    "finite_number": "a finite number",
    "greater_than": "a number > {gt}",
    "greater_than_equal": "a number >= {ge}",
    "less_than": "a number < {lt}",
    "less_than_equal": "a number <= {le}",
    "literal_error": "{expected}",
    "too_short": "a list of at least {min_length} values",
    "string_too_short": "a non-empty string",
}


def _number(value: Any) -> str:
    return f"{value:g}" if isinstance(value, float) else str(value)


def _field_names(schema: type[BaseModel], loc: KeyPath) -> list[str]:
    model = _model_at(schema, loc)
    return list(model.model_fields) if model is not None else []


def _description(schema: type[BaseModel], loc: KeyPath) -> str | None:
    model: type[BaseModel] | None = schema
    description = None
    for segment in loc:
        if isinstance(segment, int):
            continue  # an item of a list field: described by the field
        if model is None or segment not in model.model_fields:
            return None
        info = model.model_fields[segment]
        description = info.description
        model = _model_of(info.annotation)
    return description


def _model_at(schema: type[BaseModel], loc: KeyPath) -> type[BaseModel] | None:
    model: type[BaseModel] | None = schema
    for segment in loc:
        if isinstance(segment, int):
            continue
        if model is None or segment not in model.model_fields:
            return None
        model = _model_of(model.model_fields[segment].annotation)
    return model


def _model_of(annotation: Any) -> type[BaseModel] | None:
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation
    for member in typing.get_args(annotation):
        model = _model_of(member)
        if model is not None:
            return model
    return None
