"""Where campaign runs execute: one process per run (from a forkserver), or a Dask cluster;
a run that raises, times out or whose process dies fails alone."""

from __future__ import annotations

import contextlib
import logging
import multiprocessing
import os
import signal
import threading
import time
from collections.abc import Callable, Iterator
from concurrent.futures import Executor, Future
from dataclasses import dataclass
from typing import Any

from mtvsim.core.errors import InputError
from mtvsim.io.mission import parse_mission

__all__ = ["RunTask", "RunTimeout", "WorkerDied", "execute_run", "open_executor"]


class RunTimeout(Exception):
    """A run that exceeded its wall-clock limit."""


@dataclass(frozen=True)
class RunTask:
    """What a worker needs for one run (picklable).

    Attributes
    ----------
    index, seed : int
        Run index and seed.
    mission_text, source, base_dir : str
        The generated mission, its name for messages, the folder for its relative paths.
    log_path : str
        HDF5 log to write.
    timeout_s : float or None
        Wall-clock limit [s].
    run_fn : callable or None
        ``run_fn(mission, log_path, *, seed, progress) -> RunSummary | dict``; None = the real
        :func:`mtvsim.sim.runner.run_mission`. Must be importable by the workers.
    """

    index: int
    seed: int
    mission_text: str
    source: str
    base_dir: str
    log_path: str
    timeout_s: float | None = None
    run_fn: Callable[..., Any] | None = None


def execute_run(task: RunTask) -> dict[str, Any]:
    """Run one campaign run; never raises for a failing run.

    Returns
    -------
    dict
        ``{"run", "status", "reason", "summary"}``: the summary dict (``RunSummary.to_dict()``
        form) or None; ``status`` ``complete``/``failed`` from the run, ``failed`` with a
        reason ``"exception: ..."`` or ``"timeout: ..."`` when the run raised or ran too long,
        ``interrupted`` when it was interrupted (not a result).
    """
    out: dict[str, Any] = {"run": task.index, "summary": None}
    try:
        mission = parse_mission(task.mission_text, source=task.source, base_dir=task.base_dir)
        run_fn = task.run_fn
        if run_fn is None:
            from mtvsim.sim.runner import run_mission as run_fn
        with _deadline(task.timeout_s) as progress:
            result = run_fn(mission, task.log_path, seed=task.seed, progress=progress)
        summary = result.to_dict() if hasattr(result, "to_dict") else dict(result)
        out.update(status=summary.get("status", "failed"), reason=summary.get("reason"))
        out["summary"] = summary
    except RunTimeout as exc:
        out.update(status="failed", reason=f"timeout: {exc}")
    except KeyboardInterrupt:
        out.update(status="interrupted", reason="interrupted")
    except Exception as exc:
        text = " ".join(str(exc).split())
        out.update(status="failed", reason=f"exception: {type(exc).__name__}: {text}")
    return out


@contextlib.contextmanager
def _deadline(timeout_s: float | None) -> Iterator[Callable[[Any], None] | None]:
    """A progress callback that raises :class:`RunTimeout` past the limit.

    In a process's main thread (the process pool) a SIGALRM timer backs it up, so that a run
    stuck between progress reports is stopped too; Dask runs tasks in threads, where only the
    callback works.
    """
    if timeout_s is None:
        yield None
        return
    t_end = time.monotonic() + timeout_s
    message = f"the run took longer than {timeout_s:g} s of wall-clock time (--timeout-s)"

    def check(_progress: Any) -> None:
        if time.monotonic() > t_end:
            raise RunTimeout(message)

    use_alarm = hasattr(signal, "SIGALRM") and threading.current_thread() is threading.main_thread()
    previous = None
    if use_alarm:

        def on_alarm(_signum: int, _frame: Any) -> None:
            raise RunTimeout(message)

        previous = signal.signal(signal.SIGALRM, on_alarm)
        signal.setitimer(signal.ITIMER_REAL, timeout_s)
    try:
        yield check
    finally:
        if use_alarm:
            signal.setitimer(signal.ITIMER_REAL, 0.0)
            signal.signal(signal.SIGALRM, previous)


def _worker_init(parent_pid: int | None = None) -> None:
    """A run's process leaves Ctrl-C to the parent, and dies with it.

    The parent (the campaign) may be killed with SIGKILL, which it cannot pass on: the process
    asks Linux for SIGKILL when its own parent ends (``PR_SET_PDEATHSIG``; its parent is the
    forkserver, which ends with the campaign), and a watchdog thread checks twice a second
    that the campaign is still there, for the systems without ``prctl``.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    with contextlib.suppress(Exception):
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG = 1
    if parent_pid is None:
        return
    ppid = os.getppid()

    def watch() -> None:
        while True:
            time.sleep(0.5)
            try:
                os.kill(parent_pid, 0)
                alive = os.getppid() == ppid
            except OSError:
                alive = False
            if not alive:
                os.kill(os.getpid(), signal.SIGKILL)

    threading.Thread(target=watch, name="die-with-the-campaign", daemon=True).start()


class WorkerDied(RuntimeError):
    """A run's process ended without a result (killed, crashed, out of memory)."""


def _child(conn, fn: Callable[..., Any], args: tuple, parent_pid: int) -> None:
    _worker_init(parent_pid)
    try:
        result: Any = ("ok", fn(*args))
    except BaseException as exc:  # sent to the parent, which re-raises it in the Future
        result = ("error", exc)
    try:
        conn.send(result)
    except Exception as exc:  # an unpicklable result or exception
        conn.send(("error", RuntimeError(f"{type(exc).__name__}: {exc}")))
    conn.close()


class _RunProcesses(Executor):
    """At most ``jobs`` runs at a time, each in its own process (forked from a forkserver that
    has imported the runner, so a run starts in milliseconds).

    A process that dies fails only its own run (:class:`WorkerDied`, with the signal or exit
    code); the next run gets a fresh process, so there is no pool to break or rebuild.
    """

    def __init__(self, jobs: int, ctx: Any) -> None:
        self._jobs = jobs
        self._ctx = ctx
        self._queue: list[tuple[Future, Callable[..., Any], tuple]] = []
        self._running: dict[Any, tuple[Any, Any, Future]] = {}  # conn -> (proc, conn, future)
        self._cv = threading.Condition()
        self._shutdown = False
        self._wake_r, self._wake_w = multiprocessing.Pipe(duplex=False)
        self._thread = threading.Thread(target=self._loop, name="campaign-runs", daemon=True)
        self._thread.start()

    def submit(self, fn, /, *args, **kwargs) -> Future:
        if kwargs:
            raise TypeError("keyword arguments are not supported")
        fut: Future = Future()
        with self._cv:
            if self._shutdown:
                raise RuntimeError("cannot submit after shutdown")
            self._queue.append((fut, fn, args))
        self._wake()
        return fut

    def _wake(self) -> None:
        with contextlib.suppress(OSError):
            self._wake_w.send_bytes(b"x")

    def _start_some(self) -> None:
        with self._cv:
            while self._queue and len(self._running) < self._jobs:
                fut, fn, args = self._queue.pop(0)
                if not fut.set_running_or_notify_cancel():
                    continue
                r, w = self._ctx.Pipe(duplex=False)
                proc = self._ctx.Process(
                    target=_child, args=(w, fn, args, os.getpid()), daemon=False
                )
                try:
                    proc.start()
                except Exception as exc:
                    fut.set_exception(exc)
                    continue
                finally:
                    w.close()
                self._running[r] = (proc, r, fut)

    def _loop(self) -> None:
        from multiprocessing.connection import wait

        while True:
            self._start_some()
            with self._cv:
                if self._shutdown and not self._running and not self._queue:
                    return
                conns = list(self._running)
                sentinels = {proc.sentinel: r for r, (proc, _, _) in self._running.items()}
            ready = wait([self._wake_r, *conns, *sentinels], timeout=1.0)
            for obj in ready:
                if obj is self._wake_r:
                    with contextlib.suppress(EOFError, OSError):
                        while self._wake_r.poll():
                            self._wake_r.recv_bytes()
                    continue
                r = obj if obj in self._running else sentinels.get(obj)
                if r is None or r not in self._running:
                    continue
                proc, conn, fut = self._running[r]
                try:
                    kind, value = conn.recv()
                except (EOFError, OSError):
                    proc.join(5)
                    kind, value = "died", proc.exitcode
                proc.join(5)
                with self._cv:
                    self._running.pop(r, None)
                conn.close()
                if kind == "ok":
                    fut.set_result(value)
                elif kind == "error":
                    fut.set_exception(value)
                else:
                    how = (
                        f"killed by signal {-value}"
                        if value is not None and value < 0
                        else f"exit code {value}"
                    )
                    fut.set_exception(WorkerDied(f"the run's process died ({how})"))

    def terminate(self) -> None:
        """Kill every running run's process and cancel the queued ones."""
        with self._cv:
            for fut, _, _ in self._queue:
                fut.cancel()
            self._queue.clear()
            procs = [proc for proc, _, _ in self._running.values()]
        for proc in procs:
            with contextlib.suppress(Exception):
                proc.kill()
        self._wake()

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        with self._cv:
            self._shutdown = True
            if cancel_futures:
                for fut, _, _ in self._queue:
                    fut.cancel()
                self._queue.clear()
        self._wake()
        if wait:
            self._thread.join()


class _Engine:
    """An executor plus a way to stop its running tasks at once."""

    def __init__(self, executor: Executor, abort: Callable[[], None], label: str) -> None:
        self.executor = executor
        self.abort = abort
        self.label = label


@contextlib.contextmanager
def open_executor(jobs: int | None = None, dask: str | None = None) -> Iterator[_Engine]:
    """An execution engine for campaign runs.

    Parameters
    ----------
    jobs : int, optional
        Worker processes; default the CPU count. With ``dask="local"``, the local cluster's
        number of workers.
    dask : str, optional
        None for the standard library's process pool; ``"local"`` for a ``LocalCluster``
        (processes, one thread each, no dashboard); otherwise the scheduler address
        (``tcp://host:port``).

    Raises
    ------
    InputError
        Bad ``jobs``; Dask not installed; the scheduler cannot be reached.
    """
    jobs = (os.cpu_count() or 1) if jobs is None else int(jobs)
    if jobs < 1:
        raise InputError(f"--jobs: {jobs} is not a positive number of workers; use 1 or more")
    if dask is None:
        methods = multiprocessing.get_all_start_methods()
        ctx = multiprocessing.get_context("forkserver" if "forkserver" in methods else "spawn")
        if "forkserver" in methods:
            # Imported once in the forkserver, so that each run's process starts warm.
            ctx.set_forkserver_preload(["mtvsim.sim.runner"])
        pool = _RunProcesses(jobs, ctx)
        try:
            yield _Engine(pool, pool.terminate, f"one process per run, {jobs} at a time")
        finally:
            pool.shutdown(wait=True, cancel_futures=True)
        return
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise InputError(
            "--dask: Dask distributed is not installed; pip install 'mtvsim[dask]'"
        ) from None
    cluster = None
    if dask == "local":
        cluster = LocalCluster(
            n_workers=jobs,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            silence_logs=logging.ERROR,
        )
        client = Client(cluster)
        label = f"Dask LocalCluster, {jobs} workers"
    else:
        try:
            client = Client(dask, timeout="10s")
        except (OSError, TimeoutError, ValueError) as exc:
            raise InputError(
                f"--dask: cannot reach the scheduler at {dask!r} ({exc}); give"
                " tcp://host:port of a running dask scheduler, or 'local'"
            ) from None
        label = f"Dask cluster at {dask}"
    executor = client.get_executor(pure=False)

    def abort_dask() -> None:
        executor.shutdown(wait=False)

    try:
        yield _Engine(executor, abort_dask, label)
    finally:
        with contextlib.suppress(Exception):
            executor.shutdown(wait=False)
        client.close()
        if cluster is not None:
            cluster.close()
