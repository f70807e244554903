"""mltp: minimum-lap-time planning of race cars on 3D tracks (Domenighini et al., Designs 2023)."""

__version__ = "0.1.0"
