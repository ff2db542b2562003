"""What the README promises a user: ``mtvsim.io.open_log``, ``validate`` of a campaign file,
contact keys that conflict rejected on one line (issue 19, item 8)."""

from __future__ import annotations

from pathlib import Path

from click.testing import CliRunner

from mtvsim.cli.main import cli

ROOT = Path(__file__).resolve().parents[1]


def test_open_log_is_importable_from_mtvsim_io():
    import mtvsim.io
    from mtvsim.io import open_log
    from mtvsim.io.log import open_log as direct

    assert open_log is direct
    assert "open_log" in mtvsim.io.__all__


def test_validate_recognises_a_campaign_file():
    out = CliRunner().invoke(
        cli, ["validate", str(ROOT / "missions/campaigns/crossing_contacts.yaml")]
    )
    assert out.exit_code == 0, out.output
    assert out.output.startswith("OK: campaign 'crossing-contacts': 100 runs")
    assert "unknown key" not in out.output


def test_validate_reports_a_bad_campaign_as_a_campaign(tmp_path):
    bad = tmp_path / "c.yaml"
    bad.write_text(
        "campaign: x\nruns: 0\nparameters: {}\nmission: {bathymetry: narragansett}\n",
        encoding="utf-8",
    )
    out = CliRunner().invoke(cli, ["validate", str(bad)])
    assert out.exit_code == 2
    assert "Traceback" not in out.output
    assert "runs" in out.output


def test_contact_speed_beside_waypoints_is_one_line_naming_the_key(tmp_path):
    m = tmp_path / "m.yaml"
    m.write_text(
        "bathymetry: narragansett\nvehicle: {model: mtv}\n"
        "start: {east_m: 1300, north_m: 3000, heading_deg: 180}\n"
        "legs:\n  - {name: a, east_m: 800, north_m: 1500, heading_deg: 180}\n"
        "contacts:\n  - {name: c1, east_m: 1000, north_m: 2000, speed_knots: 3,\n"
        "     waypoints: [{east_m: 1000, north_m: 1500, speed_knots: 2}]}\n",
        encoding="utf-8",
    )
    out = CliRunner().invoke(cli, ["validate", str(m)])
    assert out.exit_code == 2
    lines = [line for line in out.output.splitlines() if line.strip()]
    assert len(lines) == 1
    assert "contacts[0].speed_knots" in lines[0] and "waypoints" in lines[0]
