"""Fleet analysis: many bags, one task each, on one process or a Dask cluster.

``inputs`` (what the BAG arguments name: bags, directories of bags, globs, ``@list`` files),
``task`` (one bag analysed: the unit both the serial path and a Dask worker run), ``cluster``
(the tasks on a ``LocalCluster`` or an existing scheduler), ``table`` (one row per bag, as
Parquet) and ``report`` (the fleet section of report.md and its figures). Dask is imported only
by ``cluster``: the serial path works without it.
"""
