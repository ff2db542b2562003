"""Campaign files: schema, dotted paths against the mission schema, seeding, generated missions."""

from __future__ import annotations

import numpy as np
import pytest
import yaml
from helpers import campaign_base
from hypothesis import given, settings
from hypothesis import strategies as st

from mtvsim.core.errors import InputError
from mtvsim.io.mission import parse_mission
from mtvsim.sim.campaign import (
    CampaignError,
    load_campaign,
    metric_stats,
    outcome_counts,
    parse_campaign,
    parse_path,
)

BASE = campaign_base("one-leg", "base")


def campaign_text(parameters=None, **top) -> str:
    doc = {"mission": BASE, "runs": 5, "seed": 7, **top}
    if parameters is not None:
        doc["parameters"] = parameters
    return yaml.safe_dump(doc, sort_keys=False)


def test_path_parsing():
    assert parse_path("contacts[0].course_deg") == ("contacts", 0, "course_deg")
    assert parse_path("current.toward_deg") == ("current", "toward_deg")
    assert parse_path("contacts[0].waypoints[2].east_m") == (
        "contacts",
        0,
        "waypoints",
        2,
        "east_m",
    )
    for bad in ("contacts[x].a", "a..b", "", "a.[0]", "1abc"):
        with pytest.raises(InputError):
            parse_path(bad)


def test_paths_with_defaults_not_in_base_are_valid():
    # current, planner and sonar are absent from BASE: their keys still exist (defaults).
    c = parse_campaign(
        campaign_text(
            {
                "toward": {
                    "path": "current.toward_deg",
                    "distribution": "uniform",
                    "low": 0,
                    "high": 360,
                    "modulo": 360,
                },
                "algo": {
                    "path": "planner.algorithm",
                    "distribution": "choice",
                    "values": ["dstar-lite", "astar"],
                },
                "range": {
                    "path": "sonar.range_m",
                    "distribution": "normal",
                    "mean": 400,
                    "std": 20,
                    "low": 300,
                },
            }
        )
    )
    for i in range(c.runs):
        spec = c.spec(i)
        m = c.mission(spec)
        assert m.current.toward_deg == spec.values["toward"]
        assert 0 <= m.current.toward_deg < 360
        assert m.planner.algorithm == spec.values["algo"]
        assert m.sonar.range_m == spec.values["range"] >= 300
        assert m.seed == spec.seed
        assert m.contacts[0].course_deg == 90  # untouched keys keep the base's values


@pytest.mark.parametrize(
    ("path", "words"),
    [
        ("current.towards_deg", "names no key; did you mean 'toward_deg'"),
        ("contacts[1].course_deg", "only contacts[0]..contacts[0]"),
        ("uncharted_shoals[0].radius_m", "no uncharted_shoals"),
        ("vehicle.speed_knots.x", "has no keys"),
        ("current[0]", "is not a list"),
        ("seed", "set by the campaign itself"),
    ],
)
def test_path_that_names_no_key_is_one_line_error(path, words):
    text = campaign_text({"p": {"path": path, "distribution": "uniform", "low": 1, "high": 2}})
    with pytest.raises(CampaignError) as info:
        parse_campaign(text, source="c.yaml")
    assert words in str(info.value)
    assert str(info.value).startswith("c.yaml: parameters.p")
    assert "\n" not in str(info.value)


def test_distribution_must_fit_the_key_type():
    text = campaign_text(
        {"d": {"path": "guidance.spline_degree", "distribution": "uniform", "low": 1, "high": 4}}
    )
    with pytest.raises(CampaignError, match="whole number; use distribution: choice or grid"):
        parse_campaign(text)
    text = campaign_text(
        {"a": {"path": "planner.algorithm", "distribution": "grid", "values": ["dstar", "bfs"]}},
        runs=None,
    )
    with pytest.raises(CampaignError, match="'bfs' is not allowed for planner.algorithm"):
        parse_campaign(text)


def test_generated_mission_errors_name_the_run():
    # Speeds below 0 violate the mission schema in some runs only.
    text = campaign_text(
        {"v": {"path": "vehicle.speed_knots", "distribution": "normal", "mean": 0.5, "std": 2}},
        runs=20,
    )
    with pytest.raises(CampaignError) as info:
        parse_campaign(text, source="c.yaml")
    err = info.value
    assert all(p.startswith("c.yaml run ") for p in err.problems)
    assert "vehicle.speed_knots" in err.problems[0]
    assert "out of range" in err.problems[0]


@pytest.mark.parametrize(
    ("top", "words"),
    [
        ({"seed": -1}, "seed"),
        ({"runs": 0}, "runs"),
        ({"metrics": ["min_contact_sep"]}, "not a run-summary key; did you mean"),
        ({"metrics": ["replans.foo"]}, "replans has keys"),
        ({"metrics": ["legs[3].time_s"]}, "legs[j]"),
        ({"mission": "nowhere.yaml"}, "not found"),
        ({"colour": 1}, "unknown key"),
    ],
)
def test_campaign_file_errors(top, words):
    with pytest.raises(InputError) as info:
        parse_campaign(campaign_text(**top), source="c.yaml")
    assert words in str(info.value)


def test_unknown_distribution_and_bad_bounds():
    for p, words in (
        ({"path": "vehicle.speed_knots", "distribution": "beta"}, "distribution must be one of"),
        (
            {"path": "vehicle.speed_knots", "distribution": "uniform", "low": 5, "high": 4},
            "must be greater than low",
        ),
        (
            {
                "path": "planner.algorithm",
                "distribution": "choice",
                "values": ["astar"],
                "weights": [1, 2],
            },
            "one weight per value",
        ),
    ):
        with pytest.raises(CampaignError, match=words):
            parse_campaign(campaign_text({"p": p}))


def test_grid_is_a_full_factorial_and_runs_must_be_a_multiple():
    params = {
        "speed": {"path": "vehicle.speed_knots", "distribution": "grid", "values": [4, 5, 6]},
        "algo": {
            "path": "planner.algorithm",
            "distribution": "grid",
            "values": ["dstar-lite", "astar"],
        },
    }
    doc = yaml.safe_load(campaign_text(params))
    del doc["runs"]
    c = parse_campaign(yaml.safe_dump(doc))
    assert c.runs == 6
    combos = {(c.spec(i).values["speed"], c.spec(i).values["algo"]) for i in range(6)}
    assert combos == {(s, a) for s in (4, 5, 6) for a in ("dstar-lite", "astar")}
    with pytest.raises(CampaignError, match="not a multiple of the 6 grid combinations; use 6"):
        parse_campaign(campaign_text(params, runs=8))


def test_seeding_is_spawn_of_the_master_and_independent_of_run_count():
    params = {
        "c": {"path": "contacts[0].course_deg", "distribution": "uniform", "low": 0, "high": 360}
    }
    c5 = parse_campaign(campaign_text(params, runs=5))
    c9 = parse_campaign(campaign_text(params, runs=9))
    kids = np.random.SeedSequence(7).spawn(5)
    for i in range(5):
        assert c5.seed_sequence(i).spawn_key == kids[i].spawn_key
        assert c5.seed_sequence(i).entropy == kids[i].entropy
        assert (c5.seed_sequence(i).generate_state(4) == kids[i].generate_state(4)).all()
        assert c5.spec(i) == c9.spec(i)
    seeds = [c9.spec(i).seed for i in range(9)]
    assert len(set(seeds)) == 9
    draws = [c9.spec(i).values["c"] for i in range(9)]
    assert len(set(draws)) == 9


@settings(deadline=None, max_examples=25)
@given(st.integers(0, 2**32), st.integers(0, 4))
def test_spec_is_a_pure_function_of_seed_and_index(master, i):
    params = {
        "c": {
            "path": "contacts[0].course_deg",
            "distribution": "uniform",
            "low": 0,
            "high": 360,
            "modulo": 360,
            "decimals": 1,
        },
        "s": {
            "path": "contacts[0].speed_knots",
            "distribution": "normal",
            "mean": 2,
            "std": 1,
            "low": 0,
        },
    }
    text = campaign_text(params, seed=master)
    a = parse_campaign(text).spec(i)
    b = parse_campaign(text).spec(i)
    assert a == b
    assert 0 <= a.values["c"] < 360
    assert round(a.values["c"], 1) == a.values["c"]
    # The generated text is a mission file that reads back to the same values.
    m = parse_mission(a.mission_text)
    assert m.contacts[0].course_deg == a.values["c"]
    assert m.contacts[0].speed_knots == a.values["s"]


def test_base_mission_from_a_file_relative_to_the_campaign(tmp_path):
    (tmp_path / "missions").mkdir()
    (tmp_path / "missions" / "base.yaml").write_text(yaml.safe_dump(BASE))
    (tmp_path / "campaigns").mkdir()
    cpath = tmp_path / "campaigns" / "c.yaml"
    cpath.write_text(
        yaml.safe_dump(
            {
                "mission": "../missions/base.yaml",
                "runs": 2,
                "seed": 1,
                "metrics": ["legs", "replans"],
            }
        )
    )
    c = load_campaign(cpath)
    assert c.name == "c"
    assert c.base["mission"] == "base"
    from mtvsim.sim.runner import PLAN_KINDS
    from mtvsim.sim.summary import LegResult

    leg_keys = [f for f in LegResult.__dataclass_fields__ if f != "name"]
    assert {"reached", "time_s", "heading_error_deg"} <= set(leg_keys)
    kinds = dict.fromkeys(("initial", "replan", "alternate", "final", *PLAN_KINDS))
    assert c.metric_columns == [f"legs[0].{k}" for k in leg_keys] + [f"replans.{k}" for k in kinds]
    with pytest.raises(CampaignError, match="base.yaml: legs"):
        bad = dict(BASE, legs=[])
        (tmp_path / "missions" / "base.yaml").write_text(yaml.safe_dump(bad))
        load_campaign(cpath)


def test_stats_and_outcomes():
    rows = [
        {"run": str(i), "status": "complete", "reason": "", "x": str(float(i))} for i in range(19)
    ]
    rows.append(
        {
            "run": "19",
            "status": "failed",
            "x": "",
            "reason": "collision with a contact at t = 12.0 s",
        }
    )
    rows.append(
        {"run": "20", "status": "failed", "x": "3", "reason": "exception: ValueError: boom"}
    )
    (s,) = metric_stats(rows, ["x"])
    values = np.r_[np.arange(19.0), 3.0]
    assert s["n"] == 20
    assert s["min"] == 0 and s["max"] == 18
    assert s["median"] == pytest.approx(np.median(values))
    assert s["p5"] == pytest.approx(np.percentile(values, 5))
    assert outcome_counts(rows) == {"complete": 19, "collision with a contact": 1, "exception": 1}


def test_bundled_crossing_contacts_campaign_is_valid_on_its_map():
    from pathlib import Path

    from mtvsim.io.mission import check_against_map
    from mtvsim.world.bathymetry import load_bathymetry

    path = Path(__file__).parents[1] / "missions" / "campaigns" / "crossing_contacts.yaml"
    c = load_campaign(path)
    assert c.runs == 100
    grid = load_bathymetry("narragansett")
    courses = []
    for i in range(c.runs):
        spec = c.spec(i)
        m = c.mission(spec)
        assert check_against_map(m, grid) == []
        # The contact starts west of the vehicle's track and heads east across it.
        assert m.contacts[0].east_m < m.start.east_m
        assert 60 <= m.contacts[0].course_deg < 120
        courses.append(m.contacts[0].course_deg)
    assert max(courses) - min(courses) > 40  # the draws spread over the range


def test_the_format_example_in_the_module_docstring_parses():
    import textwrap

    import mtvsim.sim.campaign as module

    block = module.__doc__.split("::\n\n", 1)[1].split("\n\n")[0]
    doc = yaml.safe_load(textwrap.dedent(block))
    doc["mission"] = BASE  # the example names a file; use the inline base here
    c = parse_campaign(yaml.safe_dump(doc, sort_keys=False))
    assert c.runs == 100
    assert list(c.parameters) == ["course", "speed", "toward", "planner", "cruise"]
    assert c.metric_columns[-1] == "legs[0].time_s"
    assert {c.spec(i).values["cruise"] for i in range(4)} == {4, 5}


def test_unquoted_bracket_path_in_flow_yaml_says_to_quote_it():
    text = "mission: x.yaml\nseed: 1\nparameters:\n  c: {path: contacts[0].east_m}\n"
    with pytest.raises(CampaignError, match="quote a path"):
        parse_campaign(text, source="c.yaml")
