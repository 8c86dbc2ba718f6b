"""The Dask client of a study, one place for every tool that fans cases out (``hgrbs sweep``, ``hgrbs dlc``)."""
from __future__ import annotations

import contextlib
import os
import sys
from pathlib import Path


@contextlib.contextmanager
def host_import_path():
    """``sys.path`` without the resources folders of FMUs loaded in this process, while worker processes are
    spawned.  pythonfmu puts each loaded FMU's resources folder first on ``sys.path`` and leaves it there; a
    worker spawned from the process inherits that path and would import the physics from an FMU's packaged
    copy, whose JIT cache is cold there (measured: a sweep test of 4.5 s took 83-138 s after the SSP tests had
    loaded FMUs).  The workers start on the host's own path; the process's path is given back after."""
    saved = list(sys.path)
    sys.path[:] = [p for p in saved if not (Path(p or ".") / "slavemodule.txt").is_file()]
    try:
        yield
    finally:
        sys.path[:] = saved


def local_cluster(n_workers: int | None = None):
    """A LocalCluster of ``n_workers`` processes (default: all cores), one thread each, started on the host's
    import path (:func:`host_import_path`)."""
    from dask.distributed import LocalCluster
    n = n_workers or os.cpu_count() or 1
    with host_import_path():
        return LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=":0")


def open_client(scheduler: str | None = None, n_workers: int | None = None, client=None):
    """The dask client of a study: ``client`` if given, else a client of the cluster at ``scheduler``, else a
    LocalCluster of ``n_workers`` processes (default: all cores), one thread each (the kernels are compiled,
    single threaded; processes avoid the GIL).  Returns ``(client, own_client, own_cluster)``; the caller
    closes the two it owns (None when not its own)."""
    from dask.distributed import Client
    own_cluster = own_client = None
    if client is None:
        if scheduler:
            client = own_client = Client(scheduler)
        else:
            own_cluster = local_cluster(n_workers)
            client = own_client = Client(own_cluster)
    return client, own_client, own_cluster
