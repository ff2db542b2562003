"""mtvsim: a mission simulator for on-board path planning, guidance and control of a UUV.

The closed loop follows the Manta Test Vehicle paper (see ``README.md``): a D* planner on a
heading lattice over bathymetry, a B-spline reference, a Laguerre-basis MPC commanding yaw
rate to a 25 Hz autopilot, and a 6-DOF vehicle model in an ocean current.
"""

__all__ = ["__version__"]


def __getattr__(name: str) -> str:
    # The version is looked up on first use: importlib.metadata costs ~0.1 s of start-up,
    # which `mtvsim --help` need not pay.
    if name == "__version__":
        value = _version_from_dist_info() or _version_from_metadata()
        globals()["__version__"] = value
        return value
    raise AttributeError(f"module 'mtvsim' has no attribute {name!r}")


def _version_from_dist_info() -> str | None:
    """The version in the name of the first ``mtvsim-<version>.dist-info`` on ``sys.path``
    (the distribution importlib.metadata would find), without importing it."""
    import os
    import sys

    for entry in sys.path:
        try:
            names = os.listdir(entry or ".")
        except OSError:
            continue
        for n in names:
            if n.startswith("mtvsim-") and n.endswith(".dist-info"):
                return n[len("mtvsim-") : -len(".dist-info")]
    return None


def _version_from_metadata() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("mtvsim")
    except PackageNotFoundError:  # running from a source tree that was never installed
        return "0.0.0+unknown"
