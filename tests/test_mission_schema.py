"""Mission file v1 schema: defaults, SI conversions, and one-line problems for bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from mtvsim.core.errors import InputError
from mtvsim.io.mission import (
    Mission,
    MissionError,
    NavigationSection,
    load_mission,
    parse_mission,
)

MINIMAL = """\
bathymetry: narragansett
vehicle: {model: mtv}
start: {east_m: 1300, north_m: 3000, heading_deg: 180}
legs:
  - {east_m: 800, north_m: 1500, heading_deg: 180}
"""


def minimal(**top) -> dict:
    data = yaml.safe_load(MINIMAL)
    data.update(top)
    return data


def parse(data: dict, source: str = "m.yaml") -> Mission:
    return parse_mission(yaml.safe_dump(data), source=source)


def problems(data: dict) -> list[str]:
    with pytest.raises(MissionError) as info:
        parse(data)
    return info.value.problems


# ------------------------------------------------------------------------------- defaults
def test_defaults_are_the_documented_ones():
    m = parse_mission(MINIMAL)
    assert m.schema_version == 1
    assert m.name == "mission"
    assert m.vehicle.speed_knots == 5 and m.vehicle.depth_ft == 20
    assert m.vehicle.keel_clearance_m == 1.0
    assert m.true_bathymetry is None and m.true_bathymetry_or_map == "narragansett"
    assert m.uncharted_shoals == [] and m.contacts == []
    assert m.arrival_radius_m is None
    assert (m.current.speed_knots, m.current.toward_deg) == (0, 0)
    s = m.sonar
    assert (s.range_m, s.fov_deg, s.rate_hz) == (400, 120, 1)
    assert (s.detection_probability, s.false_alarms_per_scan, s.inflate_m) == (1.0, 0.0, 50)
    assert s.report_shoals is True
    p = m.planner
    assert (p.algorithm, p.rate_hz, p.min_depth_m, p.shore_penalty) == ("dstar-lite", 0.1, 8, 0)
    assert p.predicted_motion is False and p.alternate_behind_m == 150
    assert m.guidance.spline_degree == 3
    c = m.mpc
    assert (c.rate_hz, c.horizon_s, c.sample_hz) == (0.5, 60, 2)
    assert (c.laguerre_order, c.basis, c.prediction) == (12, "laguerre", "planar")
    # Tuning keys default to null: the controller's tuned values apply (tests/test_sim_setup).
    assert (c.laguerre_pole, c.weight_position, c.weight_input, c.weight_input_rate) == (
        None,
        None,
        None,
        None,
    )
    assert c.weight_terminal_heading is None and c.max_yaw_rate_deg_s is None
    assert c.current_model == "measured" and c.current_given is None
    assert c.contact_margin_m is None and c.solver == "daqp"
    assert m.navigation == NavigationSection(estimator="ideal")
    assert (m.base_step_s, m.time_limit_s, m.seed) == (0.04, 5000, 1)
    assert m.text == MINIMAL


def test_defaults_are_not_shared_between_missions():
    a, b = parse_mission(MINIMAL), parse_mission(MINIMAL)
    assert a.sonar == b.sonar and a.sonar is not b.sonar
    assert a.contacts is not b.contacts


def test_every_field_has_a_docstring():
    from mtvsim.io import mission as mod

    for cls in (
        mod.Mission,
        mod.VehicleSection,
        mod.Start,
        mod.LegSpec,
        mod.CurrentSection,
        mod.ContactSpec,
        mod.ContactWaypoint,
        mod.UnchartedShoal,
        mod.SonarSection,
        mod.PlannerSection,
        mod.GuidanceSection,
        mod.MPCSection,
        mod.NavigationSection,
    ):
        docs = _field_docstrings(cls)
        for name in cls.model_fields:
            assert docs.get(name, "").strip(), f"{cls.__name__}.{name} has no docstring"


def _field_docstrings(cls: type) -> dict[str, str]:
    """Each field's docstring (the string right under its annotated line) in ``cls`` and its
    bases, read from the source: the schema does not keep them (pydantic's
    ``use_attribute_docstrings`` re-reads and tokenises the module at every start-up)."""
    import ast
    import inspect
    import itertools
    import textwrap

    from pydantic import BaseModel

    docs: dict[str, str] = {}
    for klass in reversed(cls.__mro__):
        if not (isinstance(klass, type) and issubclass(klass, BaseModel)) or klass is BaseModel:
            continue
        body = ast.parse(textwrap.dedent(inspect.getsource(klass))).body[0].body
        for a, b in itertools.pairwise(body):
            doc = getattr(b, "value", None)
            if (
                isinstance(a, ast.AnnAssign)
                and isinstance(a.target, ast.Name)
                and isinstance(b, ast.Expr)
                and isinstance(doc, ast.Constant)
                and isinstance(doc.value, str)
            ):
                docs[a.target.id] = doc.value
    return docs


def test_leg_and_contact_names_default_by_position():
    data = minimal(
        legs=[
            {"east_m": 1, "north_m": 2, "heading_deg": 0},
            {"name": "B", "east_m": 1, "north_m": 2, "heading_deg": 0},
            {"east_m": 1, "north_m": 2, "heading_deg": 0},
        ],
        contacts=[{"east_m": 1, "north_m": 2}, {"name": 7, "east_m": 1, "north_m": 2}],
    )
    m = parse(data)
    assert [leg.name for leg in m.legs] == ["L1", "B", "L3"]
    assert [c.name for c in m.contacts] == ["C1", "7"]


def test_mission_name_defaults_to_the_file_stem(tmp_path):
    path = tmp_path / "west-passage.yaml"
    path.write_text(MINIMAL)
    m = load_mission(path)
    assert m.name == "west-passage" and m.source == str(path) and m.text == MINIMAL
    path.write_text("mission: other\n" + MINIMAL)
    assert load_mission(path).name == "other"


# ------------------------------------------------------------------------------- SI
def test_si_conversions():
    data = minimal(
        vehicle={"model": "mtv", "speed_knots": 4, "depth_ft": 30},
        current={"speed_knots": 2, "toward_deg": 90},
        contacts=[{"east_m": 0, "north_m": 0, "course_deg": 180, "speed_knots": 3}],
        sonar={"fov_deg": 90},
        mpc={"max_yaw_rate_deg_s": 10, "rate_hz": 2, "horizon_s": 30, "sample_hz": 4},
        planner={"min_depth_m": 10.2},
    )
    data["legs"][0]["speed_knots"] = 6
    m = parse(data)
    assert m.vehicle.speed_mps == pytest.approx(4 * 0.514444)
    assert m.vehicle.depth_m == pytest.approx(30 * 0.3048)
    assert m.start.heading_rad == pytest.approx(math.pi)
    np.testing.assert_allclose(m.start.position_en, [1300, 3000])
    assert m.legs[0].speed_mps == pytest.approx(6 * 0.514444)
    assert m.leg_speed_mps(0) == pytest.approx(6 * 0.514444)
    assert m.current.speed_mps == pytest.approx(2 * 0.514444)
    assert m.current.toward_rad == pytest.approx(math.pi / 2)
    np.testing.assert_allclose(m.current.velocity_ned, [0, 2 * 0.514444, 0], atol=1e-12)
    c = m.contacts[0]
    assert c.course_rad == pytest.approx(math.pi)
    np.testing.assert_allclose(c.velocity_en, [0, -3 * 0.514444], atol=1e-12)
    assert m.sonar.fov_rad == pytest.approx(math.pi / 2) and m.sonar.period_s == 1.0
    assert m.mpc.max_yaw_rate_rad_s == pytest.approx(math.radians(10))
    assert m.mpc.period_s == 0.5 and m.mpc.sample_s == 0.25 and m.mpc.n_samples == 120
    assert m.planner.period_s == pytest.approx(10.0)
    assert m.period_steps(m.planner.rate_hz) == pytest.approx(250)
    assert m.period_steps(m.mpc.rate_hz) == pytest.approx(12.5)


def test_leg_overrides_fall_back_to_mission_settings():
    data = minimal(arrival_radius_m=80, guidance={"spline_degree": 2})
    data["legs"].append(
        {"east_m": 1, "north_m": 1, "heading_deg": 90, "spline_degree": 4, "arrival_radius_m": 20}
    )
    m = parse(data)
    assert m.leg_speed_mps(0) == m.vehicle.speed_mps
    assert (m.leg_spline_degree(0), m.leg_spline_degree(1)) == (2, 4)
    assert (m.leg_arrival_radius_m(0, 50), m.leg_arrival_radius_m(1, 50)) == (80, 20)
    assert parse(minimal()).leg_arrival_radius_m(0, 50.0) == 50.0


def test_current_model_given_and_none():
    m = parse(minimal(mpc={"current_model": "given", "current_given": {"speed_knots": 1}}))
    np.testing.assert_allclose(m.mpc.prediction_current_ned, [0.514444, 0, 0])
    assert parse(minimal(mpc={"current_model": "none"})).mpc.prediction_current_ned.tolist() == [
        0,
        0,
        0,
    ]
    assert parse(minimal()).mpc.prediction_current_ned is None


# ------------------------------------------------------------------------------- paths
def test_relative_paths_resolve_against_the_mission_folder(tmp_path):
    (tmp_path / "maps").mkdir()
    grid = tmp_path / "maps" / "bay.npz"
    grid.write_bytes(b"not checked here")
    coeffs = tmp_path / "boat.yaml"
    coeffs.write_text("{}")
    text = MINIMAL.replace("narragansett", "maps/bay.npz").replace("model: mtv", "model: boat.yaml")
    path = tmp_path / "m.yaml"
    path.write_text(text + "true_bathymetry: maps/bay.npz\n")
    m = load_mission(path)
    assert m.bathymetry == str(grid.resolve()) == m.true_bathymetry
    assert m.vehicle.model == str(coeffs.resolve()) and not m.vehicle.is_bundled


def test_missing_grid_file_is_named(tmp_path):
    path = tmp_path / "m.yaml"
    path.write_text(MINIMAL.replace("narragansett", "nowhere.asc"))
    with pytest.raises(MissionError, match=r"bathymetry: file not found: .*nowhere\.asc"):
        load_mission(path)


# ------------------------------------------------------------------------------- problems
def test_mission_error_is_an_input_error_with_all_problems():
    data = minimal(vehicle={"model": "mtv", "speed_knots": -1, "depth_ft": 0})
    with pytest.raises(InputError) as info:
        parse(data)
    err = info.value
    assert isinstance(err, MissionError) and len(err.problems) == 2
    assert str(err) == err.problems[0] + " (and 1 more)"
    assert all(p.startswith("m.yaml: vehicle.") for p in err.problems)


def test_unknown_key_suggests_the_nearest_and_hides_the_missing_one():
    data = minimal()
    data["legs"][0]["heading_dg"] = data["legs"][0].pop("heading_deg")
    assert problems(data) == [
        "m.yaml: legs[0].heading_dg: unknown key; did you mean 'heading_deg'?"
    ]


def test_unknown_top_level_key_without_a_near_match_lists_known_keys():
    (p,) = problems(minimal(zzz=1))
    assert p.startswith("m.yaml: zzz: unknown key; known keys here: mission,")


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), -float("inf")])
@pytest.mark.parametrize(
    "where",
    ["vehicle.speed_knots", "start.east_m", "legs.0.heading_deg", "current.speed_knots"],
)
def test_non_finite_numbers_are_rejected(where, bad):
    data = minimal(current={"speed_knots": 1})
    *path, key = where.split(".")
    node = data
    for part in path:
        node = node[int(part)] if part.isdigit() else node[part]
    node[key] = bad
    (p,) = problems(data)
    loc = where.replace(".0.", "[0].")
    assert p.startswith(f"m.yaml: {loc}: ") and "not a finite number" in p


def test_wrong_types_are_not_coerced():
    assert "expected a number" in problems(minimal(time_limit_s="100"))[0]
    assert "remove the quotes" in problems(minimal(time_limit_s="100"))[0]
    assert "expected a number" in problems(minimal(time_limit_s=True))[0]
    assert "expected true or false" in problems(minimal(sonar={"report_shoals": "yes"}))[0]
    assert "expected a whole number" in problems(minimal(seed=1.5))[0]
    assert "expected a mapping" in problems(minimal(vehicle="mtv"))[0]
    assert "expected a list" in problems(minimal(legs={"east_m": 1}))[0]


def test_cross_field_rules():
    assert problems(minimal(mpc={"current_model": "given"}))[0].startswith(
        "m.yaml: mpc.current_given: required"
    )
    assert problems(minimal(mpc={"current_given": {"speed_knots": 1}}))[0].startswith(
        "m.yaml: mpc.current_given: only used"
    )
    assert "use horizon_s: 60.5" in problems(minimal(mpc={"horizon_s": 60.3}))[0]
    ps = problems(minimal(contacts=[{"east_m": 0, "north_m": 0, "shape": "box"}]))
    assert [p.split(":")[1].strip() for p in ps] == ["contacts[0].length_m", "contacts[0].width_m"]
    (p,) = problems(minimal(contacts=[{"east_m": 0, "north_m": 0, "width_m": 3}]))
    assert p.startswith("m.yaml: contacts[0].width_m: only used with shape: box")
    (p,) = problems(minimal(planner={"min_depth_m": 6}))
    assert p.startswith("m.yaml: planner.min_depth_m:") and "7.1" in p


def test_duplicate_names_are_rejected():
    data = minimal()
    data["legs"].append(dict(data["legs"][0], name="L1"))
    (p,) = problems(data)
    assert p == (
        "m.yaml: legs[1].name: 'L1' is already the name of legs[0]; give each a different name"
    )


@pytest.mark.parametrize(
    ("text", "expect"),
    [
        ("", "the mission file is empty"),
        ("# only a comment\n", "the mission file is empty"),
        ("- 1\n- 2\n", "the top level must be a mapping"),
        ("just words\n", "the top level must be a mapping"),
        ("legs: [\n", "YAML error at line 2, column 1"),
        ("a: 1\na: 2\n", "YAML error at line 2, column 1: key 'a' is given twice"),
        ("a: {b: 1\n", "YAML error at line 2"),
    ],
)
def test_file_level_problems_are_one_line(text, expect):
    with pytest.raises(MissionError) as info:
        parse_mission(text, source="m.yaml")
    assert len(info.value.problems) == 1 and "\n" not in str(info.value)
    assert str(info.value).startswith("m.yaml: ") and expect in str(info.value)


def test_missing_mission_file_is_one_line(tmp_path):
    with pytest.raises(MissionError, match="mission file not found"):
        load_mission(tmp_path / "nope.yaml")


# ------------------------------------------------------------------------------- properties
@settings(deadline=None, max_examples=60)
@given(st.floats(min_value=0, max_value=360, exclude_max=True))
def test_any_heading_in_range_is_accepted(h):
    data = minimal()
    data["legs"][0]["heading_deg"] = h
    assert parse(data).legs[0].heading_rad == pytest.approx(math.radians(h))


@settings(deadline=None, max_examples=60)
@given(
    st.one_of(st.floats(min_value=360, max_value=1e6), st.floats(min_value=-1e6, max_value=-1e-6))
)
def test_headings_out_of_range_are_rejected_with_the_equivalent(h):
    data = minimal()
    data["start"]["heading_deg"] = h
    (p,) = problems(data)
    assert p.startswith("m.yaml: start.heading_deg: ") and "outside [0, 360)" in p
    suggested = float(p.split("use ")[1].split(" ")[0])
    assert 0 <= suggested <= 360 and math.isclose(
        math.cos(math.radians(suggested)), math.cos(math.radians(h)), abs_tol=1e-3
    )


@settings(deadline=None, max_examples=80)
@given(st.floats(min_value=1e-4, max_value=25.0), st.sampled_from(["sonar", "planner", "mpc"]))
def test_rates_up_to_the_base_rate_are_accepted(rate, section):
    # Whole periods or not: the scheduler runs fractional periods on the nearest later step.
    m = parse(minimal(**{section: {"rate_hz": rate}}))
    assert m.period_steps(getattr(m, section).rate_hz) == pytest.approx(1 / (rate * 0.04))


@settings(deadline=None, max_examples=40)
@given(st.floats(min_value=25.001, max_value=1e4), st.sampled_from(["sonar", "planner", "mpc"]))
def test_rates_faster_than_the_base_rate_are_rejected(rate, section):
    (p,) = problems(minimal(**{section: {"rate_hz": rate}}))
    assert p.startswith(f"m.yaml: {section}.rate_hz: ") and p.endswith("use at most 25")


def test_a_finer_base_step_allows_faster_rates():
    assert parse(minimal(base_step_s=0.01, sonar={"rate_hz": 100})).period_steps(100) == 1


@settings(deadline=None, max_examples=40)
@given(st.integers(min_value=-3, max_value=10))
def test_spline_degree_range(degree):
    data = minimal(guidance={"spline_degree": degree})
    if 1 <= degree <= 4:
        assert parse(data).guidance.spline_degree == degree
    else:
        (p,) = problems(data)
        assert p.startswith("m.yaml: guidance.spline_degree: ") and "out of range" in p


def test_empty_sections_mean_defaults_but_bare_words_yes_no_are_not_names():
    text = MINIMAL + "sonar:\ncontacts:\nuncharted_shoals:\n"
    m = parse_mission(text)
    assert m.sonar.range_m == 400 and m.contacts == [] and m.uncharted_shoals == []
    with pytest.raises(MissionError, match=r"legs\[0\]\.name: expected text, got false; write"):
        parse_mission(
            MINIMAL.replace("1500, heading_deg: 180}", "1500, heading_deg: 180, name: no}")
        )
    with pytest.raises(MissionError, match="vehicle.speed_knots: expected a number, got nothing"):
        parse_mission(MINIMAL.replace("{model: mtv}", "{model: mtv, speed_knots: }"))


def test_bundled_vehicle_names_ignore_case():
    assert parse_mission(MINIMAL.replace("model: mtv", "model: REMUS100")).vehicle.model == (
        "remus100"
    )


def test_a_mission_pickles_with_its_text_and_source(tmp_path):
    import pickle

    path = tmp_path / "m.yaml"
    path.write_text(MINIMAL)
    m = load_mission(path)
    again = pickle.loads(pickle.dumps(m))
    assert again == m and again.text == MINIMAL and again.source == str(path)
    assert m.model_copy(update={"seed": 5}).text == MINIMAL
