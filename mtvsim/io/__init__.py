"""Input and output at the edges: the mission file (schema, loading) and the HDF5 log."""

from mtvsim.io.mission import (
    Mission,
    MissionError,
    check_against_map,
    default_mission_path,
    load_mission,
    parse_mission,
)

__all__ = [
    "LogReader",
    "Mission",
    "MissionError",
    "check_against_map",
    "default_mission_path",
    "load_mission",
    "open_log",
    "parse_mission",
]


def __getattr__(name: str):
    # The log reader (h5py) loads on first use, so that importing the mission schema does
    # not pull in h5py: ``mtvsim.io.open_log(path)`` as the README says.
    if name in ("open_log", "LogReader"):
        from mtvsim.io import log

        return getattr(log, name)
    raise AttributeError(f"module 'mtvsim.io' has no attribute {name!r}")
