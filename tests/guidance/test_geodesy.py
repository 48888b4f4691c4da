"""WGS-84 conversions against pymap3d (an independent implementation)."""
import math
import random

import pymap3d as pm
import pytest

from guidance import geodesy as geo

#: Agreement with pymap3d, m: both are closed forms or converge to floating-point noise;
#: 1 mm is far above that noise and far below anything guidance could notice.
POS_TOL_M = 1e-3


def _points(n=300, seed=4):
    rng = random.Random(seed)
    pts = [(rng.uniform(-90, 90), rng.uniform(-180, 180), rng.uniform(-200, 8000)) for _ in range(n)]
    pts += [(90.0, 0.0, 500.0), (-90.0, 45.0, 0.0), (89.9999, 179.9999, 100.0), (0.0, -180.0, 0.0)]
    return pts


@pytest.mark.parametrize("lat,lon,h", _points())
def test_ecef_matches_pymap3d_and_round_trips(lat, lon, h):
    x = geo.geodetic_to_ecef(lat, lon, h)
    ref = pm.geodetic2ecef(lat, lon, h)
    assert max(abs(a - b) for a, b in zip(x, ref)) < POS_TOL_M
    lat2, lon2, h2 = geo.ecef_to_geodetic(*x)
    assert abs(h2 - h) < POS_TOL_M
    # latitude/longitude compared as surface distances (longitude is undefined at a pole)
    assert abs(lat2 - lat) * 111e3 < POS_TOL_M
    assert abs(geo.wrap_pi(math.radians(lon2 - lon))) * 6.4e6 * math.cos(math.radians(lat)) < POS_TOL_M


@pytest.mark.parametrize("lat0,lon0", [(45.0, 7.0), (89.5, -30.0), (-33.9, 179.95), (0.0, 0.0)])
def test_enu_matches_pymap3d(lat0, lon0):
    for e, n, u in [(1000.0, 2000.0, 50.0), (-7000.0, 3000.0, -20.0), (15000.0, -15000.0, 300.0)]:
        lat, lon, h = geo.enu_to_geodetic(e, n, u, lat0, lon0, 500.0)
        rlat, rlon, rh = pm.enu2geodetic(e, n, u, lat0, lon0, 500.0)
        assert abs(lat - rlat) * 111e3 < POS_TOL_M and abs(h - rh) < POS_TOL_M
        back = geo.geodetic_to_enu(lat, lon, h, lat0, lon0, 500.0)
        assert max(abs(a - b) for a, b in zip(back, (e, n, u))) < POS_TOL_M


def test_wrap_pi_and_bad_input():
    assert geo.wrap_pi(3 * math.pi) == pytest.approx(math.pi)
    assert geo.wrap_pi(-math.pi) == pytest.approx(math.pi)
    assert geo.wrap_pi(0.1 - 2 * math.pi) == pytest.approx(0.1)
    with pytest.raises(ValueError, match="lat_deg"):
        geo.check_lat_lon(91.0, 0.0)
    with pytest.raises(ValueError, match="lon_deg"):
        geo.check_lat_lon(0.0, math.nan)
