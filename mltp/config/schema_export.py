"""JSON Schema of the YAML files, for editors (`mltp schema run|car|track`)."""
from __future__ import annotations

from typing import Any

from pydantic import BaseModel

from mltp.config.errors import InputError, Problem
from mltp.config.schemas import CarFile, RunFile, TrackFile

SCHEMAS: dict[str, type[BaseModel]] = {"run": RunFile, "car": CarFile, "track": TrackFile}


def json_schema(kind: str) -> dict[str, Any]:
    """JSON Schema (draft 2020-12) of a run config, car or track YAML file."""
    model = SCHEMAS.get(kind)
    if model is None:
        raise InputError([Problem("", "schema kind", f"one of: {', '.join(SCHEMAS)}", value=kind)])
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        **model.model_json_schema(),
    }
