"""WGS-84 geodesy for the path manager (thesis section 2.2.5).

Plain ``math`` on scalars: the path manager calls these at 4-10 Hz and numpy on scalars
would cost more than the arithmetic. Heights are treated as heights above the WGS-84
ellipsoid; the missions here are small enough that the geoid offset is a constant that
cancels in every error the path manager computes.
"""
from __future__ import annotations

import math

# WGS-84 a, f, b and e² (thesis, after (2.3)), from the one constants module
from .units import WGS84_A_M as A_M, WGS84_B_M as B_M, WGS84_E2 as E2, WGS84_F as F  # noqa: E402
from .units import wrap_pi  # noqa: E402,F401  (re-exported: the path manager's angle wrap)

Vec3 = tuple[float, float, float]


def check_lat_lon(lat_deg: float, lon_deg: float, what: str = "position") -> None:
    """Raise ValueError unless latitude is in [−90, 90] and longitude in [−540, 540] deg."""
    if not (math.isfinite(lat_deg) and -90.0 <= lat_deg <= 90.0):
        raise ValueError(f"{what}: lat_deg must be a finite number in [-90, 90], got {lat_deg!r}")
    if not (math.isfinite(lon_deg) and -540.0 <= lon_deg <= 540.0):
        raise ValueError(f"{what}: lon_deg must be a finite number in [-540, 540], got {lon_deg!r}")


def geodetic_to_ecef(lat_deg: float, lon_deg: float, h_m: float = 0.0) -> Vec3:
    """ECEF position, m, of a geodetic point.

    With ``h_m = 0`` this is the thesis's (2.1): ``(a cos φr cos λ, a cos φr sin λ, b sin φr)``
    with the reduced latitude ``φr = atan(b/a tan φ)`` is exactly the surface point of
    geodetic latitude φ; the normal-radius form used here also takes a height.
    """
    lat = math.radians(lat_deg)
    lon = math.radians(lon_deg)
    sl, cl = math.sin(lat), math.cos(lat)
    rn = A_M / math.sqrt(1.0 - E2 * sl * sl)  # normal radius of curvature R_N, (2.3)
    return ((rn + h_m) * cl * math.cos(lon),
            (rn + h_m) * cl * math.sin(lon),
            (rn * (1.0 - E2) + h_m) * sl)


def ecef_to_geodetic(x_m: float, y_m: float, z_m: float) -> tuple[float, float, float]:
    """Geodetic latitude, longitude (deg) and ellipsoidal height (m) of an ECEF point.

    Bowring's starting latitude, then fixed-point iterations of
    ``φ = atan2(z, p (1 − e² N/(N + h)))`` with the height from the form
    ``h = p cos φ + z sin φ − a √(1 − e² sin² φ)``, which stays well conditioned at the poles.
    """
    p = math.hypot(x_m, y_m)
    lon = math.atan2(y_m, x_m)
    ep2 = E2 / (1.0 - E2)
    theta = math.atan2(z_m * A_M, p * B_M)
    lat = math.atan2(z_m + ep2 * B_M * math.sin(theta) ** 3,
                     p - E2 * A_M * math.cos(theta) ** 3)
    h = 0.0
    for _ in range(4):
        sl, cl = math.sin(lat), math.cos(lat)
        w = math.sqrt(1.0 - E2 * sl * sl)
        h = p * cl + z_m * sl - A_M * w
        rn = A_M / w
        lat = math.atan2(z_m, p * (1.0 - E2 * rn / (rn + h)))
    sl, cl = math.sin(lat), math.cos(lat)
    h = p * cl + z_m * sl - A_M * math.sqrt(1.0 - E2 * sl * sl)
    return math.degrees(lat), math.degrees(lon), h


def enu_basis(lat_deg: float, lon_deg: float) -> tuple[Vec3, Vec3, Vec3]:
    """Unit vectors (east, north, up) of the local tangent frame at a point, in ECEF."""
    lat = math.radians(lat_deg)
    lon = math.radians(lon_deg)
    sl, cl = math.sin(lat), math.cos(lat)
    so, co = math.sin(lon), math.cos(lon)
    return (-so, co, 0.0), (-sl * co, -sl * so, cl), (cl * co, cl * so, sl)


def geodetic_to_enu(lat_deg: float, lon_deg: float, h_m: float,
                    lat0_deg: float, lon0_deg: float, h0_m: float) -> Vec3:
    """(east, north, up), m, of a point in the tangent frame at (lat0, lon0, h0)."""
    x, y, z = geodetic_to_ecef(lat_deg, lon_deg, h_m)
    x0, y0, z0 = geodetic_to_ecef(lat0_deg, lon0_deg, h0_m)
    d = (x - x0, y - y0, z - z0)
    e, n, u = enu_basis(lat0_deg, lon0_deg)
    return dot(d, e), dot(d, n), dot(d, u)


def enu_to_geodetic(east_m: float, north_m: float, up_m: float,
                    lat0_deg: float, lon0_deg: float, h0_m: float) -> tuple[float, float, float]:
    """Geodetic (lat deg, lon deg, h m) of a point given in the tangent frame at (lat0, lon0, h0)."""
    x0, y0, z0 = geodetic_to_ecef(lat0_deg, lon0_deg, h0_m)
    e, n, u = enu_basis(lat0_deg, lon0_deg)
    return ecef_to_geodetic(x0 + east_m * e[0] + north_m * n[0] + up_m * u[0],
                            y0 + east_m * e[1] + north_m * n[1] + up_m * u[1],
                            z0 + east_m * e[2] + north_m * n[2] + up_m * u[2])


def dot(a: Vec3, b: Vec3) -> float:
    """Scalar product."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def cross(a: Vec3, b: Vec3) -> Vec3:
    """Vector product a × b."""
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def norm(a: Vec3) -> float:
    """Euclidean length."""
    return math.sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2])


def unit(a: Vec3) -> Vec3:
    """a / |a|; raises ValueError for a zero vector."""
    n = norm(a)
    if n == 0.0:
        raise ValueError("cannot normalise a zero vector")
    return (a[0] / n, a[1] / n, a[2] / n)



