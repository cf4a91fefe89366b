"""Dask side of the launcher: cluster/client selection and the per-job task.

Sweep configs are composed in the launching process, as the basic launcher does, so that
composition errors stop the sweep before anything is submitted and every job sees the same
cached ``${now:...}`` values.  Workers only restore Hydra's global state and call ``run_job``.
"""
from __future__ import annotations

import copy
import logging
import os
import pickle
import threading
import traceback
import uuid
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import distributed  # noqa: F401  (configures its loggers on import: before _quiet_distributed_logs)
from hydra.core.singleton import Singleton
from hydra.core.utils import (
    JobReturn,
    JobStatus,
    configure_log,
    filter_overrides,
    run_job,
    setup_globals,
)
from hydra.errors import CompactHydraException
from hydra.types import HydraContext, TaskFunction
from omegaconf import DictConfig, OmegaConf, open_dict, read_write

from vbi.allocator import worker_environ
from vbi.validate import ConfigError

if TYPE_CHECKING:
    from distributed import Client

    from .dask_launcher import DaskLauncher

log = logging.getLogger(__name__)

# Hydra keeps its state in process-wide singletons, so two jobs must never run at the same time
# in one worker process (threads_per_worker > 1, or a launcher that itself runs in a worker).
_JOB_LOCK = threading.Lock()


class DaskLauncherError(CompactHydraException, ConfigError):
    """A launcher setting that cannot be used; Hydra prints only the message, and callers that
    handle vbi's configuration errors catch it as one."""


def launch(launcher: DaskLauncher, job_overrides: Sequence[Sequence[str]],
           initial_job_idx: int) -> list[JobReturn]:
    """Compose every job's config, run the jobs on Dask, return their ``JobReturn``s in order."""
    setup_globals()
    assert launcher.config is not None
    assert launcher.hydra_context is not None
    assert launcher.task_function is not None
    config = launcher.config

    configure_log(config.hydra.hydra_logging, config.hydra.verbose)
    sweep_dir = Path(str(config.hydra.sweep.dir))
    sweep_dir.mkdir(parents=True, exist_ok=True)
    log.info(f"Dask launcher: launching {len(job_overrides)} jobs, sweep output dir: {sweep_dir}")

    sweep_configs = []
    for offset, overrides in enumerate(job_overrides):
        idx = initial_job_idx + offset
        log.info(f"\t#{idx} : {' '.join(filter_overrides(overrides))}")
        sweep_config = launcher.hydra_context.config_loader.load_sweep_config(config, list(overrides))
        with read_write(sweep_config.hydra), open_dict(sweep_config.hydra):
            sweep_config.hydra.job.id = idx
            sweep_config.hydra.job.num = idx
            if not sweep_dir.is_absolute():
                # workers resolve relative paths against their own cwd, which for a remote
                # scheduler is not the directory the sweep was started from
                sweep_config.hydra.sweep.dir = str(sweep_dir.absolute())
        sweep_configs.append(sweep_config)

    shared = (launcher.hydra_context, launcher.task_function, Singleton.get_state())
    with _quiet_distributed_logs(), _client(launcher) as client:
        # one copy of the (large) Hydra state per worker instead of one per task
        [shared_future] = client.scatter([shared], hash=False)
        tag = uuid.uuid4().hex[:8]
        futures = [client.submit(execute_job, cfg, shared_future, pure=False,
                                 key=f"hydra-job-{cfg.hydra.job.num}-{tag}")
                   for cfg in sweep_configs]
        runs = client.gather(futures)
        del futures, shared_future   # release them on the cluster before the client goes
    assert all(isinstance(r, JobReturn) for r in runs)
    return [_restore_exit(r) for r in runs]


def execute_job(sweep_config: DictConfig, shared: tuple[HydraContext, TaskFunction, Any]) -> JobReturn:
    """Dask task: run one Hydra job in this worker process and return its ``JobReturn``."""
    hydra_context, task_function, singleton_state = shared
    with _JOB_LOCK:
        previous_state = Singleton.get_state()
        try:
            setup_globals()
            # a copy: the scattered state is one object shared by all tasks of this worker
            Singleton.set_state(copy.deepcopy(singleton_state))
            try:
                ret = run_job(hydra_context=hydra_context, task_function=task_function,
                              config=sweep_config, job_dir_key="hydra.sweep.dir",
                              job_subdir_key="hydra.sweep.subdir")
            except SystemExit as exc:
                # sys.exit() in the task would shut the worker down; report it as a job
                # result instead, so that the launching process exits with the task's status
                ret = _exit_return(sweep_config, exc)
        finally:
            Singleton.set_state(previous_state)
    if ret.status == JobStatus.FAILED:
        _make_transportable(ret)
    return ret


@dataclass
class _Exit:
    """A job's ``sys.exit`` code on its way back.

    Dask's exception pickling (tblib) drops ``SystemExit.code``, so the code travels as data.
    """

    code: Any


def _exit_return(sweep_config: DictConfig, exc: SystemExit) -> JobReturn:
    """``JobReturn`` of a job that called ``sys.exit``: a success for status 0, else a failure."""
    task_cfg = copy.deepcopy(sweep_config)
    with read_write(task_cfg), open_dict(task_cfg):
        del task_cfg["hydra"]
    ret = JobReturn(overrides=OmegaConf.to_container(sweep_config.hydra.overrides.task),
                    cfg=task_cfg, hydra_cfg=OmegaConf.create({"hydra": sweep_config.hydra}),
                    working_dir=os.getcwd())
    if exc.code in (None, 0):
        ret.status = JobStatus.COMPLETED
        ret.return_value = None
    else:
        ret.status = JobStatus.FAILED
        ret.return_value = _Exit(exc.code)
    return ret


def _make_transportable(ret: JobReturn) -> None:
    """Replace a failed job's exception by a plain one if it cannot be pickled."""
    exc = ret._return_value
    if not isinstance(exc, BaseException):
        return
    try:
        pickle.loads(pickle.dumps(exc))   # what Dask does, tracebacks included (tblib)
    except Exception:
        tb = "".join(traceback.format_exception(exc)).rstrip()
        ret.return_value = RuntimeError(f"{type(exc).__name__}: {exc} (the exception could not be "
                                        f"sent back from Dask worker {_worker_address()})\n{tb}")


def _restore_exit(ret: JobReturn) -> JobReturn:
    if ret.status == JobStatus.FAILED and isinstance(ret._return_value, _Exit):
        ret.return_value = SystemExit(ret._return_value.code)
    return ret


def _worker_address() -> str:
    from distributed import get_worker

    try:
        return str(get_worker().address)
    except ValueError:
        return "(none)"


def _current_worker() -> Any:
    from distributed import get_worker

    try:
        return get_worker()
    except ValueError:   # not running inside a Dask task
        return None


@contextmanager
def _quiet_distributed_logs() -> Iterator[None]:
    """Keep Dask's INFO chatter (scheduler/nanny start and stop) out of Hydra's log.

    Hydra's log config gives the root logger an INFO handler, and ``distributed`` logs propagate
    to it.  ``hydra.verbose=distributed`` (DEBUG) is left alone.
    """
    dlog = logging.getLogger("distributed")
    level = dlog.level
    if level != logging.DEBUG:
        dlog.setLevel(logging.WARNING)
    try:
        yield
    finally:
        dlog.setLevel(level)


@contextmanager
def _client(launcher: DaskLauncher) -> Iterator[Client]:
    """The client to submit to; closes only what it created itself."""
    import dask
    from dask.utils import parse_timedelta
    from distributed import Client, LocalCluster, worker_client

    # the address checks, timed connect and loopback defaults of the studies; imported here, not
    # at module level, because the workers import this module to run the jobs and need none of it
    from vbi.study import cluster

    try:
        timeout = parse_timedelta(launcher.timeout, default="s")
    except (ValueError, KeyError, TypeError):
        timeout = None
    if timeout is None or not timeout > 0:
        raise DaskLauncherError(f"hydra.launcher.timeout = {launcher.timeout!r}: not a duration > 0 "
                                f"such as '10s' or '500ms'")
    scheduler = launcher.scheduler
    if scheduler is not None:
        try:
            scheduler = cluster.check_address(scheduler, "hydra.launcher.scheduler")
        except ConfigError as exc:
            raise DaskLauncherError(str(exc)) from None

    worker = _current_worker()
    if worker is not None and scheduler in (None, worker.scheduler.address):
        # a local cluster cannot be started from a (daemonic) worker process, and a new client
        # would block a worker thread while its jobs wait for one
        log.info(f"Dask launcher: running inside Dask worker {worker.address}, submitting to "
                 f"its scheduler {worker.scheduler.address} via worker_client()")
        with worker_client(timeout=timeout) as client:
            yield client
        return

    if scheduler is not None:
        where = f"hydra.launcher.scheduler = {scheduler}{cluster.env_note(scheduler)}"
        try:
            client = cluster.connect(scheduler, timeout, where)
        except ConfigError as exc:
            raise DaskLauncherError(str(exc)) from None
        with client:
            n = len(client.scheduler_info().get("workers", {}))
            log.info(f"Dask launcher: using the Dask scheduler at {scheduler} ({n} workers)")
            if n == 0:
                log.warning("Dask launcher: the scheduler has no workers yet; jobs wait for one")
            yield client
        return

    if launcher.n_workers < 1 or launcher.threads_per_worker < 1:
        raise DaskLauncherError(f"hydra.launcher.n_workers = {launcher.n_workers}, threads_per_worker "
                                f"= {launcher.threads_per_worker}: both must be >= 1")
    try:
        cluster.check_local_workers(launcher.n_workers, "hydra.launcher.n_workers", "hydra.launcher.scheduler")
    except ConfigError as exc:
        raise DaskLauncherError(str(exc)) from None
    if launcher.threads_per_worker > 1:
        log.warning("Dask launcher: threads_per_worker > 1 gives no extra parallelism, Hydra jobs "
                    "in one worker process run one at a time")
    # every server of the local cluster on loopback (or $VBI_DASK_HOST), without a dashboard
    try:
        kwargs = cluster.local_cluster_kwargs(cluster.local_host(), dashboard=False)
    except ConfigError as exc:
        raise DaskLauncherError(str(exc)) from None
    with dask.config.set(worker_environ()), \
            LocalCluster(n_workers=launcher.n_workers, threads_per_worker=launcher.threads_per_worker,
                         processes=True, **kwargs) as local, \
            Client(local) as client:
        log.info(f"Dask launcher: started a local Dask cluster at {local.scheduler_address} "
                 f"({launcher.n_workers} worker processes x {launcher.threads_per_worker} threads)")
        yield client
