"""A sweep on a dask.distributed cluster: the points split into batches (one plan
of ≈ 1–10 ms is too small to schedule alone), each batch planned by
``cotopp.sweep(points=…)`` on a worker's cores, the rows gathered in order.

    from dask.distributed import Client
    import cotopp.dask
    client = Client("tcp://scheduler:8786")          # or Client() for a local cluster
    rows = cotopp.dask.sweep(client, "study.rhai", {"mass": "0.5:3:0.1", "base_y": "0.9:1.1:0.01"})

The workers need cotopp installed and the script (and whatever it imports) at the
same path. A batch whose worker dies is retried by dask (``retries``); a batch that
still fails gives rows that say so, and the sweep goes on.
"""

from __future__ import annotations

from typing import Any

import cotopp


def _batch(script: str, points: list[dict[str, Any]], options: dict[str, Any]) -> list[dict[str, Any]]:
    # One thread per worker process's plan: dask gives each worker its own cores.
    return cotopp.sweep(script, points=points, threads=options.pop("threads", 1), **options)


def sweep(
    client: Any,
    script: str,
    axes: dict[str, Any],
    batch: int = 200,
    retries: int = 2,
    cap: int | None = None,
    **options: Any,
) -> list[dict[str, Any]]:
    """Plans ``script`` at every combination of ``axes`` (as ``cotopp.sweep``) on the
    cluster of ``client`` in batches of ``batch`` points; the rows in the points'
    order, the same as ``cotopp.sweep(script, axes)`` gives but for ``plan_time``.
    ``options`` are ``cotopp.sweep``'s (grid, solver, load_sharing, scales, friction,
    threads per batch)."""
    if batch < 1:
        raise ValueError(f"batch must be at least 1, got {batch}")
    kw = {} if cap is None else {"cap": cap}
    points = cotopp.sweep_points(axes, **kw)
    chunks = [points[k : k + batch] for k in range(0, len(points), batch)]
    futures = [client.submit(_batch, str(script), c, dict(options), retries=retries, pure=False) for c in chunks]
    rows: list[dict[str, Any]] = []
    for chunk, fut in zip(chunks, futures):
        try:
            rows.extend(fut.result())
        except Exception as e:  # a worker that died, or could not run the batch
            why = f"batch failed on the cluster: {type(e).__name__}: {e}"
            for p in chunk:
                rows.append({**p, "T": None, "error": why, "saturated": [], "peak_grasp_force": None,
                             "plan_time": None, "note": None})
    return rows
