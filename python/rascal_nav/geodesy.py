"""WGS84 geodesy in numpy (the same formulas as rascal-core's geodesy.rs): geodetic to
local ENU at a datum."""

import numpy as np

A = 6378137.0
F = 1 / 298.257223563
E2 = F * (2 - F)


def ecef(lat_deg, lon_deg, alt_m):
    lat, lon = np.radians(lat_deg), np.radians(lon_deg)
    n = A / np.sqrt(1 - E2 * np.sin(lat) ** 2)
    return np.stack(
        [
            (n + alt_m) * np.cos(lat) * np.cos(lon),
            (n + alt_m) * np.cos(lat) * np.sin(lon),
            (n * (1 - E2) + alt_m) * np.sin(lat),
        ],
        axis=-1,
    )


def enu_from_geodetic(lat_deg, lon_deg, alt_m, lat0, lon0, alt0):
    """(N, 3) east, north, up [m] of geodetic points relative to the datum."""
    d = ecef(np.asarray(lat_deg), np.asarray(lon_deg), np.asarray(alt_m)) - ecef(lat0, lon0, alt0)
    la, lo = np.radians(lat0), np.radians(lon0)
    east = np.array([-np.sin(lo), np.cos(lo), 0.0])
    north = np.array([-np.sin(la) * np.cos(lo), -np.sin(la) * np.sin(lo), np.cos(la)])
    up = np.array([np.cos(la) * np.cos(lo), np.cos(la) * np.sin(lo), np.sin(la)])
    return np.stack([d @ east, d @ north, d @ up], axis=-1)
