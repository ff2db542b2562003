"""``mtvsim --version`` and ``--help`` import no heavy library (issue 19, item 7)."""

from __future__ import annotations

import subprocess
import sys

from click.testing import CliRunner

from mtvsim.cli.main import _COMMANDS, cli

HEAVY = ("numba", "scipy", "h5py", "pydantic", "matplotlib")


def test_cli_main_imports_no_heavy_module():
    probe = (
        f"import sys, mtvsim.cli.main; print(','.join(m for m in {HEAVY!r} if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""


def test_help_lists_every_command_and_each_loads():
    result = CliRunner().invoke(cli, ["--help"])
    assert result.exit_code == 0
    for name in _COMMANDS:
        assert name in result.output
        sub = CliRunner().invoke(cli, [name, "--help"])
        assert sub.exit_code == 0, (name, sub.output)
    assert "track-step" in CliRunner().invoke(cli, ["maneuver", "--help"]).output


def test_version_is_the_installed_distributions():
    from importlib.metadata import version

    import mtvsim

    assert mtvsim.__version__ == version("mtvsim")
    out = CliRunner().invoke(cli, ["--version"])
    assert out.exit_code == 0 and out.output.strip() == f"mtvsim, version {version('mtvsim')}"
