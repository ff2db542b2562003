"""Navigation figures draw from arrays (mtvsim.plot.nav_figures)."""

from __future__ import annotations

import numpy as np

from mtvsim.plot.nav_figures import (
    NAV_ERROR_PANELS,
    current_figure,
    nav_error_figure,
    navigation_figures,
)
from mtvsim.sensing.navigator import replay
from mtvsim.sensing.navsensors import kinematic_truth
from mtvsim.sim.setup import make_navigator


def test_error_and_current_figures_from_a_replayed_run(tmp_path):
    X = kinematic_truth(40.0)
    c = np.array([1.0, 0.5, 0.0])
    tr = replay(make_navigator({"estimator": "ekf"}, np.random.default_rng(0)), X, c, 30.0)
    fig = nav_error_figure(tr.t_s, tr.estimate, tr.truth, tr.p_diag, bottom_lock=np.ones(40, bool))
    assert len(fig.axes) == 12 and fig.axes[0].get_title() == NAV_ERROR_PANELS[0][1]
    # The band drawn is ±3σ of the north position.
    band = fig.axes[0].collections[0].get_paths()[0].vertices[:, 1]
    assert np.isclose(band.max(), 3 * np.sqrt(tr.p_diag[:, 0]).max())
    fig.savefig(tmp_path / "nav.png")
    fig2 = current_figure(tr.t_s, tr.estimate[:, 9:11], np.sqrt(tr.p_diag[:, 9:11]), c)
    fig2.savefig(tmp_path / "current.png")
    assert (tmp_path / "nav.png").stat().st_size > 10_000
    assert (tmp_path / "current.png").stat().st_size > 10_000


def test_figures_from_a_log_table_with_only_position_and_yaw(tmp_path):
    X = kinematic_truth(20.0)
    c = np.array([0.3, 0.2, 0.0])
    tr = replay(make_navigator({"estimator": "ekf"}, np.random.default_rng(1)), X, c, 30.0)
    table = {"t": tr.t_s, "p_diag": tr.p_diag, "bottom_lock": np.ones(len(tr.t_s))}
    for col, key in ((0, "north"), (1, "east"), (2, "down"), (5, "yaw")):
        table[key] = tr.estimate[:, col]
        table["true_" + key] = tr.truth[:, col]
    table["current_north"], table["current_east"] = tr.estimate[:, 9], tr.estimate[:, 10]
    err, cur = navigation_figures(table, current_true=c)
    titles = [ax.get_title() for ax in err.axes]
    assert "north error" in titles and "surge u error (not logged)" in titles
    err.savefig(tmp_path / "e.png")
    cur.savefig(tmp_path / "c.png")
