"""Figures, tables and the animation of real runs of every bundled mission (issue 19).

Each mission is flown once per session (``flown``); the figures are drawn from its log and
checked by what is in their artist tree (detections, the no-go contour, legend labels that
match what is drawn), by their pixel size (fixed, whatever the run), and ``info`` and the GIF
by their size.
"""

from __future__ import annotations

import itertools
import re
from pathlib import Path

import matplotlib
import numpy as np
import pytest
from click.testing import CliRunner
from hypothesis import given
from hypothesis import strategies as st
from PIL import Image

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from mtvsim.cli.main import cli
from mtvsim.io.log import open_log
from mtvsim.io.mission import load_mission
from mtvsim.plot.mission_figures import (
    FIGURE_DPI,
    MAP_FIGSIZE,
    map_figure,
    planner_table_figure,
    timeseries_figure,
)
from mtvsim.plot.planner_figure import MAX_TABLE_ROWS, PLANNER_FIGSIZE
from mtvsim.plot.run_timeseries import TIMESERIES_FIGSIZE
from mtvsim.plot.tables import group_plan_rows, num, planner_rows
from mtvsim.sim.runner import run_mission

MISSIONS = sorted((Path(__file__).resolve().parents[1] / "missions").glob("*.yaml"))
_LOGS: dict[str, Path] = {}


@pytest.fixture(scope="session")
def fly(tmp_path_factory):
    """Fly a bundled mission once per session; return its log path."""

    def _fly(stem: str) -> Path:
        if stem not in _LOGS:
            path = tmp_path_factory.mktemp("runs") / f"{stem}.h5"
            mission = load_mission(next(p for p in MISSIONS if p.stem == stem))
            run_mission(mission, path)
            _LOGS[stem] = path
        return _LOGS[stem]

    return _fly


def _png_size(fig, tmp_path: Path, name: str) -> tuple[int, int]:
    path = tmp_path / f"{name}.png"
    fig.savefig(path, dpi=FIGURE_DPI)
    plt.close(fig)
    with Image.open(path) as im:
        return im.size


def _px(figsize) -> tuple[int, int]:
    return round(figsize[0] * FIGURE_DPI), round(figsize[1] * FIGURE_DPI)


def _gids(fig) -> dict[str, int]:
    out: dict[str, int] = {}
    for a in fig.findobj():
        gid = a.get_gid()
        if gid:
            out[gid] = out.get(gid, 0) + 1
    return out


@pytest.mark.slow
@pytest.mark.parametrize("stem", [p.stem for p in MISSIONS])
def test_map_figure_of_each_mission(stem, fly, tmp_path):
    with open_log(fly(stem)) as log:
        fig = map_figure(log)
        gids = _gids(fig)
        main = fig.axes[0]
        legend = fig.findobj(matplotlib.legend.Legend)
        labels = [t.get_text() for leg in legend for t in leg.get_texts()]
        n_arrivals = len(log.array("mission/arrivals/t"))
        has_contacts = log.has("contacts/track/t")
        has_detections = log.has("sonar/detections/t") and len(log.array("sonar/detections/t"))
        min_depth = float(log.array("environment/min_depth_m"))
    # The layers that must be there, found by their gid in the artist tree.
    assert gids.get("track", 0) >= 1 and gids.get("no-go", 0) >= 1
    if has_detections:
        assert gids.get("detections", 0) >= 1
    # One close-up per arrival (and encounter), each marked on the main map.
    assert gids.get("inset", 0) >= min(n_arrivals, 6)
    # The legend names what is drawn, and only that.
    assert "track (colour = time)" in labels
    assert f"planner's no-go depth ({min_depth:g} m)" in labels
    assert ("sonar detections (colour = time)" in labels) == bool(has_detections)
    assert ("contact track" in labels) == has_contacts
    assert not any("replan plan" in lab for lab in labels)
    assert len(labels) == len(set(labels))
    drawn_plan_kinds = {g.split(":", 1)[1] for g in gids if g.startswith("plan:")}
    assert drawn_plan_kinds  # at least the initial plan
    assert main.get_title().startswith(load_mission(MISSIONS[0]).name) or main.get_title()
    assert _png_size(fig, tmp_path, "map") == _px(MAP_FIGSIZE)


@pytest.mark.slow
@pytest.mark.parametrize("stem", [p.stem for p in MISSIONS])
def test_timeseries_and_planner_figures_of_each_mission(stem, fly, tmp_path):
    with open_log(fly(stem)) as log:
        fig = timeseries_figure(log)
        attrs = log.attrs
        title = fig.get_suptitle()
        (heading,) = [a for a in fig.findobj() if a.get_gid() == "heading"]
        pfig = planner_table_figure(log)
        rows = planner_rows(log)
    # Title: mission, status and seed.
    assert attrs["status"] in title and f"seed {attrs['seed']}" in title
    # Unwrapped heading: no jump of half a turn between samples (no line at 0/360).
    y = np.asarray(heading.get_ydata())
    assert np.max(np.abs(np.diff(y))) < 180.0
    axes = fig.axes
    speed_labels = [t.get_text() for t in axes[2].get_legend().get_texts()]
    assert {"through water", "command", "over ground"} <= set(speed_labels)
    fins = [t.get_text() for t in axes[4].get_legend().get_texts()]
    styles = {
        (line.get_color(), str(line.get_linestyle()))
        for line in axes[4].get_lines()
        if line.get_label() in fins
    }
    assert fins == ["top", "stbd", "btm", "port"] and len(styles) == 4
    assert _png_size(fig, tmp_path, "ts") == _px(TIMESERIES_FIGSIZE)
    # Planner: fixed size whatever the number of plans, and a bounded table.
    table = next(iter(pfig.findobj(matplotlib.table.Table)))
    n_rows = max(r for r, _ in table.get_celld()) if table.get_celld() else 0
    assert n_rows <= MAX_TABLE_ROWS + 1
    assert len(rows) > n_rows or len(rows) <= MAX_TABLE_ROWS
    assert _png_size(pfig, tmp_path, "planner") == _px(PLANNER_FIGSIZE)


@pytest.mark.slow
def test_info_of_quickstart_fits_a_screen_and_has_units(fly):
    log = fly("quickstart")
    out = CliRunner().invoke(cli, ["info", str(log)])
    assert out.exit_code == 0, out.output
    lines = out.output.splitlines()
    assert len(lines) <= 60
    header = next(line for line in lines if "reached" in line)
    assert "arrival [s]" in header and "[deg]" in header
    assert not re.search(r"(?<![\d.])-0\.0*(?!\d*[1-9])\b", out.output)
    full = CliRunner().invoke(cli, ["info", "--all", str(log)])
    assert len(full.output.splitlines()) > len(lines)
    doc = CliRunner().invoke(cli, ["info", "--json", str(log)])
    assert '"reason": null' in doc.output


@pytest.mark.slow
def test_gif_of_quickstart_is_small_and_keeps_plan_colours(fly, tmp_path):
    from mtvsim.plot.animation import key_colors, save_animation

    seen = []
    gif = save_animation(
        fly("quickstart"), tmp_path / "q.gif", progress=lambda k, n: seen.append(k)
    )
    assert gif.stat().st_size <= 2_000_000
    assert seen[-1] == 60
    with Image.open(gif) as im:
        assert im.n_frames == 60
        pal = im.getpalette()
        colours = {tuple(pal[i : i + 3]) for i in range(0, len(pal), 3)}
    assert set(key_colors()) <= colours


@given(st.floats(allow_nan=True, allow_infinity=True), st.integers(0, 4), st.booleans())
def test_num_never_writes_minus_zero(v, decimals, signed):
    text = num(v, decimals, signed=signed)
    assert not re.fullmatch(r"[+-]0(\.0*)?", text)
    if np.isfinite(v) and abs(v) < 1e15:
        assert float(text) == pytest.approx(round(v, decimals), abs=10.0**-decimals)


_row = st.fixed_dictionaries(
    {
        "kind": st.sampled_from(["initial", "periodic", "replan"]),
        "same_as": st.sampled_from([-1, 0]),
        "leg": st.integers(0, 2),
        "states_considered": st.integers(0, 50),
        "ms": st.floats(0, 10),
        "cost_m": st.one_of(st.none(), st.floats(0, 1e4)),
    }
)


@given(st.lists(_row, max_size=40))
def test_group_plan_rows_keeps_every_plan_once_in_order(rows):
    rows = [dict(r, plan=i, t_s=10.0 * i) for i, r in enumerate(rows)]
    groups = group_plan_rows(rows)
    assert sum(g["count"] for g in groups) == len(rows)
    covered = [i for g in groups for i in range(g["plan"], g["plan_end"] + 1)]
    assert covered == list(range(len(rows)))
    for g in groups:
        members = rows[g["plan"] : g["plan_end"] + 1]
        if g["count"] > 1:
            assert all(m["kind"] == "periodic" and m["same_as"] >= 0 for m in members)
            assert len({m["leg"] for m in members}) == 1
            assert g["states_considered"] == sum(m["states_considered"] for m in members)
    for a, b in itertools.pairwise(groups):
        mergeable = (
            a["kind"] == "periodic (same path)"
            and b["kind"] == "periodic (same path)"
            and a["leg"] == b["leg"]
        )
        assert not mergeable
