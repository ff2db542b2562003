"""The design of a validated campaign: each run's parameter values, seed and mission.

Run ``i`` owns ``numpy.random.SeedSequence(seed).spawn(runs)[i]``; its first child draws the
parameters (in the order listed), its second gives the run's seed (one uint32). Grid
parameters form the full factorial design; run ``i`` takes combination ``i mod n``. A
``paired_seed`` parameter is one value per replicate ``i // n``, shared by the combinations
(:class:`~mtvsim.sim.campaign.schema.PairedSeed`).
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from mtvsim.io.mission import Mission, parse_mission
from mtvsim.sim.campaign.columns import FIXED_COLUMNS, NONDETERMINISTIC_COLUMNS
from mtvsim.sim.campaign.paths import set_path

__all__ = ["Campaign", "RunSpec"]


@dataclass(frozen=True)
class RunSpec:
    """One run's inputs.

    They depend only on the campaign file and the run's index (see :meth:`Campaign.spec`).

    Attributes
    ----------
    index : int
        Run index ``i`` (0-based).
    seed : int
        The run's seed (uint32 from its SeedSequence).
    values : dict
        Parameter name → the value put into the mission (mission file units).
    mission_text : str
        The generated mission file (YAML), as it is logged.
    """

    index: int
    seed: int
    values: dict[str, Any]
    mission_text: str


@dataclass
class Campaign:
    """A validated campaign: build it with :func:`load_campaign` or :func:`parse_campaign`.

    Attributes
    ----------
    name : str
        Campaign name.
    source : str
        Where the campaign file came from.
    runs : int
        Number of runs.
    seed : int
        Master seed.
    parameters : dict
        Name → parameter model (``Uniform``, ``Normal``, ``Choice``, ``Grid``).
    metric_columns : list of str
        Metric columns of the index, in order (wall-clock columns excluded).
    timeout_s : float or None
        Default per-run wall-clock limit [s].
    base : dict
        The base mission as data (file units).
    base_dir : Path
        Folder that relative paths in the base mission are read from.
    base_text : str
        The base mission as YAML text.
    """

    name: str
    source: str
    runs: int
    seed: int
    parameters: dict[str, Any]
    metric_columns: list[str]
    timeout_s: float | None
    base: dict[str, Any]
    base_dir: Path
    base_text: str
    _paths: dict[str, tuple[str | int, ...]] = field(default_factory=dict, repr=False)

    @property
    def columns(self) -> list[str]:
        """Every column of the index, in order."""
        return [
            *FIXED_COLUMNS,
            *self.parameters,
            *self.metric_columns,
            *NONDETERMINISTIC_COLUMNS,
        ]

    @property
    def grid_combinations(self) -> list[tuple[Any, ...]]:
        """Values of the grid parameters (in order), one tuple per combination."""
        grids = [p.values for p in self.parameters.values() if not p.random]
        return list(itertools.product(*grids))

    def seed_sequence(self, index: int) -> np.random.SeedSequence:
        """Run ``index``'s SeedSequence, equal to ``SeedSequence(seed).spawn(runs)[index]``."""
        return np.random.SeedSequence(self.seed, spawn_key=(index,))

    def spec(self, index: int) -> RunSpec:
        """The inputs of run ``index``: parameter values, seed and mission text."""
        draws_ss, seed_ss = self.seed_sequence(index).spawn(2)
        rng = np.random.default_rng(draws_ss)
        run_seed = int(seed_ss.generate_state(1, np.uint32)[0])
        combos = self.grid_combinations
        # A draw that puts a contact's start or scripted track in water shallower than its
        # draft (or on land) is drawn again from the same generator (the first draw of a run
        # that keeps to the water is unchanged): campaigns draw only tracks in water.
        for _attempt in range(_WATER_REDRAWS):
            combo = iter(combos[index % len(combos)])
            data = copy.deepcopy(self.base)
            values: dict[str, Any] = {}
            for name, p in self.parameters.items():
                if p.paired:  # one value per replicate, the same under every combination
                    value = p.seed_for(self.seed, name, index // len(combos))
                elif p.random:
                    value = p.draw(rng)
                else:
                    value = copy.deepcopy(next(combo))
                value = _finish_value(value, p)
                values[name] = value
                set_path(data, self._paths[name], value)
            if _contacts_in_water(data, self.base_dir):
                break
        data["mission"] = f"{self.base.get('mission', self.name)}-run{index:04d}"
        data["seed"] = run_seed
        text = yaml.safe_dump(data, sort_keys=False, allow_unicode=True, width=100)
        return RunSpec(index, run_seed, values, text)

    def mission(self, spec: RunSpec) -> Mission:
        """Parse a run's generated mission (raises :class:`MissionError`)."""
        return parse_mission(
            spec.mission_text, source=self.run_source(spec.index), base_dir=self.base_dir
        )

    def run_source(self, index: int) -> str:
        return f"{self.source} run {index}"

    def fingerprint(self) -> str:
        """A hash of everything that decides the runs' inputs (not the timeout)."""
        doc = {
            "runs": self.runs,
            "seed": self.seed,
            "parameters": {k: p.model_dump(mode="json") for k, p in self.parameters.items()},
            "metrics": self.metric_columns,
            "base": self.base,
            "base_dir": str(self.base_dir),
        }
        blob = json.dumps(doc, sort_keys=True, default=str).encode()
        return hashlib.sha256(blob).hexdigest()[:16]


_WATER_REDRAWS = 100
"""Draws of a run's parameters tried before its contacts' tracks are left as drawn (the run
then fails validation with the contact named)."""


def _contacts_in_water(data: dict[str, Any], base_dir: Any) -> bool:
    """Whether every contact of a drawn mission starts, and keeps its scripted track, in water
    at least its draft deep on the mission's map (True when that cannot be told here: the
    mission's own validation reports it)."""
    if not data.get("contacts"):
        return True
    try:
        from mtvsim.io.mission import contact_track_problem
        from mtvsim.world.bathymetry import load_bathymetry

        mission = parse_mission(yaml.safe_dump(data, sort_keys=False), base_dir=base_dir)
        grid = load_bathymetry(mission.bathymetry)
    except Exception:  # a malformed draw is reported by the run itself
        return True
    return not any(contact_track_problem(c, grid) for c in mission.contacts)


def _finish_value(value: Any, p: Any) -> Any:
    if isinstance(value, float | np.floating) or (
        isinstance(value, int) and not isinstance(value, bool) and p.modulo is not None
    ):
        value = float(value)
        if p.modulo is not None:
            value = value % p.modulo
            if value >= p.modulo:  # -1e-17 % 360 == 360.0 in floating point
                value = 0.0
        if p.decimals is not None:
            value = round(value, p.decimals)
            if p.modulo is not None and value >= p.modulo:
                value = 0.0
    return value
