"""A mission file flown on its own map resampled to another cell size (issue 15's fine-grid
runs: the test on 12.5 m cells and ``bench/fine_grid_missions.py``).

The map (and ``true_bathymetry``, when the mission has one) is resampled by nearest
neighbour (:func:`mtvsim.world.importers.resample`, as ``mtvsim bathymetry import
--cell-m``), saved as an ``.npz`` in a folder the caller owns, and the mission is parsed again
with ``bathymetry`` naming that file; everything else in the mission is as written.
"""

from __future__ import annotations

from pathlib import Path

import yaml

from mtvsim.io.mission import Mission, load_mission, parse_mission
from mtvsim.io.yamlfile import load_yaml
from mtvsim.world.bathymetry import load_bathymetry

__all__ = ["on_resampled_map"]

_GRID_KEYS = ("bathymetry", "true_bathymetry")


def on_resampled_map(path: str | Path, cell_m: float, folder: str | Path) -> Mission:
    """The mission file ``path`` on its map resampled to ``cell_m`` cells.

    Parameters
    ----------
    path : path
        A mission file (its relative paths are read from its folder, as ``mtvsim run`` does).
    cell_m : float
        The cell size of the resampled map [m].
    folder : path
        Where the resampled grid is written, as ``<map name>_<cell_m>m.npz``; a file already
        there is reused (several missions on one map resample it once).

    Returns
    -------
    Mission
        Validated against the resampled map; its ``text`` is the edited mission (YAML).
    """
    path = Path(path)
    mission = load_mission(path)
    data = load_yaml(mission.text, source=str(path))
    for key in _GRID_KEYS:
        spec = getattr(mission, key)
        if spec is None:
            continue
        grid_path = Path(folder) / f"{Path(spec).stem}_{cell_m:g}m.npz"
        if not grid_path.exists():
            load_bathymetry(spec, cell_m=cell_m).save(grid_path)
        data[key] = str(grid_path)
    text = yaml.safe_dump(data, sort_keys=False)
    return parse_mission(text, base_dir=path.resolve().parent)
