"""The planar model file is reproducible: re-run the fit script and compare with the file.

The eight coefficients are weakly identifiable (similar residuals for rather different
values), so the comparison is on what matters, the predictions over the fit's 60 s windows,
with the coefficients only loosely checked.
"""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from mtvsim.control.prediction import PlanarModel, _data_dir, load_planar_model
from mtvsim.vehicle import Vehicle, load_vehicle


def test_fit_reproduces_the_bundled_planar_model(load_tool):
    fit_planar = load_tool("fit_planar")
    with open(_data_dir() / "planar_mtv.yaml", encoding="utf-8") as fh:
        stored = yaml.safe_load(fh)
    doc = fit_planar.fit("mtv", stored["speed_knots"], stored["seed"])
    for key in ("position_rms_m", "position_max_m"):
        assert doc["residual"][key] == pytest.approx(stored["residual"][key], rel=1e-2)
    old = load_planar_model("mtv")
    new = PlanarModel({k: doc["model"][k] for k in PlanarModel.NAMES})
    np.testing.assert_allclose(new.vector(), old.vector(), rtol=0.05, atol=1e-3)
    runs = fit_planar.make_runs(Vehicle(load_vehicle("mtv")), stored["speed_mps"], stored["seed"])
    diff = fit_planar.window_errors(new, runs) - fit_planar.window_errors(old, runs)
    assert np.max(np.abs(diff[:, :, :2])) < 0.05  # positions within 5 cm over 60 s
    # The fit is good: sub-metre RMS over 60 s windows.
    assert stored["residual"]["position_rms_m"] < 1.0
