"""One self-contained HTML page of results: summary table, solver statistics and figures.

`write_report` never prints. Figures are embedded as base64 PNG, so the page is a single file that
can be mailed or attached to CI artefacts. An input is a result file or a sweep directory (every
`*.h5` in it). The result files given directly are drawn together, overlaid as in `mltp plot
--compare`; a sweep directory gets its sweep figures (when its `summary.csv` has parameter
columns, see `mltp.results.plots.sweep_parameters`) and the result figures of its fastest
converged run. The page is written atomically (temporary file, then rename).
"""
from __future__ import annotations

import base64
import csv
import html
import io
from datetime import datetime, timezone
from pathlib import Path

import h5py
from matplotlib import rc_context
from matplotlib.figure import Figure

import mltp
from mltp.atomic import replacing
from mltp.results.h5io import read_summary, text
from mltp.results.plots import DPI, MODELS, STYLE, result_figures, sweep_figures, sweep_parameters

SUMMARY_COLUMNS = ("file", "track", "model", "status", "lap_time_s", "nodes", "variables", "constraints",
                   "iterations", "wall_s")
FILE_ATTRS = ("mltp_version", "casadi_version", "ipopt_version", "created_utc")
IN_SUMMARY = ("status", "lap_time_s", "iterations", "n_variables", "n_constraints", "nodes", "solve_wall_s")
CAPTIONS = {
    "track_map": "Racing line coloured by speed; the dashed box marks the zoomed window.",
    "track_map_zoom": "Racing line around the slowest corner; markers are the mesh nodes.",
    "velocities": "Forward velocity, lateral velocity and yaw rate of the chassis against distance.",
    "inputs": "Drive (+) / brake (-) torque and steering-wheel angle, constant on each interval.",
    "tyre_loads": "Vertical load on each wheel.",
    "gg": "g-g diagram: lateral against longitudinal acceleration, coloured by speed.",
    "friction": "Friction used by each tyre, sqrt(Fx^2 + Fy^2) / Fz.",
    "sweep_heatmap": "Sector time over the two-parameter grid.",
}
CSS = """
body { font-family: system-ui, sans-serif; margin: 2em auto; max-width: 1250px; color: #222; }
h1 { font-size: 1.6em; } h2 { font-size: 1.3em; margin-top: 2em; border-bottom: 1px solid #ccc; }
.scroll { overflow-x: auto; }
table { border-collapse: collapse; font-size: 0.9em; }
th, td { border: 1px solid #ccc; padding: 0.25em 0.6em; text-align: right; white-space: nowrap; }
th { background: #f2f2f2; } td.text { text-align: left; }
td.ok { color: #1a7f37; font-weight: bold; } td.bad { color: #c62828; font-weight: bold; }
figure { margin: 1.5em 0; } img { max-width: 100%; border: 1px solid #ddd; }
figcaption { font-size: 0.9em; color: #555; }
pre { background: #f7f7f7; padding: 0.8em; overflow-x: auto; font-size: 0.85em; }
"""


def _png(fig: Figure) -> str:
    buffer = io.BytesIO()
    with rc_context(STYLE):
        fig.savefig(buffer, format="png", dpi=DPI)
    return base64.b64encode(buffer.getvalue()).decode("ascii")


def _figures_html(figures: dict[str, Figure]) -> list[str]:
    parts = []
    for name, fig in figures.items():
        caption = CAPTIONS.get(name, "Sector time against the swept parameter." if name.startswith("sweep_") else "")
        parts.append(f'<figure><img src="data:image/png;base64,{_png(fig)}" alt="{html.escape(name)}">'
                     f"<figcaption><b>{html.escape(name)}</b>. {html.escape(caption)}</figcaption></figure>")
    return parts


def _cell(value) -> str:
    if isinstance(value, float):
        return f"<td>{value:.4g}</td>" if abs(value) < 1e-2 or abs(value) >= 1e5 else f"<td>{value:.3f}</td>"
    if isinstance(value, int) and not isinstance(value, bool):
        return f"<td>{value}</td>"
    return f'<td class="text">{html.escape(str(value))}</td>'


def _table(columns: list[str], rows: list[dict]) -> str:
    head = "".join(f"<th>{html.escape(c)}</th>" for c in columns)
    body = []
    for row in rows:
        cells = []
        for c in columns:
            value = row.get(c, "")
            if c == "status":
                css = "ok" if value == "converged" else "bad"
                cells.append(f'<td class="{css}">{html.escape(str(value))}</td>')
            else:
                cells.append(_cell(value))
        body.append("<tr>" + "".join(cells) + "</tr>")
    return f'<div class="scroll"><table><tr>{head}</tr>{"".join(body)}</table></div>'


def _plain(value):
    """An HDF5 attribute as a Python scalar (numpy scalars and bytes unwrapped)."""
    if isinstance(value, bytes):
        return value.decode()
    return value.item() if hasattr(value, "item") and getattr(value, "ndim", 1) == 0 else value


def solver_statistics(path: Path) -> list[dict]:
    """One row per model group: the file's version attributes and every scalar attribute of the group
    that the summary table does not already show."""
    rows = []
    with h5py.File(path, "r") as f:
        for model in MODELS:
            if model not in f:
                continue
            row = {"file": path.name, "model": model}
            row.update({k: text(f.attrs[k]) for k in FILE_ATTRS if k in f.attrs})
            for key, value in f[model].attrs.items():
                value = _plain(value)
                if key not in IN_SUMMARY and isinstance(value, (str, int, float)):
                    row[key] = value
            rows.append(row)
    return rows


def _columns(rows: list[dict]) -> list[str]:
    return list(dict.fromkeys(k for r in rows for k in r))


def _config(path: Path) -> str:
    with h5py.File(path, "r") as f:
        return text(f.attrs["config_yaml"])


def _sweep_rows(folder: Path) -> tuple[list[dict], list[str]]:
    """The rows of folder/summary.csv and its parameter columns ([] and [] without the file)."""
    table = folder / "summary.csv"
    if not table.is_file():
        return [], []
    with open(table, newline="") as fh:
        reader = csv.DictReader(fh)
        rows = list(reader)
        columns = list(reader.fieldnames or [])
    return rows, sweep_parameters(columns, rows)


def _fastest_converged(files: list[Path]) -> Path | None:
    rows = [r for f in files for r in read_summary(f) if r["status"] == "converged"]
    return Path(min(rows, key=lambda r: r["lap_time_s"])["file"]) if rows else None


def _section_for_files(title: str, files: list[Path], note: str = "") -> list[str]:
    summary = [dict(r, file=Path(r["file"]).name) for f in files for r in read_summary(f)]
    stats = [r for f in files for r in solver_statistics(f)]
    parts = [f"<h2>{html.escape(title)}</h2>"]
    if note:
        parts.append(f"<p>{html.escape(note)}</p>")
    parts += ["<h3>Summary</h3>", _table(list(SUMMARY_COLUMNS), summary),
              "<h3>Solver statistics</h3>", _table(_columns(stats), stats)]
    return parts


def write_report(inputs: list[Path], out_html: Path) -> Path:
    """Write the HTML report of `inputs` (result files and sweep directories) to out_html; returns it."""
    inputs = [Path(p) for p in inputs]
    if not inputs:
        raise ValueError("write_report: no inputs given")
    missing = [str(p) for p in inputs if not p.exists()]
    if missing:
        raise FileNotFoundError(f"write_report: no such file or directory: {', '.join(missing)}")
    files = [p for p in inputs if p.is_file()]
    folders = [p for p in inputs if p.is_dir()]

    parts = []
    configs: dict[Path, str] = {}
    if files:
        parts += _section_for_files("Results", files)
        parts.append("<h3>Figures</h3>")
        parts += _figures_html(result_figures(files))
        configs.update({f: _config(f) for f in files})
    for folder in folders:
        runs = sorted(folder.glob("*.h5"))
        if not runs:
            raise FileNotFoundError(f"write_report: {folder} holds no *.h5 result files")
        fastest = _fastest_converged(runs)
        note = (f"{len(runs)} result files; figures of the fastest converged run, {fastest.name}."
                if fastest is not None else f"{len(runs)} result files; none converged, so no result figures.")
        parts += _section_for_files(f"Sweep {folder.name}", runs, note)
        rows, params = _sweep_rows(folder)
        if params:
            parts.append(f"<h3>Sweep over {html.escape(', '.join(params))}</h3>")
            parts += _figures_html(sweep_figures(rows, params))
        if fastest is not None:
            parts.append(f"<h3>Figures of {html.escape(fastest.name)}</h3>")
            parts += _figures_html(result_figures([fastest]))
            configs[fastest] = _config(fastest)
    if configs:
        parts.append("<h2>Resolved configurations</h2>")
        parts += [f"<details><summary>{html.escape(str(path))}</summary><pre>{html.escape(text)}</pre></details>"
                  for path, text in configs.items()]

    created = datetime.now(timezone.utc).isoformat(timespec="seconds")
    page = ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            f"<title>mltp report</title><style>{CSS}</style></head><body>"
            f"<h1>mltp report</h1><p>mltp {html.escape(mltp.__version__)}, written {created}; inputs: "
            f"{html.escape(', '.join(str(p) for p in inputs))}</p>" + "\n".join(parts) + "</body></html>\n")

    out_html = Path(out_html)
    out_html.parent.mkdir(parents=True, exist_ok=True)
    with replacing(out_html) as tmp:
        tmp.write_text(page, encoding="utf-8")
    return out_html
