"""Harmonic prediction of a tidal current station (NOAA SHIO constants).

A NOAA tidal-current station's harmonic constants give the current along its flood axis as

    v(t) = datum + Σ_i f_i H_i cos(ω_i (t − t0) + (V0 + u)_i − κ'_i)

with ``H`` the amplitudes [kn], ``κ'`` the Greenwich epochs [deg] (phase lags on UT), ``ω`` the
constituent speeds [deg/h], ``f`` and ``u`` the nodal factor and phase for the moon's node
(18.6-year cycle) and ``V0`` the equilibrium argument at ``t0``. Speeds, ``V0``, ``f`` and
``u`` follow Schureman (1958), *Manual of Harmonic Analysis and Prediction of Tides*, US C&GS
Special Publication 98: the mean longitudes ``s, h, p, N, p1`` of his Table 1 in Julian
centuries from 1899-12-31 12:00 UT, the orbit quantities ``I, ν, ξ, ν', 2ν'', Q, R`` of his
eqs. 191–224, and the V/u/f of every constituent from ``data/tide_constituents.csv`` (his
Table 2, in NOAA's standard constituent order — the order of a SHIO file's ``H``/``kPrime``).

As NOAA's predictions (and GNOME's ``ShioTimeValue``), ``f`` and ``u`` are held constant over
a prediction (here: evaluated at ``t0``; they change by < 0.1 % per month) and ``V0`` is for
``t0``. UTC is used for UT (ΔT ≈ 70 s moves the moon by 0.01°).

Sign: positive = flood (toward ``flood_deg``), negative = ebb. The station's ebb direction
(``ebb_deg``) need not be exactly opposite; a :class:`~mtvsim.world.current` pattern scaled by
the signed speed (as GNOME's ``CatsMover``) uses the flood axis only.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from datetime import UTC, datetime
from importlib import resources
from pathlib import Path

import numpy as np

from mtvsim.core.errors import InputError
from mtvsim.core.units import knots_to_mps
from mtvsim.core.utc import parse_utc

__all__ = [
    "Constituents",
    "HarmonicStation",
    "TidePrediction",
    "astronomical_arguments",
    "load_constituents",
    "parse_utc",
    "quonset_point",
]

_J1900 = datetime(1899, 12, 31, 12, 0, tzinfo=UTC)
"""Schureman's epoch: Greenwich mean noon, 1899 December 31."""

# Rates of the mean longitudes [deg per Julian century] (Schureman Table 1, linear terms),
# and of the mean solar hour angle T [deg/h].
_RATE_T_DEG_H = 15.0
_OMEGA_DEG = 23.452  # obliquity of the ecliptic (Schureman's ω for 1900; −0.013°/century)
_I_MOON_DEG = 5.145  # inclination of the moon's orbit to the ecliptic (Schureman's i)


@dataclass(frozen=True)
class AstronomicalArguments:
    """Schureman's mean longitudes [deg] at one instant and their rates [deg/h].

    ``T`` is the mean solar hour angle (180° at 0 h UT), ``s`` the moon's, ``h`` the sun's,
    ``p`` the lunar perigee's, ``N`` the moon's ascending node's and ``p1`` the solar perigee's
    mean longitude.
    """

    T: float
    s: float
    h: float
    p: float
    N: float
    p1: float
    rates: tuple[float, float, float, float, float]
    """Rates of ``(T, s, h, p, p1)`` [deg/h]."""


def astronomical_arguments(when: datetime) -> AstronomicalArguments:
    """Mean longitudes at ``when`` (aware UTC) from Schureman's Table 1 polynomials."""
    days = (when - _J1900).total_seconds() / 86400.0
    c = days / 36525.0  # Julian centuries
    s = 270.437422 + 481267.892 * c + 0.002525 * c * c
    h = 279.696678 + 36000.768925 * c + 0.000303 * c * c
    p = 334.328019 + 4069.032206 * c - 0.010344 * c * c
    n = 259.182533 - 1934.142397 * c + 0.002106 * c * c
    p1 = 281.220833 + 1.719175 * c + 0.000453 * c * c
    hours_of_day = (when - when.replace(hour=0, minute=0, second=0, microsecond=0)).total_seconds()
    t = 180.0 + _RATE_T_DEG_H * hours_of_day / 3600.0
    per_h = 1.0 / (36525.0 * 24.0)
    rates = (
        _RATE_T_DEG_H,
        481267.892 * per_h,
        36000.768925 * per_h,
        4069.032206 * per_h,
        1.719175 * per_h,
    )
    return AstronomicalArguments(t, s, h, p, n, p1, rates)


def _orbit_terms(n_deg: float, p_deg: float) -> dict[str, float]:
    """Schureman's ``I, ν, ξ, ν', 2ν'', Q, R`` [deg] and basic nodal factors for node ``N``."""
    r = math.radians
    n, w, i = r(n_deg), r(_OMEGA_DEG), r(_I_MOON_DEG)
    cos_i = math.cos(i) * math.cos(w) - math.sin(i) * math.sin(w) * math.cos(n)
    inc = math.acos(cos_i)
    # Napier's analogies in the spherical triangle node–equinox–intersection (Schureman 191–193).
    t_half = math.tan(n / 2.0)
    a = math.atan(math.cos((w - i) / 2.0) / math.cos((w + i) / 2.0) * t_half)
    b = math.atan(math.sin((w - i) / 2.0) / math.sin((w + i) / 2.0) * t_half)
    # Unwrap to N/2's branch: both half-sums lie on the same side as N/2.
    a += math.pi * round((n / 2.0 - a) / math.pi)
    b += math.pi * round((n / 2.0 - b) / math.pi)
    xi = n - a - b
    nu = a - b
    s2i = math.sin(2 * inc)
    nup = math.atan2(s2i * math.sin(nu), s2i * math.cos(nu) + 0.3347)
    si2 = math.sin(inc) ** 2
    nupp2 = math.atan2(si2 * math.sin(2 * nu), si2 * math.cos(2 * nu) + 0.0727)
    pp = r(p_deg) - xi  # P = p − ξ
    half = inc / 2.0
    # M1 (Schureman 197, 203): Q and 1/Qa.
    q = math.atan2((5 * math.cos(inc) - 1) * math.sin(pp), (7 * math.cos(inc) + 1) * math.cos(pp))
    inv_qa = math.sqrt(
        0.25
        + 1.5 * math.cos(inc) * math.cos(2 * pp) / math.cos(half) ** 2
        + 2.25 * math.cos(inc) ** 2 / math.cos(half) ** 4
    )
    # L2 (Schureman 213–215): R and 1/Ra.
    th2 = math.tan(half) ** 2
    rr = math.atan2(math.sin(2 * pp), 1.0 / (6.0 * th2) - math.cos(2 * pp))
    inv_ra = math.sqrt(1.0 - 12.0 * th2 * math.cos(2 * pp) + 36.0 * th2 * th2)
    f_m2 = math.cos(half) ** 4 / 0.9154
    f_o1 = math.sin(inc) * math.cos(half) ** 2 / 0.3800
    factors = {
        "M2": f_m2,
        "O1": f_o1,
        "K1": math.sqrt(0.8965 * s2i**2 + 0.6001 * s2i * math.cos(nu) + 0.1006),
        "K2": math.sqrt(19.0444 * si2**2 + 2.7702 * si2 * math.cos(2 * nu) + 0.0981),
        "J1": s2i / 0.7214,
        "OO1": math.sin(inc) * math.sin(half) ** 2 / 0.0164,
        "MM": (2.0 / 3.0 - si2) / 0.5021,
        "MF": si2 / 0.1578,
        "M1": f_o1 * inv_qa,
        "L2": f_m2 * inv_ra,
    }
    d = math.degrees
    return {
        "xi": d(xi),
        "nu": d(nu),
        "nup": d(nup),
        "nupp": d(nupp2),
        "Q": d(q),
        "R": d(rr),
        "factors": factors,  # type: ignore[dict-item]
    }


@dataclass(frozen=True)
class Constituents:
    """The constituent table: names, Doodson-like V coefficients, u coefficients, f formulas."""

    names: tuple[str, ...]
    v_coef: np.ndarray  # (n, 5) multiples of T, s, h, p, p1
    v_phase_deg: np.ndarray  # (n,)
    u_coef: np.ndarray  # (n, 6) multiples of xi, nu, nu', 2nu'', Q, R
    f_expr: tuple[str, ...]

    def speeds_deg_h(self) -> np.ndarray:
        """Constituent speeds [deg/h]."""
        return self.v_coef @ np.array(astronomical_arguments(_J1900).rates)

    def nodal(self, when: datetime) -> tuple[np.ndarray, np.ndarray]:
        """Nodal factors ``f`` and equilibrium arguments ``V0 + u`` [deg] at ``when``."""
        a = astronomical_arguments(when)
        o = _orbit_terms(a.N, a.p)
        fac: dict[str, float] = o["factors"]  # type: ignore[assignment]
        v0 = self.v_coef @ np.array([a.T, a.s, a.h, a.p, a.p1]) + self.v_phase_deg
        u = self.u_coef @ np.array([o["xi"], o["nu"], o["nup"], o["nupp"], o["Q"], o["R"]])
        f = np.array([_product(e, fac) for e in self.f_expr])
        return f, np.mod(v0 + u, 360.0)


def _product(expr: str, factors: dict[str, float]) -> float:
    """Value of ``M2^2*K1``-style products of basic nodal factors (``1`` for none)."""
    if expr.strip() == "1":
        return 1.0
    out = 1.0
    for term in expr.split("*"):
        name, _, power = term.partition("^")
        out *= factors[name.strip()] ** (float(power) if power else 1.0)
    return out


def load_constituents(path: Path | None = None) -> Constituents:
    """Read the constituent table (default: the bundled ``tide_constituents.csv``)."""
    if path is None:
        text = resources.files("mtvsim.world").joinpath("data/tide_constituents.csv").read_text()
    else:
        text = Path(path).read_text()
    rows = list(csv.DictReader(line for line in text.splitlines() if not line.startswith("#")))
    num = lambda keys: np.array([[float(r[k]) for k in keys] for r in rows])  # noqa: E731
    return Constituents(
        names=tuple(r["name"] for r in rows),
        v_coef=num(("T", "s", "h", "p", "p1")),
        v_phase_deg=num(("phase_deg",))[:, 0],
        u_coef=num(("xi", "nu", "nup", "nupp", "Q", "R")),
        f_expr=tuple(r["f"] for r in rows),
    )


@dataclass(frozen=True)
class HarmonicStation:
    """A NOAA tidal-current station's harmonic constants (a SHIO ``Type=C`` file).

    Attributes
    ----------
    amplitude_kn, epoch_deg : ndarray
        ``H`` [kn] and Greenwich epochs ``κ'`` [deg], in the constituent table's order.
    datum_kn : float
        Mean (non-tidal) current along the flood axis [kn].
    flood_deg, ebb_deg : float
        Compass directions of flood and ebb [deg].
    """

    name: str
    lat_deg: float
    lon_deg: float
    datum_kn: float
    flood_deg: float
    ebb_deg: float
    amplitude_kn: np.ndarray
    epoch_deg: np.ndarray
    max_flood_kn: float | None = None
    max_ebb_kn: float | None = None

    @classmethod
    def from_shio(cls, text: str, n_constituents: int, where: str = "SHIO file") -> HarmonicStation:
        """Parse a SHIO file's text (``[StationInfo]``, ``[Constituents]``, ``[Offset]``)."""
        kv: dict[str, str] = {}
        for line in text.splitlines():
            key, eq, value = line.partition("=")
            if eq:
                kv[key.strip()] = value.strip()
        try:
            if kv.get("Type", "C").upper() != "C":
                raise InputError(f"{where}: Type={kv['Type']} is not a current station (C)")
            h = np.array([float(x) for x in kv["H"].split()])
            k = np.array([float(x) for x in kv["kPrime"].split()])
            if len(h) < n_constituents or len(k) < n_constituents:
                raise InputError(f"{where}: fewer than {n_constituents} H/kPrime values")

            def first(key: str) -> float | None:
                return float(kv[key].split()[0]) if key in kv else None

            return cls(
                name=kv.get("Name", "?"),
                lat_deg=float(kv["Latitude"]),
                lon_deg=float(kv["Longitude"]),
                datum_kn=float(kv.get("DatumControls.datum", "0")),
                flood_deg=float(kv["DatumControls.FDir"]),
                ebb_deg=float(kv["DatumControls.EDir"]),
                # trailing values past the table are padding (zeros)
                amplitude_kn=h[:n_constituents],
                epoch_deg=k[:n_constituents],
                max_flood_kn=first("MaxFloodSpd"),
                max_ebb_kn=first("MaxEbbSpd"),
            )
        except (KeyError, ValueError) as exc:
            raise InputError(f"{where}: not a readable SHIO current station ({exc})") from None

    def predict(self, start: datetime, constituents: Constituents | None = None) -> TidePrediction:
        """The prediction from ``start`` (aware UTC), nodal terms evaluated at ``start``."""
        c = constituents or load_constituents()
        f, vu = c.nodal(start)
        return TidePrediction(
            station=self,
            start=start,
            names=c.names,
            speed_deg_h=c.speeds_deg_h(),
            f=f,
            vu_deg=vu,
        )


@dataclass(frozen=True)
class TidePrediction:
    """A station's prediction from ``start``: evaluate at seconds after ``start``."""

    station: HarmonicStation
    start: datetime
    names: tuple[str, ...]
    speed_deg_h: np.ndarray
    f: np.ndarray
    vu_deg: np.ndarray

    def __post_init__(self) -> None:
        st = self.station
        # per-call constants: amplitude f·H [kn], speed [rad/s], phase (V0 + u − κ') [rad]
        object.__setattr__(self, "_fh", self.f * st.amplitude_kn)
        object.__setattr__(self, "_w", np.radians(self.speed_deg_h) / 3600.0)
        object.__setattr__(self, "_ph", np.radians(self.vu_deg - st.epoch_deg))

    def along_flood_knots(self, t_s: float | np.ndarray) -> np.ndarray | float:
        """Signed current along the flood axis [kn] at ``t_s`` [s] after ``start`` (flood +)."""
        if np.ndim(t_s) == 0:  # the dynamics' per-step call
            return float(self.station.datum_kn + self._fh @ np.cos(self._w * t_s + self._ph))
        st = self.station
        t_h = np.asarray(t_s, dtype=float)[..., None] / 3600.0
        phase = np.radians(self.speed_deg_h * t_h + self.vu_deg - st.epoch_deg)
        v = st.datum_kn + np.sum(self.f * st.amplitude_kn * np.cos(phase), axis=-1)
        return float(v) if v.ndim == 0 else v

    def along_flood_mps(self, t_s: float | np.ndarray) -> np.ndarray | float:
        """Signed current along the flood axis [m/s] at ``t_s`` [s] after ``start``."""
        return knots_to_mps(self.along_flood_knots(t_s))


def quonset_point() -> HarmonicStation:
    """The bundled Quonset Point station (NOAA, from GNOME's Narragansett Bay location file)."""
    text = resources.files("mtvsim.world").joinpath("data/quonset_point_shio.txt").read_text()
    return HarmonicStation.from_shio(text, len(load_constituents().names), "quonset_point_shio")
