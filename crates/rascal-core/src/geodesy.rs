//! WGS84 geodesy: geodetic <-> ECEF <-> local ENU tangent plane at a datum.
//!
//! Formulas: ECEF from geodetic is exact; geodetic from ECEF uses Bowring's method with
//! two refinements (sub-millimetre anywhere near the surface); ENU is the standard
//! rotation of the ECEF offset by the datum's latitude and longitude.

/// WGS84 semi-major axis [m].
pub const WGS84_A: f64 = 6_378_137.0;
/// WGS84 flattening [-].
pub const WGS84_F: f64 = 1.0 / 298.257_223_563;
const E2: f64 = WGS84_F * (2.0 - WGS84_F);

/// A geodetic position: latitude and longitude [deg], ellipsoidal height [m].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Geodetic {
    pub lat_deg: f64,
    pub lon_deg: f64,
    pub alt_m: f64,
}

/// ECEF position [m].
pub fn geodetic_to_ecef(p: Geodetic) -> [f64; 3] {
    let (lat, lon) = (p.lat_deg.to_radians(), p.lon_deg.to_radians());
    let n = WGS84_A / (1.0 - E2 * lat.sin().powi(2)).sqrt();
    [
        (n + p.alt_m) * lat.cos() * lon.cos(),
        (n + p.alt_m) * lat.cos() * lon.sin(),
        (n * (1.0 - E2) + p.alt_m) * lat.sin(),
    ]
}

/// Geodetic position of an ECEF point [m].
pub fn ecef_to_geodetic(e: [f64; 3]) -> Geodetic {
    let [x, y, z] = e;
    let b = WGS84_A * (1.0 - WGS84_F);
    let ep2 = (WGS84_A * WGS84_A - b * b) / (b * b);
    let p = x.hypot(y);
    let lon = y.atan2(x);
    // Bowring's initial parametric latitude, then Newton-like refinement.
    let mut lat = (z * WGS84_A).atan2(p * b);
    let theta = lat;
    lat = (z + ep2 * b * theta.sin().powi(3)).atan2(p - E2 * WGS84_A * theta.cos().powi(3));
    for _ in 0..2 {
        let n = WGS84_A / (1.0 - E2 * lat.sin().powi(2)).sqrt();
        let h = if lat.cos().abs() > 1e-9 { p / lat.cos() - n } else { z.abs() - b };
        lat = (z / p.max(1e-12)).atan2(1.0 - E2 * n / (n + h));
        lat = lat.clamp(-std::f64::consts::FRAC_PI_2, std::f64::consts::FRAC_PI_2);
    }
    let n = WGS84_A / (1.0 - E2 * lat.sin().powi(2)).sqrt();
    let alt = if lat.cos().abs() > 1e-9 { p / lat.cos() - n } else { z.abs() - b };
    Geodetic { lat_deg: lat.to_degrees(), lon_deg: lon.to_degrees(), alt_m: alt }
}

/// A local east-north-up tangent plane at a datum.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EnuFrame {
    pub datum: Geodetic,
    origin: [f64; 3],
    /// Rows: east, north, up unit vectors in ECEF.
    axes: [[f64; 3]; 3],
}

impl EnuFrame {
    pub fn new(datum: Geodetic) -> Self {
        let (lat, lon) = (datum.lat_deg.to_radians(), datum.lon_deg.to_radians());
        let (sl, cl, so, co) = (lat.sin(), lat.cos(), lon.sin(), lon.cos());
        let axes = [[-so, co, 0.0], [-sl * co, -sl * so, cl], [cl * co, cl * so, sl]];
        Self { datum, origin: geodetic_to_ecef(datum), axes }
    }

    /// ENU coordinates [m] of a geodetic position.
    pub fn to_enu(&self, p: Geodetic) -> [f64; 3] {
        let e = geodetic_to_ecef(p);
        let d = [e[0] - self.origin[0], e[1] - self.origin[1], e[2] - self.origin[2]];
        self.axes.map(|a| a[0] * d[0] + a[1] * d[1] + a[2] * d[2])
    }

    /// Geodetic position of ENU coordinates [m].
    pub fn to_geodetic(&self, enu: [f64; 3]) -> Geodetic {
        let a = &self.axes;
        let e = std::array::from_fn(|i| self.origin[i] + a[0][i] * enu[0] + a[1][i] * enu[1] + a[2][i] * enu[2]);
        ecef_to_geodetic(e)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn enu_round_trips_at_the_rock_yard() {
        let frame = EnuFrame::new(Geodetic { lat_deg: 29.5648, lon_deg: -95.0813, alt_m: 10.0 });
        for enu in [[0.0, 0.0, 0.0], [100.0, -50.0, 2.0], [-3000.0, 2500.0, -20.0]] {
            let back = frame.to_enu(frame.to_geodetic(enu));
            for i in 0..3 {
                assert!((back[i] - enu[i]).abs() < 1e-6, "{enu:?} -> {back:?}");
            }
        }
        // One degree of latitude is about 110.8 km at 29.6 N.
        let north = frame.to_enu(Geodetic { lat_deg: 30.5648, lon_deg: -95.0813, alt_m: 10.0 });
        assert!((north[1] - 110_850.0).abs() < 200.0, "{north:?}");
    }
}
