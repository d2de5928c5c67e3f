"""Running per-item tasks in-process, in worker processes or as Ray tasks (same results)."""

from __future__ import annotations

import os
import sys
from dataclasses import dataclass, field
from typing import Any, Callable, Sequence

from ..errors import InputError


@dataclass
class RunReport:
    done: list[str] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)
    failed: dict[str, str] = field(default_factory=dict)
    results: list[dict] = field(default_factory=list)


def _describe(exc: BaseException) -> str:
    if isinstance(exc, InputError):
        return str(exc)
    return f"{type(exc).__name__}: {exc}"


#: Worker-process batches per worker (``run_tasks(..., renderer_factory=...)``): each batch
#: makes one renderer, so a few batches per worker keep the load balanced without making
#: a renderer per task.
BATCHES_PER_WORKER = 4


def run_batch(fn: Callable, tasks: Sequence[Any], renderer_factory: Callable
              ) -> list[tuple[Any, str | None]]:
    """``fn(task, renderer)`` for each task with ONE renderer (``renderer_factory(task)``,
    made for the first task), in a worker process: ``[(result, None) or (None, why)]``.

    A renderer per task would rebuild Mitsuba's scene template and retrace its kernels
    for every scene (benchmarks/bench_generate.py measures the cost)."""
    renderer, out = None, []
    for task in tasks:
        try:
            if renderer is None:
                renderer = renderer_factory(task)
            out.append((fn(task, renderer), None))
        except Exception as exc:  # a bad item is reported, the others go on
            out.append((None, _describe(exc)))
    return out


def batches(n: int, workers: int) -> list[range]:
    """Contiguous index ranges of ``n`` tasks for ``workers`` processes.

    >>> [list(r) for r in batches(5, 2)]
    [[0], [1], [2], [3], [4]]
    >>> [len(r) for r in batches(200, 2)]
    [25, 25, 25, 25, 25, 25, 25, 25]
    """
    size = max(1, -(-n // (workers * BATCHES_PER_WORKER)))
    return [range(i, min(i + size, n)) for i in range(0, n, size)]


def run_tasks(fn: Callable, tasks: Sequence[Any], keys: Sequence[str], *, workers: int = 1,
              ray_address: str | None = None, renderer=None, progress: bool = True,
              desc: str = "items", renderer_factory: Callable | None = None) -> RunReport:
    """Run ``fn(task)`` for every task: in-process, in worker processes, or on Ray.

    Failures are reported per key and the others go on, except a full disk: the first
    "no space left on device" stops the run with a
    :class:`~rawsight_format.diskspace.DiskFullError` (every later item would fail too).
    ``renderer_factory`` (worker processes only): ``fn(task, renderer)`` runs in batches
    (:func:`batches`) that share one renderer made by ``renderer_factory(task)`` (a
    picklable top-level function).
    """
    from rawsight_format.diskspace import DiskFullError, is_disk_full
    from rawsight_format.progress import progress_bar, write_line

    report = RunReport()
    bar = progress_bar(total=len(tasks), desc=desc, unit="item", disable=not progress)

    def done(key, result=None, exc=None):
        if exc is not None:
            report.failed[key] = _describe(exc)
            if is_disk_full(exc):
                raise DiskFullError(f"the disk is full: item {key} could not be written "
                                    f"({report.failed[key]})") from None
            write_line(f"failed: {key}: {report.failed[key]}", sys.stderr)
        else:
            report.done.append(key)
            report.results.append(result)
        bar.update()

    try:
        if ray_address is not None:
            _run_ray(fn, tasks, keys, ray_address, workers, done)
        elif workers <= 1:
            for key, task in zip(keys, tasks):
                try:
                    res = fn(task, renderer) if renderer is not None else fn(task)
                except KeyboardInterrupt:
                    raise
                except Exception as exc:  # a bad item is reported, the others go on
                    done(key, exc=exc)
                else:
                    done(key, res)
        else:
            import multiprocessing
            from concurrent.futures import ProcessPoolExecutor, as_completed

            ctx = multiprocessing.get_context("spawn")
            pool = ProcessPoolExecutor(max_workers=workers, mp_context=ctx)
            try:
                if renderer_factory is not None:
                    _run_batches(pool, fn, tasks, keys, workers, renderer_factory, done)
                else:
                    futures = {pool.submit(fn, task): key for key, task in zip(keys, tasks)}
                    for fut in as_completed(futures):
                        key = futures[fut]
                        try:
                            res = fut.result()
                        except Exception as exc:
                            done(key, exc=exc)
                        else:
                            done(key, res)
            except BaseException:
                pool.shutdown(wait=False, cancel_futures=True)
                raise
            pool.shutdown(wait=True)
    finally:
        bar.close()
    return report


def _run_batches(pool, fn, tasks, keys, workers: int, renderer_factory, done) -> None:
    from concurrent.futures import as_completed

    futures = {pool.submit(run_batch, fn, [tasks[i] for i in r], renderer_factory): r
               for r in batches(len(tasks), workers)}
    for fut in as_completed(futures):
        r = futures[fut]
        try:
            results = fut.result()
        except Exception as exc:  # the worker process died: every task of the batch failed
            for i in r:
                done(keys[i], exc=exc)
            continue
        for i, (res, why) in zip(r, results):
            if why is None:
                done(keys[i], res)
            else:
                done(keys[i], exc=InputError(why))


def import_ray():
    try:
        import ray
    except ImportError:
        raise InputError("--ray needs Ray, an optional extra: pip install 'rawsight[distributed]' "
                         "(or: pip install ray)") from None
    return ray


def _run_ray(fn, tasks, keys, address: str, workers: int, done) -> None:
    """Tasks on a Ray cluster: ``auto`` joins a local one or starts it, else ``ADDRESS``."""
    ray = import_ray()
    started = False
    if not ray.is_initialized():
        kwargs: dict[str, Any] = {"ignore_reinit_error": True, "include_dashboard": False,
                                  "log_to_driver": False, "configure_logging": False}
        if address == "auto":
            kwargs["num_cpus"] = max(1, workers if workers > 1 else (os.cpu_count() or 1))
        else:
            kwargs["address"] = address
        try:
            ray.init(**kwargs)
        except Exception as exc:  # no cluster at ADDRESS, port in use, ...
            raise InputError(f"--ray {address}: cannot start or join a Ray cluster ({exc})") from None
        started = True
    try:
        remote = ray.remote(num_cpus=1, max_retries=0)(fn)
        refs = {remote.remote(task): key for key, task in zip(keys, tasks)}
        pending = list(refs)
        while pending:
            ready, pending = ray.wait(pending, num_returns=1)
            for ref in ready:
                try:
                    done(refs[ref], ray.get(ref))
                except Exception as exc:
                    cause = getattr(exc, "cause", None)
                    done(refs[ref], exc=cause if isinstance(cause, BaseException) else exc)
    finally:
        if started:
            ray.shutdown()


