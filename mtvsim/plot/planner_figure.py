"""The planner's figure of a run (cf. the paper's Tab. 1), from its log: one fixed size.

Top: states considered by each plan against time, by kind (a periodic re-plan that found
the same path considers none and is drawn at the bottom). Bottom: the table, with each run
of same-path periodic re-plans summarised as one row (count and time range,
:func:`mtvsim.plot.tables.group_plan_rows`); beyond :data:`MAX_TABLE_ROWS` rows the middle
ones are left out and counted.
"""

from __future__ import annotations

from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from mtvsim.plot.run_map import PLAN_STYLES
from mtvsim.plot.tables import group_plan_rows, num, planner_rows

__all__ = ["MAX_TABLE_ROWS", "PLANNER_FIGSIZE", "planner_table_figure"]

PLANNER_FIGSIZE = (9.0, 9.0)
"""Size of the planner figure [in]."""

MAX_TABLE_ROWS = 22
"""Table rows drawn at most (the first and last ones)."""

_MARKERS = {"initial": "s", "replan": "o", "alternate": "D", "final": "^", "periodic": "."}
_MARKERS["tma"] = "v"  # the plan to a TMA leg's point (mtvsim.sim.tma)
_COLORS = {**{k: s["color"] for k, s in PLAN_STYLES.items()}, "final": "#7b3294"}


def _mission_name(attrs: dict) -> str:
    for line in str(attrs.get("mission", "")).splitlines():
        if line.startswith("mission:"):
            return line.split(":", 1)[1].split("#")[0].strip() or "mission"
    return "mission"


def planner_table_figure(log: Any) -> plt.Figure:
    """States considered against time, and the grouped table of plans."""
    rows = planner_rows(log)
    grouped = group_plan_rows(rows)
    fig, (ax, tab) = plt.subplots(
        2, 1, figsize=PLANNER_FIGSIZE, height_ratios=(1.0, 2.2), layout="constrained"
    )
    attrs = log.attrs
    fig.suptitle(
        f"Planner — {_mission_name(attrs)}, {len(rows)} plans "
        f"({sum(r['same_as'] < 0 for r in rows)} new paths) (cf. the paper's Tab. 1)",
        fontsize=11,
    )
    kinds = sorted({r["kind"] for r in rows}, key=list(_MARKERS).index)
    for kind in kinds:
        sel = [r for r in rows if r["kind"] == kind]
        ts = np.array([r["t_s"] for r in sel])
        states = np.array([max(r["states_considered"], 0) for r in sel], dtype=float)
        ax.plot(
            ts,
            np.maximum(states, 0.8),
            ls="none",
            marker=_MARKERS.get(kind, "o"),
            color=_COLORS.get(kind, "k"),
            mec="k" if kind != "periodic" else None,
            mew=0.5,
            ms=7 if kind != "periodic" else 4,
            label=f"{kind} ({len(sel)})",
        )
    ax.set_yscale("log")
    ax.set_ylim(0.6, None)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("states considered")
    ax.grid(alpha=0.3, which="both")
    if kinds:
        ax.legend(fontsize=7, loc="upper right", ncol=len(kinds))
    ax.set_title(
        "states considered per plan (a re-plan that reuses its search: 0, drawn at the bottom)",
        fontsize=8,
        loc="left",
    )

    tab.axis("off")
    shown: list[dict | None] = list(grouped)
    if len(grouped) > MAX_TABLE_ROWS:
        half = MAX_TABLE_ROWS // 2
        shown = [*grouped[:half], None, *grouped[-(MAX_TABLE_ROWS - half - 1) :]]
    cells = []
    for r in shown:
        if r is None:
            cells.append(
                ["…", "", f"{len(grouped) - MAX_TABLE_ROWS + 1} rows more", "", "", "", ""]
            )
            continue
        many = r["count"] > 1
        cells.append(
            [
                f"{r['plan']}–{r['plan_end']}" if many else str(r["plan"]),
                f"{num(r['t_s'], 0)}–{num(r['t_end_s'], 0)}" if many else num(r["t_s"], 0),
                f"periodic, same path ×{r['count']}"
                if many
                else r["kind"].replace(" (same path)", ", same path"),
                str(r["leg"] + 1),
                str(r["states_considered"]),
                num(r["ms"], 2),
                num(r["cost_m"], 0, missing="no path"),
            ]
        )
    if not cells:
        cells = [["-"] * 7]
    table = tab.table(
        cellText=cells,
        colLabels=["#", "t [s]", "kind", "leg", "states considered", "CPU [ms]", "cost [m] (last)"],
        loc="upper center",
        colWidths=[0.1, 0.14, 0.3, 0.06, 0.16, 0.11, 0.11],
    )
    table.auto_set_font_size(False)
    table.set_fontsize(8)
    table.scale(1.0, 1.15)
    return fig
