"""Parametric studies: designs (grid, Sobol, Morris, LHS), Dask execution into a resumable zarr
store, and sensitivity indices.  Entry point: ``vbi-study study=<name>``; in Python,
``load_study`` + ``run_study``, and ``vbi.open_study`` for the results."""
from .discovery import compose_study, register_studies
from .runner import run_study
from .spec import StudySpec, load_study
from .store import open_study

__all__ = ["StudySpec", "compose_study", "load_study", "open_study", "register_studies", "run_study"]
