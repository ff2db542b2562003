"""Running a campaign: its runs on an engine, the index kept as they finish, ``--resume``."""

from __future__ import annotations

import json
import os
import time
from collections.abc import Callable, Sequence
from concurrent.futures import Future, as_completed
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from mtvsim.core.errors import InputError
from mtvsim.io.log import WriterLock
from mtvsim.sim.campaign.design import Campaign, RunSpec
from mtvsim.sim.campaign.engines import RunTask, WorkerDied, execute_run, open_executor
from mtvsim.sim.campaign.index import (
    INDEX_NAME,
    MANIFEST_NAME,
    campaign_manifest,
    csv_line,
    index_row,
    is_done,
    read_index,
    read_manifest,
    rewrite_index,
)

__all__ = ["CampaignResult", "run_campaign"]


@dataclass
class CampaignResult:
    """What a campaign run did.

    Attributes
    ----------
    rows : list of dict
        Every index row (text values), sorted by run.
    ran : list of int
        Runs executed in this call (``--resume`` skips the others).
    skipped : list of int
        Runs already done before this call.
    interrupted : bool
        True when Ctrl-C stopped the campaign (``--resume`` continues it).
    wall_time_s : float
        Wall-clock time of this call [s].
    engine : str
        Which engine ran the runs.
    """

    rows: list[dict[str, str]]
    ran: list[int]
    skipped: list[int]
    interrupted: bool
    wall_time_s: float
    engine: str


def run_campaign(
    campaign: Campaign,
    out_dir: str | Path,
    *,
    jobs: int | None = None,
    dask: str | None = None,
    resume: bool = False,
    timeout_s: float | None = None,
    run_fn: Callable[..., Any] | None = None,
    on_start: Callable[[int, int], None] | None = None,
    on_result: Callable[[dict[str, str]], None] | None = None,
    only: Sequence[int] | None = None,
) -> CampaignResult:
    """Run a campaign's runs on an engine and keep the index.

    Parameters
    ----------
    campaign : Campaign
        The validated campaign.
    out_dir : path
        Output folder: ``index.csv``, ``campaign.json`` and ``runs/run_NNNN.h5``.
    jobs : int, optional
        Workers; default the CPU count.
    dask : str, optional
        ``"local"`` or a scheduler address to run on Dask (see :func:`open_executor`).
    resume : bool
        Keep the runs already done in ``out_dir`` and run only the others. Without it, a
        folder that already holds results is an error.
    timeout_s : float, optional
        Wall-clock limit per run [s]; default the campaign file's ``timeout_s``.
    run_fn : callable, optional
        Replacement for :func:`mtvsim.sim.runner.run_mission` (tests); must be importable by
        the workers.
    on_start : callable, optional
        ``on_start(n_to_run, n_already_done)`` before the first run is submitted.
    on_result : callable, optional
        Called with each finished run's index row, as it finishes.
    only : sequence of int, optional
        Run only these indices (tests, and re-running selected runs).

    Returns
    -------
    CampaignResult

    Raises
    ------
    InputError
        ``out_dir`` holds another campaign, or results without ``resume``; ``LogBusy``:
        another process is running a campaign in ``out_dir`` (its lock ``.campaign.lock``).

    Notes
    -----
    Each run has its own process, started by ``forkserver`` (``spawn`` where there is none),
    never by a bare ``fork`` of this possibly threaded process; a script that calls this
    function must guard its entry point with ``if __name__ == "__main__":``. A run whose
    process dies is recorded ``failed`` (reason ``worker: ...``, run again by ``--resume``)
    and the others go on; the processes die with the campaign (see :func:`_worker_init`).
    """
    t0 = time.perf_counter()
    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(
            f"-o {out}: cannot create the folder ({exc.strerror}); choose one you can write to"
        ) from None
    lock = WriterLock(
        out,
        f"campaign {campaign.name!r}",
        lock_path=out / ".campaign.lock",
        what="another mtvsim campaign is running in this folder",
    )
    try:
        return _run_campaign_locked(
            campaign, out, t0, jobs, dask, resume, timeout_s, run_fn, on_start, on_result, only
        )
    finally:
        lock.release()


def _prepare_folder(campaign: Campaign, out: Path, resume: bool) -> dict[int, dict[str, str]]:
    """Check that ``out`` holds this campaign (or nothing), write its description, and return
    the rows of the runs already done there (kept with ``resume`` only)."""
    index_path = out / INDEX_NAME
    manifest = campaign_manifest(campaign)
    old_rows = read_index(index_path)
    if (out / MANIFEST_NAME).is_file():
        previous = read_manifest(out)
        if previous.get("fingerprint") != manifest["fingerprint"]:
            raise InputError(
                f"-o {out}: holds the results of a different campaign"
                f" ({previous.get('campaign')!r}, fingerprint {previous.get('fingerprint')});"
                " choose another folder"
            )
        if old_rows and not resume:
            raise InputError(
                f"-o {out}: already holds {len(old_rows)} run results; add --resume to continue"
                " the campaign, or choose another folder"
            )
    (out / "runs").mkdir(parents=True, exist_ok=True)
    tmp = out / (MANIFEST_NAME + ".tmp")
    tmp.write_text(json.dumps(manifest, indent=2) + "\n", encoding="utf-8")
    os.replace(tmp, out / MANIFEST_NAME)
    done = {int(r["run"]): r for r in old_rows if is_done(r)} if resume else {}
    return {i: r for i, r in done.items() if i < campaign.runs}


@dataclass
class _Execution:
    """What one call runs: the runs to do, where, and with what limits."""

    campaign: Campaign
    out: Path
    todo: list[int]
    timeout_s: float | None
    run_fn: Callable[..., Any] | None

    @property
    def width(self) -> int:
        """Digits of a run's number in its log's name (at least 4)."""
        return max(4, len(str(self.campaign.runs - 1)))

    def log_name(self, i: int) -> str:
        """Run ``i``'s log, relative to the campaign folder."""
        return f"runs/run_{i:0{self.width}d}.h5"

    def task(self, spec: RunSpec) -> RunTask:
        """What a worker needs for the run ``spec``."""
        c = self.campaign
        return RunTask(
            index=spec.index,
            seed=spec.seed,
            mission_text=spec.mission_text,
            source=c.run_source(spec.index),
            base_dir=str(c.base_dir),
            log_path=str(self.out / self.log_name(spec.index)),
            timeout_s=self.timeout_s,
            run_fn=self.run_fn,
        )


def _execute(
    ex: _Execution,
    rows: dict[int, dict[str, str]],
    jobs: int | None,
    dask: str | None,
    on_result: Callable[[dict[str, str]], None] | None,
) -> tuple[bool, list[int], str]:
    """Run ``ex.todo`` on an engine; each finished run's row goes into ``rows`` and is
    appended to the index at once. Returns (interrupted, runs done, engine label)."""
    columns = ex.campaign.columns
    specs: dict[int, RunSpec] = {}
    ran: list[int] = []
    interrupted = False
    n_workers = min((os.cpu_count() or 1) if jobs is None else jobs, len(ex.todo))
    index_path = ex.out / INDEX_NAME
    with open_executor(n_workers, dask) as engine, index_path.open("a", encoding="utf-8") as fh:
        futures: dict[Future, int] = {}
        try:
            for i in ex.todo:
                specs[i] = ex.campaign.spec(i)
                futures[engine.executor.submit(execute_run, ex.task(specs[i]))] = i
            for fut in as_completed(futures):
                i = futures[fut]
                result = _result_of(fut, i)
                if result["status"] == "interrupted":
                    continue
                row = index_row(ex.campaign, specs[i], result, ex.log_name(i))
                rows[i] = row
                ran.append(i)
                fh.write(csv_line([row.get(c, "") for c in columns]))
                fh.flush()
                if on_result is not None:
                    on_result(row)
        except KeyboardInterrupt:
            interrupted = True
            for fut in futures:
                fut.cancel()
            engine.abort()
        finally:
            fh.flush()
    return interrupted, ran, engine.label


def _run_campaign_locked(
    campaign, out, t0, jobs, dask, resume, timeout_s, run_fn, on_start, on_result, only
) -> CampaignResult:
    done = _prepare_folder(campaign, out, resume)
    index_path = out / INDEX_NAME
    rows: dict[int, dict[str, str]] = dict(done)
    rewrite_index(index_path, campaign.columns, list(rows.values()))
    wanted = range(campaign.runs) if only is None else sorted(set(only))
    todo = [i for i in wanted if i not in done]
    if on_start is not None:
        on_start(len(todo), len(done))
    timeout_s = campaign.timeout_s if timeout_s is None else timeout_s
    interrupted, ran, engine_label = False, [], ""
    if todo:
        ex = _Execution(campaign, out, todo, timeout_s, run_fn)
        interrupted, ran, engine_label = _execute(ex, rows, jobs, dask, on_result)
    rewrite_index(index_path, campaign.columns, list(rows.values()))
    return CampaignResult(
        rows=sorted(rows.values(), key=lambda r: int(r["run"])),
        ran=sorted(ran),
        skipped=sorted(done),
        interrupted=interrupted,
        wall_time_s=time.perf_counter() - t0,
        engine=engine_label,
    )


def _result_of(fut: Future, index: int) -> dict[str, Any]:
    try:
        return fut.result()
    except (WorkerDied, BrokenProcessPool) as exc:
        return {
            "run": index,
            "status": "failed",
            "summary": None,
            "reason": f"worker: {exc}",
        }
    except Exception as exc:  # the engine failed to run the task (e.g. a lost Dask worker)
        text = " ".join(str(exc).split())
        return {
            "run": index,
            "status": "failed",
            "summary": None,
            "reason": f"worker: {type(exc).__name__}: {text}",
        }
