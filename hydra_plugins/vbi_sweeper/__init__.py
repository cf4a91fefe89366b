"""Hydra sweeper plugin for ``vbi-run -m`` (``hydra/sweeper=vbi``, vbi-run's default).

The sweeper is Hydra's basic one with a cheaper check of each batch: see :mod:`.vbi_sweeper`.
"""
