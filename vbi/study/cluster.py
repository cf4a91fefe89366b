"""The Dask cluster of a study: an existing scheduler the user names, the cluster of the current
worker (a study launched by Hydra's dask launcher), or a LocalCluster on this machine."""
from __future__ import annotations

import logging
from contextlib import contextmanager
from typing import Iterator

from ..validate import ConfigError
from .spec import StudySpec

log = logging.getLogger("vbi.study")


@contextmanager
def dask_client(spec: StudySpec) -> Iterator:
    """The Dask client of a study: an existing cluster if one is named (``study.scheduler`` or
    ``$DASK_SCHEDULER_ADDRESS``), the cluster of the current worker when the study itself runs
    in a Dask task (Hydra's dask launcher), else a LocalCluster of ``study.workers`` processes."""
    from distributed import Client, LocalCluster, get_client, get_worker, secede

    logging.getLogger("distributed").setLevel(logging.WARNING)   # the study reports its own progress

    try:
        get_worker()
        inside = True
    except ValueError:
        inside = False
    if inside:
        # leave the worker's thread pool for good: the study's own batches need the slot, and
        # rejoining at the end could wait forever behind a queued job holding it
        secede()
        client = get_client()
        log.info("running on the Dask cluster of the launching worker (%s)", client.scheduler.address)
        yield client
        return
    if spec.scheduler:
        try:
            client = Client(spec.scheduler, timeout=f"{spec.connect_timeout}s")
        except (OSError, TimeoutError) as exc:
            raise ConfigError(f"study.scheduler = {spec.scheduler!r}: cannot connect to the Dask scheduler "
                              f"within {spec.connect_timeout:g} s ({type(exc).__name__}: {exc}). "
                              "Start it, fix the address, or unset it to use local workers") from None
        n = len(client.scheduler_info().get("workers", {}))
        log.info("connected to Dask scheduler %s (%d workers)", spec.scheduler, n)
        try:
            yield client
        finally:
            client.close()
        return
    cluster = LocalCluster(n_workers=spec.workers, threads_per_worker=1, processes=True,
                           dashboard_address=":0", silence_logs=logging.WARNING)
    client = Client(cluster)
    log.info("started a LocalCluster of %d worker processes (dashboard %s)", spec.workers, client.dashboard_link)
    try:
        yield client
    finally:
        client.close()
        cluster.close()
