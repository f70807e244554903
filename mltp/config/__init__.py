"""Run configs, car and track files: pydantic schemas, YAML loading with file/line errors, and
building the physics objects from them (physics never imports pydantic; only this package does)."""
from mltp.config.build import build_car, build_ribbon, build_settings
from mltp.config.errors import InputError, Problem
from mltp.config.loader import LoadedRun, load_car, load_run, load_track, load_tyre, read_car_file, read_track_file
from mltp.config.overrides import apply_overrides, parse_override
from mltp.config.schema_export import json_schema
from mltp.config.schemas import CarFile, RunFile, TrackFile

__all__ = [
    "CarFile",
    "InputError",
    "LoadedRun",
    "Problem",
    "RunFile",
    "TrackFile",
    "apply_overrides",
    "build_car",
    "build_ribbon",
    "build_settings",
    "json_schema",
    "load_car",
    "load_run",
    "load_track",
    "load_tyre",
    "parse_override",
    "read_car_file",
    "read_track_file",
]
