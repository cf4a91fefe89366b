"""The ``hydra/sweeper=vbi`` config and sweeper class.

Hydra's basic sweeper composes every job of a batch to check that it composes, before the
launcher composes each job again to run it: two compositions of about 60 ms a job, against a
run of a few milliseconds.  This sweeper is the basic one (the same jobs, order, batches and
``hydra.sweeper.params``) with one change: a job that differs from an already composed job of
the batch only in plain values at the same keys, each of the kind of the value it replaces, is
known to compose and is not composed again (:func:`vbi.cli.plain_values` and
:func:`vbi.cli.composes_like`, the check ``vbi-run`` makes before Hydra starts).  Every other job
(another preset, an added or deleted key, an interpolation, a null, another kind of value,
Hydra's own keys) is composed as before, with Hydra's message if it fails.

No ``from __future__ import annotations``: Hydra's scan executes the module before it is in
``sys.modules``, where ``dataclass`` cannot resolve string annotations.
"""
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from hydra.core.config_store import ConfigStore
from hydra.plugins.sweeper import Sweeper
from hydra.types import HydraContext, TaskFunction
from omegaconf import DictConfig, OmegaConf


@dataclass
class VbiSweeperConf:
    """``hydra.sweeper`` settings: those of Hydra's basic sweeper (``max_batch_size``: jobs
    per batch, null for all; ``params``: sweeps given in the configuration)."""

    _target_: str = "hydra_plugins.vbi_sweeper.vbi_sweeper.VbiSweeper"
    max_batch_size: int | None = None
    params: dict[str, str] | None = field(default=None)


ConfigStore.instance().store(group="hydra/sweeper", name="vbi", node=VbiSweeperConf, provider="vbi_sweeper")


class VbiSweeper(Sweeper):
    """Hydra's basic sweeper, checking a batch with one composition per shape of its jobs.

    It runs a ``BasicSweeper`` with this class's check in place of its own: Hydra's plugin scan
    executes its core plugins' modules again, so a subclass could hold an outdated base class.
    """

    def __init__(self, max_batch_size: int | None = None, params: dict[str, str] | None = None) -> None:
        from hydra._internal.core_plugins.basic_sweeper import BasicSweeper

        self.basic = BasicSweeper(max_batch_size=max_batch_size, params=params)
        self.basic.validate_batch_is_legal = self.validate_batch_is_legal     # type: ignore[method-assign]
        self.compositions = 0      # jobs composed by the last check (the others were known to compose)

    def setup(self, *, hydra_context: HydraContext, task_function: TaskFunction, config: DictConfig) -> None:
        self.basic.setup(hydra_context=hydra_context, task_function=task_function, config=config)

    def sweep(self, arguments: list[str]) -> Any:
        return self.basic.sweep(arguments)

    def validate_batch_is_legal(self, batch: Sequence[Sequence[str]]) -> None:
        """Raise, with Hydra's message, if a job of ``batch`` does not compose."""
        from vbi.cli import composes_like, plain_values

        basic = self.basic            # set up by Hydra: its context and the sweep's configuration
        assert basic.hydra_context is not None and basic.config is not None
        composed: dict[tuple, Any] = {}     # shape -> the plain configuration of a composed job
        self.compositions = 0
        for overrides in batch:
            split = plain_values(list(overrides))
            if split is not None and composes_like(composed.get(split[0]), split[1]):
                continue
            cfg = basic.hydra_context.config_loader.load_sweep_config(master_config=basic.config,
                                                                      sweep_overrides=list(overrides))
            self.compositions += 1
            if split is not None:
                # unresolved: a key holding an interpolation reads as a string, which a number
                # does not replace (composed, to be safe)
                composed.setdefault(split[0], OmegaConf.to_container(cfg, resolve=False))
