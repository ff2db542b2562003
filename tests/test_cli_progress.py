"""The run progress bar: fills against the legs, ends at 100 %, fits 80 columns (issue 19)."""

from __future__ import annotations

import io
import re

from hypothesis import given
from hypothesis import strategies as st
from rich.console import Console

from mtvsim.cli.progress import run_bar, run_fraction
from mtvsim.sim.runner import Progress


@given(st.integers(1, 12), st.data())
def test_run_fraction_is_monotone_and_ends_at_one(n_legs, data):
    steps = data.draw(
        st.lists(st.tuples(st.integers(0, n_legs - 1), st.floats(0, 1)), min_size=1, max_size=30)
    )
    steps.sort()
    fractions = [run_fraction(k, n_legs, f) for k, f in steps]
    assert all(0.0 <= f <= 1.0 for f in fractions)
    assert fractions == sorted(fractions)
    assert run_fraction(n_legs, n_legs, 0.0) == 1.0
    assert run_fraction(n_legs - 1, n_legs, 1.0) == 1.0


def test_bar_fits_80_columns_and_shows_leg_rtf_and_100_percent():
    buf = io.StringIO()
    console = Console(file=buf, width=80, force_terminal=True, color_system=None)
    with run_bar("a-rather-long-mission-name", 4, console) as update:
        for k, t in enumerate((100.0, 900.0, 2500.0, 4000.0)):
            update(Progress(t, 5000.0, k, 4, 0, 123.4, 0.5))
        update(None)
    text = buf.getvalue()
    lines = [re.sub(r"\x1b\[[0-9;?]*[A-Za-z]", "", s) for s in re.split(r"[\r\n]", text)]
    lines = [s for s in lines if s.strip()]
    assert lines and all(len(s) <= 80 for s in lines)
    last = lines[-1]
    assert "100%" in last and "leg 4/4" in last and "123×" in last and "4000 s" in last
