"""The ``hydra/launcher=dask`` config and launcher class.

Kept free of Dask imports: Hydra imports this module on every start-up while scanning plugins.
No ``from __future__ import annotations``: Hydra's scan executes the module before it is in
``sys.modules``, where ``dataclass`` cannot resolve string annotations.
"""
from collections.abc import Sequence
from dataclasses import dataclass

from hydra.core.config_store import ConfigStore
from hydra.core.utils import JobReturn
from hydra.plugins.launcher import Launcher
from hydra.types import HydraContext, TaskFunction
from omegaconf import DictConfig


@dataclass
class DaskLauncherConf:
    """``hydra.launcher`` settings of the Dask launcher.

    Attributes
    ----------
    scheduler
        Address of a running Dask scheduler (``tcp://host:8786``, ``tls://`` with Dask's TLS
        config); defaults to the environment variable ``DASK_SCHEDULER_ADDRESS``.  Checked
        before use.  ``null`` starts a local cluster for the sweep, every server of which
        listens on 127.0.0.1 (``$VBI_DASK_HOST`` names another interface; docs/cluster.md).
    n_workers, threads_per_worker
        Size of that local cluster (worker processes, at most 4 per core; threads per process).
    timeout
        Connect timeout for ``scheduler`` (a Dask duration such as ``"10s"``), held whatever
        server listens at the address.
    """

    _target_: str = "hydra_plugins.vbi_dask_launcher.dask_launcher.DaskLauncher"
    scheduler: str | None = "${oc.env:DASK_SCHEDULER_ADDRESS,null}"
    n_workers: int = 2
    threads_per_worker: int = 1
    timeout: str = "10s"


ConfigStore.instance().store(group="hydra/launcher", name="dask", node=DaskLauncherConf,
                             provider="vbi_dask_launcher")


class DaskLauncher(Launcher):
    """Run each multirun job as one Dask task, on a given scheduler or a local cluster."""

    def __init__(self, scheduler: str | None = None, n_workers: int = 2,
                 threads_per_worker: int = 1, timeout: str = "10s") -> None:
        self.scheduler = scheduler or None   # an empty DASK_SCHEDULER_ADDRESS means "none"
        self.n_workers = int(n_workers)
        self.threads_per_worker = int(threads_per_worker)
        self.timeout = str(timeout)
        self.config: DictConfig | None = None
        self.task_function: TaskFunction | None = None
        self.hydra_context: HydraContext | None = None

    def setup(self, *, hydra_context: HydraContext, task_function: TaskFunction,
              config: DictConfig) -> None:
        """Keep what :meth:`launch` needs (called once by Hydra before the sweep)."""
        self.config = config
        self.hydra_context = hydra_context
        self.task_function = task_function

    def launch(self, job_overrides: Sequence[Sequence[str]],
               initial_job_idx: int) -> Sequence[JobReturn]:
        """Run one batch of jobs on Dask.

        Parameters
        ----------
        job_overrides
            One list of override strings per job.
        initial_job_idx
            Job number of the first job of this batch (sweepers may launch several batches).

        Returns
        -------
        One ``JobReturn`` per job, in the order of ``job_overrides``; failed jobs have status
        ``FAILED`` and re-raise their exception when Hydra reads ``return_value``.
        """
        from . import _core  # imports distributed: only when the launcher is actually used

        return _core.launch(self, job_overrides, initial_job_idx)
