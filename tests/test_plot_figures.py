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
from mtvsim.plot.run_map import LABEL_GIDS, label_drawn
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
    # Every leg and contact name drawn lies whole inside its axes (none cut at an edge).
    renderer = fig.canvas.get_renderer()
    fig.draw_without_rendering()
    for ax in fig.axes:
        box = ax.get_window_extent(renderer)
        for txt in ax.texts:
            if txt.get_gid() in LABEL_GIDS and label_drawn(ax, txt):
                ext = txt.get_window_extent(renderer)
                inside = box.x0 - 0.5 <= ext.x0 and ext.x1 <= box.x1 + 0.5
                assert inside and box.y0 - 0.5 <= ext.y0 and ext.y1 <= box.y1 + 0.5, (
                    stem,
                    txt.get_text(),
                    ext,
                    box,
                )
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


# ------------------------------------------------------------------ target motion analysis
TMA_GIDS = {"tma-bearing", "tma-estimate", "tma-ellipse", "tma-truth", "tma-leg", "tma-keep-out"}


@pytest.mark.slow
def test_tma_layers_on_the_map_and_the_range_error_figure(fly, tmp_path):
    from mtvsim.plot.mission_figures import save_run_figures
    from mtvsim.plot.tma_figures import (
        MAX_BEARING_LINES,
        MAX_ELLIPSES,
        keep_out_stretches,
        position_covariances,
        tma_figure,
    )

    log_path = fly("tma_crossing")
    with open_log(log_path) as log:
        tables = log.tma()
        fig = map_figure(log, insets=False)
        tfig = tma_figure(log)
        veh = log.table("vehicle")
        stretches = keep_out_stretches(log)
    gids = _gids(fig)
    assert TMA_GIDS <= set(gids)
    ax = fig.axes[0]
    (name,) = tables.contacts()
    b = tables.rows("bearings", name)
    est = tables.rows("estimates", name)
    legs = tables.rows("legs", name)
    # Bearing lines: thinned, each from a logged own-ship position along its logged bearing.
    (lc,) = [c for c in ax.collections if c.get_gid() == "tma-bearing"]
    segs = lc.get_segments()
    assert 2 <= len(segs) == min(MAX_BEARING_LINES, len(b["t"]))
    for seg in segs:
        i = int(np.argmin(np.hypot(b["own_east"] - seg[0, 0], b["own_north"] - seg[0, 1])))
        assert np.hypot(b["own_east"][i] - seg[0, 0], b["own_north"][i] - seg[0, 1]) < 1e-6
        d = seg[1] - seg[0]
        assert abs(np.arctan2(d[0], d[1]) - np.angle(np.exp(1j * b["bearing"][i]))) < 1e-9
    # Ellipses: 2 sigma of the logged position covariance (area pi * 4 * sqrt(det P)),
    # centred on a logged estimate, each with the truth at the same time beside it.
    ellipses = [p for p in ax.patches if p.get_gid() == "tma-ellipse"]
    assert 2 <= len(ellipses) <= MAX_ELLIPSES
    assert gids["tma-truth"] == len(ellipses)
    cov = position_covariances(est)
    for el in ellipses:
        i = int(np.argmin(np.hypot(est["east"] - el.center[0], est["north"] - el.center[1])))
        semi = el.width * el.height / 4.0
        assert semi == pytest.approx(4.0 * np.sqrt(np.linalg.det(cov[i])), rel=1e-6)
    # The TMA leg: the driven track over the leg's time.
    (leg_line,) = [a for a in ax.get_lines() if a.get_gid() == "tma-leg"]
    on = (veh["t"] >= legs["t"][0]) & (veh["t"] <= legs["t"][0] + legs["duration"][0])
    np.testing.assert_array_equal(leg_line.get_xdata(), veh["east"][on])
    labels = [
        t.get_text() for leg in fig.findobj(matplotlib.legend.Legend) for t in leg.get_texts()
    ]
    assert {"TMA leg", "TMA estimate", "estimate's 2σ ellipse"} <= set(labels)
    assert any(lab.startswith("passive bearings (") for lab in labels)
    # Keep-out discs: a dashed edge at the start and end of each stretch in the picture, each
    # a logged disc (centre and radius), the stretches' times in the legend.
    assert stretches
    edges = [p for p in ax.patches if p.get_gid() == "tma-keep-out" and not p.get_fill()]
    want = sorted(
        tuple(float(st[k][i]) for k in ("east", "north", "radius"))
        for st in stretches
        for i in sorted({0, len(st["t"]) - 1})
    )
    got = sorted((float(p.center[0]), float(p.center[1]), float(p.radius)) for p in edges)
    np.testing.assert_allclose(got, want)
    spans = ", ".join(f"{st['t'][0]:.0f}–{st['t'][-1]:.0f}" for st in stretches)
    assert f"TMA keep-out ({spans} s)" in labels
    # tma.png: the range error against the truth, its band, the leg shaded in both panels.
    tg = _gids(tfig)
    (err,) = [a for a in tfig.findobj() if a.get_gid() == "tma-range-error"]
    np.testing.assert_allclose(err.get_ydata(), est["range"] - est["true_range"])
    assert tg["tma-range-band"] == 1 and tg["tma-leg-span"] == 2 * len(legs["t"])
    plt.close(fig)
    plt.close(tfig)
    names = [p.name for p in save_run_figures(log_path, tmp_path / "plots")]
    assert "tma.png" in names


@pytest.mark.slow
def test_a_log_without_tma_tables_draws_no_tma(fly, tmp_path):
    from mtvsim.plot.mission_figures import save_run_figures
    from mtvsim.plot.tma_figures import tma_figure

    log_path = fly("quickstart")
    with open_log(log_path) as log:
        assert log.tma() is None
        fig = map_figure(log)
        with pytest.raises(ValueError, match="no TMA estimates"):
            tma_figure(log)
    assert not TMA_GIDS & set(_gids(fig))
    labels = [
        t.get_text() for leg in fig.findobj(matplotlib.legend.Legend) for t in leg.get_texts()
    ]
    assert not any("TMA" in lab or "passive" in lab for lab in labels)
    plt.close(fig)
    assert "tma.png" not in [p.name for p in save_run_figures(log_path, tmp_path / "plots")]
