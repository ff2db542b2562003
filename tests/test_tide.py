"""Harmonic tidal-current prediction (mtvsim.world.tide) against independent oracles.

Oracle 1: UTide's ``reconstruct`` (Codiga 2011; its own astronomy, Foreman's nodal and
satellite corrections) fed the Quonset Point constants. Oracle 2: the station's published
mean maximum flood/ebb speeds in the SHIO file.
"""

from __future__ import annotations

import datetime as dt

import numpy as np
import pytest

from mtvsim.core.errors import InputError
from mtvsim.world.tide import load_constituents, parse_utc, quonset_point

utide = pytest.importorskip("utide")

# NOAA names -> UTide names. NOAA's M1 (T - s + h + p - 90, 14.4967 deg/h) is UTide's NO1;
# NOAA's 2MK3 has the speed and V of UTide's MO3 (u and f differ by < 2 % and 1.4 deg here).
_UTIDE_NAME = {"LAM2": "LDA2", "RHO": "RHO1", "M1": "NO1", "2MK3": "MO3"}
TOL_KN = 0.01


def _utide_reconstruction(start: dt.datetime, t_s: np.ndarray) -> np.ndarray:
    from utide._ut_constants import ut_constants as uc
    from utide.utilities import Bunch

    st, c = quonset_point(), load_constituents()
    names = [n.strip() for n in uc.const.name]
    keep = [i for i in range(len(c.names)) if st.amplitude_kn[i] > 0]
    un = [_UTIDE_NAME.get(c.names[i], c.names[i]) for i in keep]
    lind = np.array([names.index(n) for n in un])
    # UTide's python datenum: days since 0000-12-31 (date.toordinal()).
    midnight = start.replace(hour=0, minute=0, second=0)
    t0 = start.date().toordinal() + (start - midnight).total_seconds() / 86400
    tnum = t0 + t_s / 86400.0
    opt = Bunch(twodim=False, nodsatlint=True, nodsatnone=False, gwchlint=False,
                gwchnone=False, notrend=True, prefilt=[], nodiagn=True)  # fmt: skip
    coef = Bunch(
        name=np.array(un),
        A=st.amplitude_kn[keep],
        g=st.epoch_deg[keep],
        mean=st.datum_kn,
        slope=0.0,
        aux=Bunch(reftime=t0, lat=st.lat_deg, frq=uc.const.freq[lind], lind=lind, opt=opt),
    )
    return utide.reconstruct(tnum, coef, epoch="python", verbose=False, min_SNR=0).h


def test_speeds_equal_utide_frequencies() -> None:
    from utide._ut_constants import ut_constants as uc

    names = [n.strip() for n in uc.const.name]
    c = load_constituents()
    theirs = np.array([uc.const.freq[names.index(_UTIDE_NAME.get(n, n))] * 360 for n in c.names])
    assert np.max(np.abs(c.speeds_deg_h() - theirs)) < 1e-5  # deg/h


@pytest.mark.parametrize(
    # node N near 0 (2006, 2025), near 180 (2015), in between (2030); various times of day
    "start",
    ["2006-03-20T00:00:00Z", "2015-07-04T06:30:00Z", "2026-06-01T12:00:00Z", "2030-11-15T21:10Z"],
)
def test_prediction_matches_utide_over_30_days(start: str) -> None:
    t0 = parse_utc(start)
    t = np.arange(0.0, 30 * 86400.0 + 1, 300.0)
    mine = quonset_point().predict(t0).along_flood_knots(t)
    err = np.abs(mine - _utide_reconstruction(t0, t))
    print(f"{start}: max |error| {err.max():.4f} kn, rms {np.sqrt(np.mean(err**2)):.4f} kn")
    assert err.max() < TOL_KN


def test_published_mean_maxima() -> None:
    """Mean of each flood's and each ebb's peak over a year is the station's MaxFloodSpd /
    MaxEbbSpd (0.3 / 0.4 kn). Those are published to 0.1 kn, so the tolerance is their
    rounding half-width, 0.05 kn."""
    st = quonset_point()
    t = np.arange(0.0, 365 * 86400.0, 120.0)
    v = st.predict(parse_utc("2026-01-01T00:00Z")).along_flood_knots(t)
    # each flood (ebb) is a run of positive (negative) speeds; take its extreme
    sign = np.sign(v)
    edges = np.flatnonzero(np.diff(sign) != 0) + 1
    runs = np.split(v, edges)[1:-1]  # drop the partial first and last runs
    floods = [r.max() for r in runs if r[0] > 0]
    ebbs = [-r.min() for r in runs if r[0] < 0]
    print(f"mean max flood {np.mean(floods):.3f} kn, mean max ebb {np.mean(ebbs):.3f} kn")
    assert len(floods) > 650 and len(ebbs) > 650  # ~705 semidiurnal cycles a year
    assert abs(np.mean(floods) - st.max_flood_kn) <= 0.05
    assert abs(np.mean(ebbs) - st.max_ebb_kn) <= 0.05


def test_station_constants_read_in_noaa_order() -> None:
    st, c = quonset_point(), load_constituents()
    assert c.names[:4] == ("M2", "S2", "N2", "K1") and c.names[-1] == "MS4" and len(c.names) == 37
    assert st.amplitude_kn[0] == pytest.approx(0.309) and st.epoch_deg[0] == pytest.approx(137.8)
    assert (st.flood_deg, st.ebb_deg, st.datum_kn) == (21.0, 200.0, -0.05)


def test_parse_utc() -> None:
    assert parse_utc("2026-06-01T12:00:00+02:00") == dt.datetime(2026, 6, 1, 10, tzinfo=dt.UTC)
    assert parse_utc("2026-06-01 12:00") == dt.datetime(2026, 6, 1, 12, tzinfo=dt.UTC)
    with pytest.raises(InputError, match=r"current.start_utc.*ISO 8601"):
        parse_utc("June 1st")
