"""WGS84 geodesy (rascal-core's, in Rust): geodetic <-> local ENU at a datum."""

import numpy as np

from rascal_nav import _core


def enu_from_geodetic(lat_deg, lon_deg, alt_m, lat0, lon0, alt0) -> np.ndarray:
    """(N, 3) east, north, up [m] of geodetic points relative to the datum."""
    as_1d = [np.ascontiguousarray(np.atleast_1d(v), dtype=float) for v in (lat_deg, lon_deg, alt_m)]
    return _core.geodetic_to_enu(*as_1d, (float(lat0), float(lon0), float(alt0)))


def geodetic_from_enu(enu, lat0, lon0, alt0) -> np.ndarray:
    """(N, 3) latitude [deg], longitude [deg], height [m] of ENU points [m]."""
    points = np.ascontiguousarray(np.atleast_2d(enu), dtype=float)
    return _core.enu_to_geodetic(points, (float(lat0), float(lon0), float(alt0)))
