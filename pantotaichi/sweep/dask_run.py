"""Sweeps on a Dask cluster (docs/distributed.md): chunks as tasks, results back in order.

The client walks the plan's blocks and chunks lazily (as the local runner does) and submits
one task per chunk: the chunk's specs, the line length of its block and the block's prepared
ensemble setup (parameter set, settings, step plan) — all small, picklable values. A worker
builds the chunk's model and simulates it through the same ensemble runner as a local sweep
(:func:`simulate_chunk`); Taichi is initialised once per worker process (``engines.taichi_engine.init_backend`` keeps its state
per process). Results come back to the client, which writes them **in instance order** to
the same sinks (CSV, JSON, MCAP) as a local sweep; at most ``window`` chunks are in flight,
so the client's memory is bounded by the window.

A worker that dies mid-task loses nothing that was finished: finished chunks are already
on the client (and in the files); the scheduler reruns the lost task on another worker
(``allowed-failures``), and its rows are written when it completes, still in order. Ctrl-C
or SIGTERM cancel the tasks in flight; the finished chunks are kept, as locally.
"""
from __future__ import annotations

import collections
import os
import time
from dataclasses import dataclass, field
from typing import Optional

from ..ensemble import built_chunks, chunks, iter_ensemble
from .checks import sweep_line_spans
from .run import SweepOutcome, block_extra, chunk_rows, ensemble_setup, record_chunk, steps_per_instance


CONNECT_TIMEOUT_S = 5.0
"""How long a scheduler may take to answer [s]: an unreachable one is refused in this time."""


def check_scheduler(address: str, timeout: float = 3.0) -> None:
    """One-line ``ValueError`` unless a TCP connection to the scheduler ``address``
    (``tcp://HOST:PORT``, ``tls://HOST:PORT`` or ``HOST:PORT``) opens within ``timeout`` seconds;
    other protocols are left to Dask's own connect (:data:`CONNECT_TIMEOUT_S`)."""
    import socket
    from urllib.parse import urlsplit
    text = str(address).strip()
    parts = urlsplit(text if "://" in text else f"tcp://{text}")
    if parts.scheme not in ("tcp", "tls"):
        return
    try:
        host, port = parts.hostname, parts.port or 8786
    except ValueError:
        raise ValueError(f"--scheduler {address!r} is not an address (tcp://HOST:PORT)") from None
    if not host:
        raise ValueError(f"--scheduler {address!r} is not an address (tcp://HOST:PORT)")
    try:
        socket.create_connection((host, port), timeout=timeout).close()
    except OSError as exc:
        reason = "timed out" if isinstance(exc, socket.timeout) else (exc.strerror or str(exc))
        raise ValueError(f"--scheduler {address}: no Dask scheduler answers at {host}:{port} ({reason}, "
                         f"{timeout:g} s)") from None


def simulate_chunk(setup, specs, n_spans: int):
    """One chunk on a worker, through the ensemble runner with the local sweep's own prepared
    setup: (resolved specs, results)."""
    ((_, model, results),) = iter_ensemble(setup, built_chunks(setup, specs, n_spans))
    return model.specs, results


@dataclass
class DaskExecutor:
    """Runs a sweep's chunks on a Dask cluster: ``scheduler`` (an address such as
    ``tcp://host:8786``) or, when None, a ``distributed.LocalCluster`` of ``n_workers``
    single-threaded worker processes on this machine; or an existing ``client``."""

    scheduler: Optional[str] = None
    n_workers: int = 2
    window: Optional[int] = None        # chunks in flight (default: 2 per worker)
    client: object = None
    _own: list = field(default_factory=list)

    def __enter__(self) -> "DaskExecutor":
        if self.client is None:
            try:
                from distributed import Client, LocalCluster
            except ImportError:
                raise ValueError("the dask executor needs dask and distributed: "
                                 "pip install 'pantotaichi[dask]'") from None
            if self.scheduler:
                check_scheduler(self.scheduler)
                try:
                    self.client = Client(self.scheduler, timeout=f"{CONNECT_TIMEOUT_S:g}s")
                except Exception as exc:     # timeouts, refused connections, a peer that is no scheduler
                    raise ValueError(f"--scheduler {self.scheduler}: no Dask scheduler answers "
                                     f"({type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''})") from None
            else:
                # one task per worker at a time; the worker's Taichi kernels share the cores
                threads = max(1, (os.cpu_count() or 1) // self.n_workers)
                cluster = LocalCluster(n_workers=self.n_workers, threads_per_worker=1, processes=True,
                                       dashboard_address=None, env={"TI_CPU_MAX_NUM_THREADS": str(threads)})
                self._own.append(cluster)
                self.client = Client(cluster)
            self._own.insert(0, self.client)
        return self

    def __exit__(self, *exc) -> bool:
        for obj in self._own:
            obj.close()
        self._own.clear()
        return False

    def n_slots(self) -> int:
        workers = self.client.scheduler_info().get("workers", {})
        return max(1, sum(int(w.get("nthreads", 1)) for w in workers.values()))

    def run(self, plan, sink, progress=None, preview_rows: int = 50, archive=None) -> SweepOutcome:
        """The sweep's chunks as tasks; rows (and archive entries) written in instance order."""
        out = SweepOutcome(plan.n_instances)
        n_steps = steps_per_instance(plan)
        total = plan.n_instances * n_steps
        window = self.window or 2 * self.n_slots()
        pending = collections.deque()
        t0 = time.perf_counter()

        def finish_one():
            block, keys, extra, fut = pending.popleft()
            specs, results = fut.result()
            _write(archive, keys, results, extra)
            record_chunk(out, sink, chunk_rows(block, keys, specs, results, extra), preview_rows)
            if progress:
                progress(out.n_done * n_steps, total)

        try:
            for block in plan.blocks():
                extra = block_extra(plan, block)
                spans = sweep_line_spans(plan, block.params)
                setup = ensemble_setup(plan, block.params, archive is not None)
                for first, specs in chunks(plan.iter_specs(), plan.settings.chunk_size):
                    keys = list(range(block.first + first, block.first + first + len(specs)))
                    fut = self.client.submit(simulate_chunk, setup, specs, spans, pure=False, retries=2)
                    pending.append((block, keys, extra, fut))
                    while len(pending) >= window:
                        finish_one()
            while pending:
                finish_one()
        except KeyboardInterrupt as exc:
            out.interrupted, out.interrupt = True, exc
            self.client.cancel([p[-1] for p in pending])
        out.wall_s = time.perf_counter() - t0
        return out


def _write(archive, keys, results, extra) -> None:
    """Archive a chunk's finished results (histories, snapshots, done marks) by key."""
    for key, r in zip(keys, results):
        r.meta.update(instance=key, key=key)
        if archive is not None:
            archive.write_result(key, r, extra=extra)
