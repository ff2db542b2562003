"""Fixtures that several test files share (so that no test file repeats them).

- ``load_tool``: import a script of ``tools/`` (the data-file generators, the golden-log
  recorder) by name, as the tests that check a generator against its data file need;
- ``mtv``: the bundled MTV-class vehicle model;
- ``bay``: the bundled real lower bay, ``narragansett-noaa`` (georeferenced);
- ``flat_grid``: a flat, everywhere-deep grid of any size;
- ``cruising_state`` / ``straight_north``: the MTV state cruising north and the reference
  positions of that straight run, as the MPC tests use them.
"""

from __future__ import annotations

import importlib.util
from functools import cache
from pathlib import Path
from types import ModuleType

import numpy as np
import pytest

from mtvsim.vehicle import IX, NX, Vehicle
from mtvsim.world.bathymetry import BathymetryGrid, load_bathymetry

REPO = Path(__file__).resolve().parents[1]
TOOLS = REPO / "tools"


@cache
def _tool(name: str) -> ModuleType:
    spec = importlib.util.spec_from_file_location(name, TOOLS / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="session")
def load_tool():
    """``load_tool("make_mtv")`` → the module ``tools/make_mtv.py`` (loaded once)."""
    return _tool


@pytest.fixture(scope="module")
def mtv() -> Vehicle:
    """The bundled ``mtv`` vehicle (6-DOF model + autopilot)."""
    return Vehicle("mtv")


@pytest.fixture(scope="module")
def bay() -> BathymetryGrid:
    """The bundled real lower bay ``narragansett-noaa`` (georeferenced)."""
    return load_bathymetry("narragansett-noaa")


@pytest.fixture(scope="session")
def flat_grid():
    """``flat_grid(nx, ny, cell_m=50, depth_m=20)`` → a flat grid named ``flat``."""

    def make(nx: int = 20, ny: int = 20, cell_m: float = 50.0, depth_m: float = 20.0):
        return BathymetryGrid(np.full((ny, nx), depth_m), cell_m, name="flat")

    return make


@pytest.fixture(scope="session")
def cruising_state():
    """``cruising_state(speed)`` → the MTV state at (1000, 1000) m heading north at ``speed``
    [m/s] (everything else zero)."""

    def make(speed: float = 2.572) -> np.ndarray:
        x = np.zeros(NX)
        x[IX.u] = speed
        x[IX.north] = 1000.0
        x[IX.east] = 1000.0
        return x

    return make


@pytest.fixture(scope="session")
def straight_north():
    """``straight_north(n, x0, speed)`` → ``n`` reference points (east, north) [m] at 2 Hz on
    the line north from ``x0`` at ``speed`` [m/s]."""

    def make(n: int, x0: np.ndarray, speed: float = 2.5) -> np.ndarray:
        t = 0.5 * np.arange(1, n + 1)
        return np.stack([np.full(n, x0[IX.east]), x0[IX.north] + speed * t], axis=1)

    return make
