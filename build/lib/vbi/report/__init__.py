"""Reports: figures (PNG + SVG), ``report.md`` and a self-contained ``report.html`` from a study
run dir (``study.zarr``, ``sensitivity.nc``) or a ``vbi-run`` result (``result.nc``)."""
from .build import build_report

__all__ = ["build_report"]
