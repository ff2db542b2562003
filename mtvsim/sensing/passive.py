"""Passive sonar: noisy bearings to the contacts it hears.

Frame: the map frame — ``east``/``north`` [m] from the map's south-west corner. A bearing is
a compass angle [rad], clockwise from north, from the vehicle to the contact's centre, in
``[-π, π)``.

A passive array hears a contact's radiated noise, not an echo: it gives a bearing but no
range. The contact's level after spreading loss is reduced to one range-dependent detection
probability per listen, a logistic in range (a sonar-equation model collapsed to its "50 %
range" and a spread):

    p_d(r) = 1 / (1 + exp((r − r50) / w))   for r <= range_m, else 0,

with ``r50 = p50_range_m`` and ``w = p_spread_m``. A contact is heard only with a clear line
of sight over the grid: sound does not pass through land (true depth NaN, or shallower than
``min_depth_m`` when that is set > 0) — the same exact grid traversal as the active sonar's,
from the vehicle to the contact centre's cell.

A heard contact's bearing carries white Gaussian noise of standard deviation
``bearing_sigma_rad``. Random draws come from the run's ``numpy.random.Generator`` in a fixed
order (per contact in the set's order: one uniform for detection if it is in range and in
view; then one normal for the bearing if heard), so runs are reproducible by seed. Contacts
out of range or out of view draw nothing.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from mtvsim.core.angles import wrap_pi
from mtvsim.core.errors import InputError
from mtvsim.sensing.sonar import GridLike, SonarTruth, line_of_sight, truth_blocked_mask

__all__ = [
    "PassiveBearing",
    "PassiveSonar",
    "PassiveSonarSettings",
    "detection_probability",
    "settings_from_spec",
]


@dataclass(frozen=True)
class PassiveSonarSettings:
    """Passive sonar settings (SI). The mission file's ``passive_sonar`` block maps onto these.

    Attributes
    ----------
    range_m : float
        Maximum passive detection range [m]; beyond it ``p_d = 0``.
    rate_hz : float
        Bearing rate [Hz]: the runner listens every ``1 / rate_hz`` seconds.
    bearing_sigma_rad : float
        Standard deviation of the bearing noise [rad], > 0.
    p50_range_m : float
        Range [m] at which a contact is heard with probability 0.5 per listen.
    p_spread_m : float
        Logistic spread [m]: ``p_d`` falls from 0.73 to 0.27 between ``r50 − w`` and ``r50 + w``.
    min_depth_m : float
        Water shallower than this [m] blocks sound as land does (0: only land blocks).
    """

    range_m: float = 6000.0
    rate_hz: float = 0.5
    bearing_sigma_rad: float = float(np.deg2rad(1.0))
    p50_range_m: float = 4000.0
    p_spread_m: float = 500.0
    min_depth_m: float = 0.0

    def __post_init__(self) -> None:
        checks = (
            ("range_m", self.range_m, "[m]"),
            ("rate_hz", self.rate_hz, "[Hz]"),
            ("bearing_sigma_rad", self.bearing_sigma_rad, "[rad]"),
            ("p50_range_m", self.p50_range_m, "[m]"),
            ("p_spread_m", self.p_spread_m, "[m]"),
        )
        for name, value, unit in checks:
            if not (np.isfinite(value) and value > 0):
                raise InputError(f"passive_sonar.{name}: {value} must be > 0 {unit}")
        if not np.isfinite(self.min_depth_m):
            raise InputError("passive_sonar.min_depth_m: must be finite [m]")

    @property
    def period_s(self) -> float:
        """Time between listens [s]."""
        return 1.0 / self.rate_hz

    @classmethod
    def from_spec(cls, spec) -> PassiveSonarSettings:
        """Settings from a mission file's ``passive_sonar`` section
        (``mtvsim.io.mission.PassiveSonarSection``: file units, SI properties)."""
        return settings_from_spec(cls, spec)


def settings_from_spec(cls, spec, prefix: str = ""):
    """A frozen settings dataclass ``cls`` from a mission-file section ``spec``: each field
    takes ``spec``'s attribute (or SI property) of the same name, or of ``prefix`` + the name,
    converted to the type of the field's default; a field ``spec`` has neither keeps its
    default. The one mapping from the mission schema's sections to the SI settings of the
    passive sonar and the TMA policy."""
    values = {}
    for f in fields(cls):
        for name in (f.name, prefix + f.name):
            if hasattr(spec, name):
                values[f.name] = type(f.default)(getattr(spec, name))
                break
    return cls(**values)


def detection_probability(range_m: float | np.ndarray, s: PassiveSonarSettings) -> np.ndarray:
    """Probability [-] of hearing a contact at ``range_m`` [m] in one listen (logistic in
    range around ``p50_range_m``, zero beyond ``range_m``)."""
    r = np.asarray(range_m, dtype=float)
    # exp overflows harmlessly to inf far beyond r50 (p = 0); clip keeps numpy quiet.
    z = np.clip((r - s.p50_range_m) / s.p_spread_m, -700.0, 700.0)
    p = 1.0 / (1.0 + np.exp(z))
    return np.where(r <= s.range_m, p, 0.0)


@dataclass(frozen=True)
class PassiveBearing:
    """One bearing to one contact.

    Attributes
    ----------
    t_s : float
        Time of the bearing [s].
    contact : str
        The contact's name (the passive array classifies by its noise signature, so bearings
        are associated to contacts; no data association problem is modelled).
    own_en : ndarray[2]
        Vehicle position ``(east, north)`` [m] when it listened (the navigator's estimate is
        what an onboard estimator should use; the runner passes whichever it is given).
    bearing_rad : float
        Measured compass bearing [rad] from the vehicle to the contact, in ``[-π, π)``.
    sigma_rad : float
        Standard deviation of its noise [rad].
    true_range_m : float
        Diagnostic truth for logs and tests; the onboard side must not use it.
    """

    t_s: float
    contact: str
    own_en: np.ndarray
    bearing_rad: float
    sigma_rad: float
    true_range_m: float


class PassiveSonar:
    """A passive sonar with the given settings; it owns no time and no state."""

    def __init__(self, settings: PassiveSonarSettings | None = None) -> None:
        self.settings = settings if settings is not None else PassiveSonarSettings()

    @property
    def period_s(self) -> float:
        """Time between listens [s]."""
        return self.settings.period_s

    def listen(
        self,
        position_en: np.ndarray,
        t_s: float,
        truth: SonarTruth,
        rng: np.random.Generator,
        *,
        own_estimate_en: np.ndarray | None = None,
    ) -> list[PassiveBearing]:
        """The bearings heard at time ``t_s`` [s] from the true position ``position_en`` [m].

        ``own_estimate_en`` [m] is the position stamped on each bearing (the navigator's
        estimate); default the true position.
        """
        s = self.settings
        p = np.asarray(position_en, dtype=float).copy()
        stamp = p if own_estimate_en is None else np.asarray(own_estimate_en, dtype=float).copy()
        contacts = list(truth.contacts)
        if not contacts:
            return []
        pos = truth.contacts.positions_en(t_s).reshape(-1, 2)
        d = pos - p
        r = np.hypot(d[:, 0], d[:, 1])
        visible = _in_view(truth, s.min_depth_m, p, pos)
        out: list[PassiveBearing] = []
        for i, c in enumerate(contacts):
            if not (r[i] <= s.range_m and visible[i]):
                continue
            if rng.random() >= float(detection_probability(r[i], s)):
                continue
            b = float(np.arctan2(d[i, 0], d[i, 1]) + s.bearing_sigma_rad * rng.standard_normal())
            out.append(
                PassiveBearing(
                    t_s=float(t_s),
                    contact=c.name,
                    own_en=stamp,
                    bearing_rad=float(wrap_pi(b)),
                    sigma_rad=s.bearing_sigma_rad,
                    true_range_m=float(r[i]),
                )
            )
        return out


def _in_view(
    truth: SonarTruth, min_depth_m: float, p: np.ndarray, targets_en: np.ndarray
) -> np.ndarray:
    """True per target where no land (or water shallower than ``min_depth_m``) lies on the
    segment from ``p`` to the target's cell; targets off the map are heard over open sea."""
    grid: GridLike = truth.grid
    c = float(grid.cell_m)
    ix = np.floor(targets_en[:, 0] / c).astype(np.int64)
    iy = np.floor(targets_en[:, 1] / c).astype(np.int64)
    on = (ix >= 0) & (ix < grid.nx) & (iy >= 0) & (iy < grid.ny)
    out = np.ones(targets_en.shape[0], dtype=bool)
    if np.any(on):
        occ = (
            truth_blocked_mask(truth.depth_m, min_depth_m)
            if min_depth_m > 0
            else np.isnan(truth.depth_m)
        )
        out[on] = line_of_sight(occ, p, c, ix[on], iy[on])
    return out
