"""Parametric studies: designs (grid, Sobol, Morris, LHS), Dask execution into a resumable zarr
store, and sensitivity indices.  Entry point: ``vbi-study study=<name>``; in Python,
``load_study`` + ``run_study``, and ``vbi.open_study`` for the results."""
from .runner import open_study, run_study
from .spec import StudySpec, compose_study, load_study, register_studies

__all__ = ["StudySpec", "compose_study", "load_study", "open_study", "register_studies", "run_study"]
