"""Hydra launcher plugin running multirun jobs as Dask tasks (``hydra/launcher=dask``).

``hydra_plugins`` is a namespace package (no ``__init__.py``) so that Hydra's plugin scan finds
this package next to every other installed plugin.  The launcher class and its config live in
:mod:`.dask_launcher`; the Dask-dependent code is in :mod:`._core`, which Hydra's scan skips
(leading underscore) so that ``distributed`` is only imported when the launcher is used.
"""
