"""Maneuvering trials against the paper's facts (vehicle-facts.md) and the CLI around them."""

from __future__ import annotations

import itertools
import json
import math

import numpy as np
import pytest
from click.testing import CliRunner

from mtvsim.cli.main import cli
from mtvsim.io.log import open_log
from mtvsim.sim import maneuvers as mn
from mtvsim.vehicle import IX, Vehicle

KNOT = 0.514444
DEPTH = 20 * 0.3048


@pytest.fixture(scope="module")
def remus():
    return Vehicle("remus100")


def test_cli_turn_mtv_5_knots(tmp_path):
    log = tmp_path / "turn.h5"
    png = tmp_path / "turn.png"
    res = CliRunner().invoke(
        cli,
        ["maneuver", "turn", "--vehicle", "mtv", "--speed-knots", "5", "--json",
         "--log", str(log), "--plot", str(png)],
    )  # fmt: skip
    assert res.exit_code == 0, res.output
    out = json.loads(res.output)
    assert 40.0 <= out["time_to_90deg_s"] <= 80.0  # "of the order of one minute"
    assert out["depth_error_max_m"] < 0.5  # holds 20 ft
    assert out["steady_yaw_rate_deg_s"] == pytest.approx(1.5, rel=0.01)
    assert out["steady_speed_knots"] == pytest.approx(5.0, rel=0.01)
    # circle of a steady turn: D = 2 U / r
    assert out["tactical_diameter_m"] == pytest.approx(2 * 5 * KNOT / math.radians(1.5), rel=0.05)
    assert "ESTIMATE" in out["label"]
    with open_log(log) as r:
        assert r.status == "complete" and r.attrs["kind"] == "maneuver"
        v = r.table("vehicle")
        assert r.units("vehicle", "yaw") == "rad"
        assert v["t"][0] == 0.0 and len(v["t"]) == len(v["north"])
    assert png.stat().st_size > 10_000


@pytest.mark.parametrize("knots", [5.0, 7.0])
def test_limited_turn_takes_about_a_minute(mtv, knots):
    r = mn.turn(mtv, knots * KNOT)
    assert 40.0 <= r.metrics["time_to_90deg_s"] <= 80.0  # the paper's "about a minute"
    assert r.metrics["hull_time_to_90deg_s"] < r.metrics["time_to_90deg_s"]
    assert r.metrics["autopilot_yaw_rate_limit_deg_s"] == pytest.approx(1.5)
    assert "minute" in r.metrics["autopilot_yaw_rate_limit_reason"]
    assert r.metrics["depth_error_max_m"] < 0.5


def test_hull_turn_is_faster_at_higher_speed(mtv):
    """The hull's hard-over time to 90° is a property of hull and speed: with a speed-
    independent turning circle (linear hull, forces ∝ U²) it falls about as 1/U."""
    t = [mn.hull_time_to_heading_change(mtv, kn * KNOT) for kn in (2.0, 2.5, 5.0, 10.0)]
    assert all(a > b for a, b in itertools.pairwise(t))
    assert t[1] / t[3] == pytest.approx(4.0, rel=0.15)
    # the autopilot's limit does not enter: the hull figure is below the limited one at 5 kn
    assert t[2] < 0.5 * math.pi / mtv.max_yaw_rate_rad_s


@pytest.mark.parametrize(("name", "knots"), [("mtv", 5.0), ("remus100", 4.86)])
def test_rudder_sign_sets_the_turn_and_rate_grows_with_rudder(name, knots):
    veh = Vehicle(name)
    rates = {}
    for deg in (-15.0, -5.0, 0.0, 5.0, 15.0):
        m = mn.turn(veh, knots * KNOT, rudder_rad=math.radians(deg), hull_figure=False).metrics
        rates[deg] = m["steady_yaw_rate_deg_s"]
        assert m["side"] == ("port" if deg < 0 else "starboard")
    assert abs(rates[0.0]) < 0.1  # fins at zero: straight
    for deg in (5.0, 15.0):
        assert rates[deg] > 0.1 and rates[-deg] < -0.1
    assert rates[15.0] > rates[5.0] and rates[-15.0] < rates[-5.0]
    assert rates[5.0] == pytest.approx(-rates[-5.0], rel=0.05)  # roll torque trimmed out


def test_remus_turning_diameters_near_fossens(remus):
    """Fossen's REMUS 100 at 1525 rpm: 81 / 49 / 37 m at 5 / 10 / 15° (issue 14); the same
    order from Prestero's coefficients with the Munk moment treated as Fossen does."""
    d = [
        mn.turn(remus, 4.86 * KNOT, rudder_rad=math.radians(a), hull_figure=False).metrics[
            "turning_diameter_m"
        ]
        for a in (5.0, 10.0, 15.0)
    ]
    assert d[0] > d[1] > d[2]
    for ours, fossen in zip(d, (81.0, 49.0, 37.0), strict=True):
        assert ours == pytest.approx(fossen, rel=0.25)


def test_zigzag_20_20_overshoots_small_on_the_stable_hull(mtv):
    r = mn.zigzag(mtv, 5 * KNOT, math.radians(20), math.radians(20))
    assert 0 < r.metrics["first_overshoot_deg"] < 10.0


def _unstable_copy(tmp_path):
    import yaml

    from mtvsim.vehicle.coefficients import _resolve

    data = yaml.safe_load(_resolve("remus100").read_text(encoding="utf-8"))
    assert data["munk_moment_fraction"] == 0.0
    data["munk_moment_fraction"] = 1.0  # Prestero's totals, the full potential-flow Munk moment
    p = tmp_path / "remus_unstable.yaml"
    p.write_text(yaml.safe_dump(data), encoding="utf-8")
    return p


def _sway_yaw_eigenvalues(veh: Vehicle, speed: float) -> np.ndarray:
    """Eigenvalues of the linearised sway-yaw dynamics, fins fixed (numpy reference model)."""
    x0 = veh.initial_state(0.0, 0.0, DEPTH, 0.0, speed)
    u = np.concatenate([x0[IX.cmd_fin_top : IX.cmd_fin_port + 1], [x0[IX.prop_rps]]])
    idx = [IX.v, IX.r]
    f0 = veh.derivatives(0.0, x0, u)
    J = np.empty((2, 2))
    for j, k in enumerate(idx):
        x = x0.copy()
        x[k] += 1e-6
        J[:, j] = (veh.derivatives(0.0, x, u)[idx] - f0[idx]) / 1e-6
    return np.linalg.eigvals(J)


def test_spiral_finds_the_loop_only_on_the_unstable_hull(tmp_path, remus):
    unstable = Vehicle(str(_unstable_copy(tmp_path)))
    # oracle: the linearised sway-yaw eigenvalues (independent of the spiral's bookkeeping)
    assert np.max(_sway_yaw_eigenvalues(unstable, 2.5).real) > 0.5
    assert np.max(_sway_yaw_eigenvalues(remus, 2.5).real) < -0.5
    bad = mn.spiral(unstable, 2.5, hold_s=30.0, reverse=False).metrics
    good = mn.spiral(remus, 2.5, hold_s=30.0, reverse=False).metrics
    assert bad["hysteresis_width_deg"] >= 2.0
    assert good["hysteresis_width_deg"] == 0.0
    r = dict(zip(zip(good["rudder_deg"], good["sweep"], strict=True), good["yaw_rate_deg_s"],
                 strict=True))  # fmt: skip
    assert abs(r[(0.0, "down")]) < 0.1 and abs(r[(0.0, "up")]) < 0.1
    # unstable: at zero rudder it keeps turning the way it came from
    rb = dict(zip(zip(bad["rudder_deg"], bad["sweep"], strict=True), bad["yaw_rate_deg_s"],
                  strict=True))  # fmt: skip
    assert rb[(0.0, "down")] > 5.0 and rb[(0.0, "up")] < -5.0


def test_cli_spiral_json_keys(tmp_path):
    res = CliRunner().invoke(
        cli,
        ["maneuver", "spiral", "--vehicle", "remus100", "--speed-knots", "4.86", "--hold-s",
         "20", "--step-deg", "7.5", "--json", "--log", str(tmp_path / "sp.h5")],
    )  # fmt: skip
    assert res.exit_code == 0, res.output
    out = json.loads(res.output)
    for key in ("rudder_deg", "yaw_rate_deg_s", "hysteresis_width_deg", "reverse_rudder_deg"):
        assert key in out
    assert len(out["rudder_deg"]) == len(out["yaw_rate_deg_s"])
    # the reverse spiral of a stable hull: rudder grows with the yaw rate held
    assert np.all(np.diff(out["reverse_rudder_deg"]) > 0)


@pytest.mark.parametrize("rudder", ["-5", "0"])
def test_cli_turn_accepts_port_and_zero_rudder(tmp_path, rudder):
    res = CliRunner().invoke(
        cli,
        ["maneuver", "turn", "--vehicle", "remus100", "--speed-knots", "4.86", "--rudder-deg",
         rudder, "--json", "--log", str(tmp_path / "t.h5")],
    )  # fmt: skip
    assert res.exit_code == 0, res.output
    out = json.loads(res.output)
    assert (
        (out["steady_yaw_rate_deg_s"] < -1.0)
        if rudder == "-5"
        else (abs(out["steady_yaw_rate_deg_s"]) < 0.1)
    )
    assert out["hull_time_to_90deg_s"] > 0


def test_buoyant_vehicle_floats_at_the_surface(remus):
    """REMUS is 9 N buoyant: with the propeller stopped it rises and floats at z = 0."""
    assert remus.params.buoyancy_n > remus.params.weight_n
    x0 = remus.initial_state(0.0, 0.0, DEPTH, 0.0, 2.3)
    X = remus.simulate(x0, [0.0, 2.3, DEPTH], None, 0.04, 25 * 240, prop_rps_override=0.0)
    assert X[:, IX.down].min() >= 0.0
    t_surf = np.argmax(X[:, IX.down] <= 0.0) * 0.04
    assert 0 < t_surf < 120.0
    tail = X[-25 * 30 :]
    assert np.all(tail[:, IX.down] == 0.0)
    v_ned = np.array([remus.velocity_ned(x) for x in tail[::25]])
    assert np.all(np.abs(v_ned[:, 2]) < 1e-2)  # resting there, not bouncing


@pytest.mark.parametrize("knots", [2.0, 7.0])
def test_service_speeds_reachable_within_rpm_limits(mtv, knots):
    U = knots * KNOT
    x0 = mtv.initial_state(0, 0, DEPTH, 0, U)
    X = mtv.simulate(x0, [0.0, U, DEPTH], None, 0.04, 25 * 120)
    assert X[-1, IX.u] == pytest.approx(U, rel=0.005)
    assert X[:, IX.prop_rps].max() < 0.9 * mtv.params.propeller.max_rps


def test_full_rpm_exceeds_the_service_range(mtv):
    r = mn.speed_at_rpm(mtv, mtv.params.propeller.max_rps * 60)
    assert r.metrics["steady_speed_knots"] > 7.0
    assert abs(r.metrics["residual_accel_mps2"]) < 1e-3


def test_remus_speed_at_1525_rpm_thrust_equals_drag(remus):
    """Allen et al.'s whole-vehicle drag with their propeller fit and Fossen's thrust deduction:
    the field's 2.5 m/s at 1525 rpm. Oracle: the steady thrust = drag quadratic."""
    r = mn.speed_at_rpm(remus, 1525.0)
    p = remus.params.propeller
    n = 1525.0 / 60.0
    xuu = -remus.params.sets[0].coef["Xuu"]
    b = -p.TnVa * p.wake_factor * n
    u = (-b + math.sqrt(b * b + 4 * xuu * p.Tnn * n * n)) / (2 * xuu)
    assert r.metrics["steady_speed_mps"] == pytest.approx(u, rel=0.01)
    assert r.metrics["steady_speed_mps"] == pytest.approx(2.5, rel=0.05)  # Allen et al. (2000)


def test_remus_speed_grows_near_linearly_with_rpm(remus):
    rpm = np.array([500.0, 1000.0, 1525.0])
    u = np.array([mn.speed_at_rpm(remus, r).metrics["steady_speed_mps"] for r in rpm])
    assert np.all(np.diff(u) > 0)
    # n-squared thrust against u-squared drag: u proportional to n (Fossen: 0.83 / 1.67 / 2.55)
    np.testing.assert_allclose(u / rpm, u[-1] / rpm[-1], rtol=0.12)


def test_zigzag_overshoots_and_period(mtv):
    r = mn.zigzag(mtv, 5 * KNOT)
    ov = r.metrics["overshoot_deg"]
    assert len(ov) >= 4 and all(o > 0 for o in ov)
    assert r.metrics["period_s"] > 0
    assert r.metrics["depth_error_max_m"] < 0.5
    # rudder alternates sign at each switch
    assert np.all(np.isin(np.round(np.degrees(r.rudder_rad), 9), [-10.0, 10.0]))


def test_yaw_rate_step_for_the_mpc_fit(mtv):
    step = math.radians(1.0)
    r = mn.yaw_rate_step(mtv, 5 * KNOT, step, 60.0)
    n = len(r.t)
    assert n == 1501 and r.t[0] == 0.0
    for arr in (r.r_cmd, r.r, r.psi, r.u):
        assert arr.shape == (n,)
    assert r.r[0] == pytest.approx(0.0, abs=1e-9)
    assert r.r[-1] == pytest.approx(step, rel=0.01)
    assert 0 < r.metrics["rise_time_s"] < 10.0
    assert r.metrics["overshoot_pct"] < 50.0
    # heading integrates the yaw rate
    assert r.psi[-1] == pytest.approx(np.trapezoid(r.r, r.t), rel=1e-3)
    # steps above the limit are clipped and say so
    big = mn.yaw_rate_step(mtv, 5 * KNOT, 1.0, 5.0)
    assert big.r_cmd[0] == pytest.approx(mtv.max_yaw_rate_rad_s)


def test_cli_step_exports_csv_and_speed_json(tmp_path):
    csv_path = tmp_path / "step.csv"
    res = CliRunner().invoke(
        cli,
        ["maneuver", "step", "--vehicle", "mtv", "--speed-knots", "5", "--duration-s", "20",
         "--csv", str(csv_path), "--json", "--log", str(tmp_path / "s.h5")],
    )  # fmt: skip
    assert res.exit_code == 0, res.output
    data = np.loadtxt(csv_path, delimiter=",", skiprows=1)
    assert data.shape == (501, 5)
    res = CliRunner().invoke(
        cli,
        ["maneuver", "speed", "--vehicle", "remus100", "--rpm", "1525", "--json",
         "--log", str(tmp_path / "sp.h5")],
    )  # fmt: skip
    assert res.exit_code == 0, res.output
    assert json.loads(res.output)["steady_speed_mps"] == pytest.approx(2.5, rel=0.05)


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (["turn", "--vehicle", "sub", "--speed-knots", "5"], "unknown vehicle"),
        (["turn", "--vehicle", "mtv", "--speed-knots", "-5"], "must be positive"),
        (["turn", "--vehicle", "mtv", "--speed-knots", "30"], "outside"),
        (["speed", "--vehicle", "mtv", "--rpm", "9000"], "exceeds"),
        (["turn", "--speed-knots", "5", "--rudder-deg", "5", "--yaw-rate-deg-s", "1"], "not both"),
    ],
)
def test_cli_bad_values_exit_2_with_one_line(tmp_path, args, words):
    res = CliRunner().invoke(cli, ["maneuver", *args, "--log", str(tmp_path / "x.h5")])
    assert res.exit_code == 2
    lines = [ln for ln in res.output.splitlines() if ln.strip()]
    assert len(lines) == 1 and words in lines[0]


@pytest.mark.parametrize(
    ("name", "knots"), [("mtv", 2.5), ("mtv", 5.0), ("mtv", 10.0), ("remus100", 4.0)]
)
def test_fins_fixed_hull_is_directionally_stable_at_every_speed_set(name, knots):
    veh = Vehicle(name)
    ev = _sway_yaw_eigenvalues(veh, knots * KNOT)
    assert np.max(ev.real) < 0.0


def test_maneuver_log_marks_the_surfaced_rows(remus, tmp_path):
    x0 = remus.initial_state(0.0, 0.0, 1.0, 0.0, 2.3)
    X = remus.simulate(x0, [0.0, 2.3, 1.0], None, 0.04, 25 * 60, prop_rps_override=0.0)
    S = np.vstack([x0[None, :], X])
    t = np.arange(len(S)) * 0.04
    res = mn.ManeuverResult(
        "speed", remus.name, remus.label, t, S, np.zeros((len(S), 3)), np.full(len(S), np.nan)
    )
    path = mn.write_maneuver_log(res, tmp_path / "float.h5")
    with open_log(path) as r:
        v = r.table("vehicle")
    assert v["surfaced"][0] == 0.0 and v["surfaced"][-1] == 1.0
    np.testing.assert_array_equal(v["surfaced"] == 1.0, v["down"] <= 0.0)
