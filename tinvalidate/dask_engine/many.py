"""Many meshes on a Dask cluster: each mesh is read and validated by one task on a worker,
with the in-memory engine, so each report is the one ``--engine`` would have given without
Dask (timings aside); the caller renders the per-mesh and multi-file outputs as before."""

from __future__ import annotations

import time
from collections.abc import Iterator
from typing import Any

from ..errors import InputError

#: What a task returns: ("ok", report, mesh or None) or ("error", message, path, line) — an
#: InputError crosses the wire as its fields, so the one-line message is rebuilt exactly.
TaskResult = tuple[Any, ...]


def validate_one(spec: str, read_options: dict[str, Any], validate_kwargs: dict[str, Any],
                 keep_mesh: bool) -> TaskResult:
    """Read and validate one mesh on a worker (the function each task runs)."""
    from ..engine import validate
    from ..io import read_mesh

    try:
        t_read = time.perf_counter()
        mesh = read_mesh(spec, read_options.get("format_in"),
                         **({"split_quads": True} if read_options.get("split_quads") else {}))
        report = validate(mesh, read_seconds=time.perf_counter() - t_read, **validate_kwargs)
    except InputError as exc:
        return ("error", exc.message, exc.path, exc.line)
    return ("ok", report, mesh if keep_mesh else None)


def validate_specs(client: Any, specs: list[str], read_options: dict[str, Any],
                   validate_kwargs: dict[str, Any], keep_mesh: bool,
                   scratch: str | None = None) -> Iterator[tuple[str, Any]]:
    """Submit every mesh at once and yield ``(spec, (report, mesh))`` in the order given as
    each finishes in turn; a mesh that cannot be read yields ``(spec, InputError)``.
    ``scratch``: the directory a store's faces are shuffled through (``validate_store``)."""
    from .api import is_store

    futures = [None if is_store(spec) else
               client.submit(validate_one, spec, read_options, validate_kwargs, keep_mesh,
                             pure=False) for spec in specs]
    for spec, fut in zip(specs, futures, strict=True):
        if fut is None:  # a store: its partitions are the tasks, in its turn
            yield spec, _store_result(client, spec, {**validate_kwargs, "scratch": scratch},
                                      keep_mesh)
            continue
        out = fut.result()
        fut.release()
        if out[0] == "error":
            yield spec, InputError(out[1], out[2], out[3])
        else:
            yield spec, (out[1], out[2])


def _store_result(client: Any, spec: str, validate_kwargs: dict[str, Any],
                  keep_mesh: bool) -> Any:
    from .partitioned import load_trimesh, validate_store

    try:
        report = validate_store(client, spec, **validate_kwargs)
        return report, (load_trimesh(spec) if keep_mesh else None)
    except InputError as exc:
        return exc
