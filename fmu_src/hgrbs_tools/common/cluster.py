"""The Dask client of a study, one place for every tool that fans cases out (``hgrbs sweep``, ``hgrbs dlc``)."""
from __future__ import annotations

import os


def open_client(scheduler: str | None = None, n_workers: int | None = None, client=None):
    """The dask client of a study: ``client`` if given, else a client of the cluster at ``scheduler``, else a
    LocalCluster of ``n_workers`` processes (default: all cores), one thread each (the kernels are compiled,
    single threaded; processes avoid the GIL).  Returns ``(client, own_client, own_cluster)``; the caller
    closes the two it owns (None when not its own)."""
    from dask.distributed import Client, LocalCluster
    own_cluster = own_client = None
    if client is None:
        if scheduler:
            client = own_client = Client(scheduler)
        else:
            n = n_workers or os.cpu_count() or 1
            own_cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=":0")
            client = own_client = Client(own_cluster)
    return client, own_client, own_cluster
