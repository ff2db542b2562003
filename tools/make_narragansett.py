"""Write the bundled synthetic grid ``bathymetry/narragansett.npz`` from its generator.

    python tools/make_narragansett.py [OUT.npz]

The grid is made by :func:`mtvsim.world.narragansett.generate_narragansett` (the package
generates it in memory for ``bathymetry: narragansett``); the committed file is its
byte-identical product (depths rounded to 1 cm, the ``.npz`` written deterministically), and
``tests/test_bathymetry_narragansett.py`` checks that the two agree.
"""

from __future__ import annotations

import sys
from pathlib import Path

from mtvsim.world.narragansett import generate_narragansett

REPO = Path(__file__).resolve().parents[1]
"""The repository root (the default output is relative to it, not to the working directory)."""


def main(argv: list[str] | None = None) -> int:
    """Write the grid to ``argv[0]`` (default ``bathymetry/narragansett.npz``); exit code 0."""
    args = sys.argv[1:] if argv is None else argv
    out = Path(args[0]) if args else REPO / "bathymetry" / "narragansett.npz"
    generate_narragansett().save(out)
    print(out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
