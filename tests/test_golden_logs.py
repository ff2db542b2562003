"""Every bundled mission and trial logs exactly what the golden hashes recorded.

The oracle is ``tests/data/golden_logs.json``, made by ``python tools/golden_logs.py record`` on
the code as it was before an optimisation; an optimisation that changes any deterministic
dataset or attribute (everything except CPU times) fails here. After a deliberate behaviour
change, re-record and name the changed datasets in the commit.
"""

from __future__ import annotations

import pytest


def test_hashes_see_a_one_ulp_change_and_skip_wall_clock(load_tool, tmp_path):
    import h5py
    import numpy as np

    tool = load_tool("golden_logs")
    path = tmp_path / "a.h5"
    x = np.linspace(0.0, 1.0, 7)
    with h5py.File(path, "w") as f:
        f.attrs["created_utc"] = "now"
        f.attrs["summary"] = '{"status": "complete", "wall_time_s": 1.0, "mpc_cpu_s": 2.0}'
        f.create_dataset("g/x", data=x).attrs["units"] = "m"
        f.create_dataset("g/cpu", data=x).attrs["nondeterministic"] = "wall-clock"
    a = tool.hash_log(path)
    with h5py.File(path, "r+") as f:
        f.attrs["created_utc"] = "later"
        f.attrs["summary"] = '{"status": "complete", "wall_time_s": 9.0, "mpc_cpu_s": 3.0}'
        f["g/cpu"][0] = 5.0
    assert tool.hash_log(path) == a
    assert "/g/cpu" not in a and "/g/x@units" in a
    with h5py.File(path, "r+") as f:
        f["g/x"][3] = np.nextafter(x[3], 2.0)
    assert tool.diff(a, tool.hash_log(path)) == ["differs  /g/x"]


@pytest.mark.slow
def test_every_golden_log_is_unchanged(load_tool):
    lines = load_tool("golden_logs").compare(echo=lambda _line: None)
    assert not lines, "golden logs differ:\n" + "\n".join(lines)
