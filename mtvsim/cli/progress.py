"""Progress bars of the CLI: a mission run (legs, sim time, real-time factor) and a job count.

The bar of a run fills against the legs (leg k of n, and how far along leg k the vehicle is),
not against ``time_limit_s``, so that a completed run ends at 100 %. Every column has a fixed
width so that the whole line fits 80 columns; the bar takes what is left.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

from rich.console import Console
from rich.progress import (
    BarColumn,
    Progress,
    TaskProgressColumn,
    TextColumn,
    TimeElapsedColumn,
)

__all__ = ["count_bar", "run_bar", "run_fraction"]


def run_fraction(leg_index: int, n_legs: int, leg_fraction: float) -> float:
    """Fraction of a mission done, 0–1: legs reached plus the share of the current one."""
    if n_legs <= 0:
        return 1.0
    done = min(leg_index, n_legs) + min(max(leg_fraction, 0.0), 1.0)
    return min(done / n_legs, 1.0)


@contextmanager
def run_bar(name: str, n_legs: int, console: Console) -> Iterator[Callable[..., None]]:
    """A progress bar for one mission run; yields ``update(progress)`` for the runner.

    ``update`` takes a :class:`mtvsim.sim.runner.Progress`; call ``update(None)`` at the end
    of a completed run to fill the bar.

    Example line (80 columns)::

        quickstart   ━━━━━━━━━━━━━━━━━━━━━━━━━  61% leg 2/2 t=  1009 s   35×  0:00:29
    """
    columns = (
        TextColumn("{task.description}", table_column=None),
        BarColumn(bar_width=None),
        TaskProgressColumn(),
        TextColumn("leg {task.fields[leg]}"),
        TextColumn("t={task.fields[t]:>6.0f} s"),
        TextColumn("{task.fields[rtf]:>5}"),
        TimeElapsedColumn(),
    )
    label = name if len(name) <= 12 else name[:11] + "…"
    with Progress(*columns, console=console, transient=False, expand=False) as bar:
        task = bar.add_task(f"{label:<12}", total=1.0, leg=f"1/{n_legs}", t=0.0, rtf="-")

        def update(p: Any) -> None:
            if p is None:
                bar.update(task, completed=1.0, leg=f"{n_legs}/{n_legs}")
                return
            bar.update(
                task,
                completed=run_fraction(p.leg_index, p.n_legs, p.leg_fraction),
                leg=f"{min(p.leg_index + 1, p.n_legs)}/{p.n_legs}",
                t=p.sim_time_s,
                rtf=f"{p.realtime_factor:.0f}×",
            )

        yield update


@contextmanager
def count_bar(label: str, total: int, console: Console) -> Iterator[Callable[[int], None]]:
    """A bar that counts ``total`` steps (animation frames, campaign runs); yields
    ``advance(k)`` that sets the number done."""
    columns = (
        TextColumn("{task.description}"),
        BarColumn(bar_width=40),
        TextColumn("{task.completed:>4.0f}/{task.total:<4.0f}"),
        TimeElapsedColumn(),
    )
    with Progress(*columns, console=console, transient=True) as bar:
        task = bar.add_task(label, total=total)
        yield lambda k: bar.update(task, completed=k)
