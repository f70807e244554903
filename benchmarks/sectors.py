"""The benchmarks' Mount Panorama sector: s = 2000-4000 m of the public TUMRT 3D bounds
(../shared/data/tracks/tumrt-3d/, see its PROVENANCE.md), imported into a track YAML file."""
from __future__ import annotations

from pathlib import Path

from mltp.track.importers import import_bounds3d_csv, write_track_yaml

ROOT = Path(__file__).resolve().parents[1]
PANORAMA = ROOT.parent / "shared" / "data" / "tracks" / "tumrt-3d" / "mount_panorama_bounds_3d.csv"
PANORAMA_SECTOR = (2000.0, 4000.0)  # [m] along the lap, the 2 km of the paper's sector length


def panorama_sector(folder: Path) -> Path | None:
    """The sector's track file written into `folder`, or None where the shared data is absent."""
    if not PANORAMA.is_file():
        return None
    path = folder / "panorama_2000_4000.yaml"
    s_from, s_to = PANORAMA_SECTOR
    write_track_yaml(path, import_bounds3d_csv(PANORAMA, closed=True, s_from=s_from, s_to=s_to,
                                               name="panorama_2000_4000"))
    return path
