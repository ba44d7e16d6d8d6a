use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1};
use pyo3::prelude::*;
use rascal_core::{EnuFrame, Geodetic};

/// geodetic_to_enu(lat_deg, lon_deg, alt_m, datum) -> (N, 3) east, north, up [m].
#[pyfunction]
pub fn geodetic_to_enu<'py>(
    py: Python<'py>,
    lat_deg: PyReadonlyArray1<'py, f64>,
    lon_deg: PyReadonlyArray1<'py, f64>,
    alt_m: PyReadonlyArray1<'py, f64>,
    datum: (f64, f64, f64),
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let (lat, lon, alt) = (lat_deg.as_array(), lon_deg.as_array(), alt_m.as_array());
    if lat.len() != lon.len() || lat.len() != alt.len() {
        return Err(pyo3::exceptions::PyValueError::new_err("lat, lon and alt must have one length"));
    }
    let frame = EnuFrame::new(Geodetic { lat_deg: datum.0, lon_deg: datum.1, alt_m: datum.2 });
    let out: Vec<f64> = (0..lat.len())
        .flat_map(|i| frame.to_enu(Geodetic { lat_deg: lat[i], lon_deg: lon[i], alt_m: alt[i] }))
        .collect();
    PyArray1::from_vec(py, out).reshape([lat.len(), 3])
}

/// enu_to_geodetic(enu (N, 3), datum) -> (N, 3) lat [deg], lon [deg], alt [m].
#[pyfunction]
pub fn enu_to_geodetic<'py>(
    py: Python<'py>,
    enu: numpy::PyReadonlyArray2<'py, f64>,
    datum: (f64, f64, f64),
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let enu = enu.as_array();
    if enu.ncols() != 3 {
        return Err(pyo3::exceptions::PyValueError::new_err("enu must be N x 3"));
    }
    let frame = EnuFrame::new(Geodetic { lat_deg: datum.0, lon_deg: datum.1, alt_m: datum.2 });
    let out: Vec<f64> = enu
        .rows()
        .into_iter()
        .flat_map(|r| {
            let g = frame.to_geodetic([r[0], r[1], r[2]]);
            [g.lat_deg, g.lon_deg, g.alt_m]
        })
        .collect();
    PyArray1::from_vec(py, out).reshape([enu.nrows(), 3])
}
