//! numpy ⇄ Rust: validated argument conversion and result arrays.
//!
//! Arguments are taken as `PyReadonlyArray2<f64>` / `PyReadonlyArray1<f64>`;
//! anything else array-like (lists, float32 or integer arrays) goes through
//! `numpy.asarray(x, dtype=float64)` first. A wrong shape, a non-numeric
//! value or a NaN where it is not allowed raises the caller's exception class
//! with a message naming the argument.

use nalgebra::{Isometry3, Point3};
use numpy::prelude::*;
use numpy::{PyArray1, PyArray2, PyArrayDyn, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;

use crate::errors::Kind;

/// `numpy.asarray(obj, dtype=numpy.float64)` as an n-dimensional float64 array.
fn as_f64_array<'py>(
    obj: &Bound<'py, PyAny>,
    name: &str,
    kind: Kind,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let py = obj.py();
    let np = py.import("numpy")?;
    let arr = np
        .call_method1("asarray", (obj, np.getattr("float64")?))
        .map_err(|e| {
            kind.err(format!(
                "`{name}` cannot be converted to a float64 array: {}",
                e.value(py)
            ))
        })?;
    arr.cast_into::<PyArrayDyn<f64>>()
        .map_err(|_| kind.err(format!("`{name}` is not a numeric array")))
}

fn shape_text(shape: &[usize]) -> String {
    let parts: Vec<String> = shape.iter().map(|s| s.to_string()).collect();
    if parts.len() == 1 {
        format!("({},)", parts[0])
    } else {
        format!("({})", parts.join(", "))
    }
}

/// A float64 2-D array argument.
fn array2<'py>(
    obj: &Bound<'py, PyAny>,
    name: &str,
    expected: &str,
    kind: Kind,
) -> PyResult<PyReadonlyArray2<'py, f64>> {
    let a2 = match obj.cast::<PyArray2<f64>>() {
        Ok(a) => a.clone(),
        Err(_) => {
            let a = as_f64_array(obj, name, kind)?;
            if a.ndim() != 2 {
                return Err(kind.err(format!(
                    "`{name}` must have shape {expected}, got shape {}",
                    shape_text(a.shape())
                )));
            }
            a.cast_into::<PyArray2<f64>>()
                .map_err(|_| kind.err(format!("`{name}` must have shape {expected}")))?
        }
    };
    a2.try_readonly()
        .map_err(|e| kind.err(format!("`{name}` cannot be read: {e}")))
}

/// A float64 1-D array argument.
fn array1<'py>(
    obj: &Bound<'py, PyAny>,
    name: &str,
    expected: &str,
    kind: Kind,
) -> PyResult<PyReadonlyArray1<'py, f64>> {
    let a1 = match obj.cast::<PyArray1<f64>>() {
        Ok(a) => a.clone(),
        Err(_) => {
            let a = as_f64_array(obj, name, kind)?;
            if a.ndim() != 1 {
                return Err(kind.err(format!(
                    "`{name}` must have shape {expected}, got shape {}",
                    shape_text(a.shape())
                )));
            }
            a.cast_into::<PyArray1<f64>>()
                .map_err(|_| kind.err(format!("`{name}` must have shape {expected}")))?
        }
    };
    a1.try_readonly()
        .map_err(|e| kind.err(format!("`{name}` cannot be read: {e}")))
}

/// Whether non-finite coordinates are accepted.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(crate) enum NonFinite {
    /// Kept (the callee drops and counts them).
    Keep,
    /// Rejected with an error naming the first bad row.
    Reject,
}

/// An `(N, 3)` point array (N may be 0).
pub(crate) fn points(
    obj: &Bound<'_, PyAny>,
    name: &str,
    kind: Kind,
    nonfinite: NonFinite,
) -> PyResult<Vec<Point3<f64>>> {
    let ro = array2(obj, name, "(N, 3)", kind)?;
    let a = ro.as_array();
    if a.ncols() != 3 {
        return Err(kind.err(format!(
            "`{name}` must have shape (N, 3), got shape {}",
            shape_text(a.shape())
        )));
    }
    let mut out = Vec::with_capacity(a.nrows());
    for (i, r) in a.rows().into_iter().enumerate() {
        let p = Point3::new(r[0], r[1], r[2]);
        if nonfinite == NonFinite::Reject && !p.coords.iter().all(|v| v.is_finite()) {
            return Err(kind.err(format!(
                "`{name}` row {i} is not finite: [{}, {}, {}]",
                p.x, p.y, p.z
            )));
        }
        out.push(p);
    }
    Ok(out)
}

/// A timed trajectory as Python receives it: `(t, q, qd, qdd)`.
pub(crate) type Timed<'py> = (
    Bound<'py, numpy::PyArray1<f64>>,
    Bound<'py, numpy::PyArray2<f64>>,
    Bound<'py, numpy::PyArray2<f64>>,
    Bound<'py, numpy::PyArray2<f64>>,
);

/// `(t, q, qd, qdd)` arrays of `t.len()` samples of `dof` joints (row-major flats).
pub(crate) fn timed<'py>(
    py: Python<'py>,
    dof: usize,
    t: Vec<f64>,
    q: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
) -> PyResult<Timed<'py>> {
    let k = t.len();
    Ok((
        numpy::PyArray1::from_vec(py, t),
        matrix(py, k, dof, q)?,
        matrix(py, k, dof, qd)?,
        matrix(py, k, dof, qdd)?,
    ))
}

/// A `(K, dof)` array of joint vectors (K ≥ 2), each row finite.
pub(crate) fn joint_rows(
    obj: &Bound<'_, PyAny>,
    name: &str,
    dof: usize,
) -> PyResult<Vec<Vec<f64>>> {
    let kind = Kind::Planning;
    let ro = array2(obj, name, &format!("(K, {dof})"), kind)?;
    let a = ro.as_array();
    if a.ncols() != dof || a.nrows() < 2 {
        return Err(kind.err(format!(
            "`{name}` must have shape (K, {dof}) with K >= 2, got shape {}",
            shape_text(a.shape())
        )));
    }
    let mut out = Vec::with_capacity(a.nrows());
    for (i, r) in a.rows().into_iter().enumerate() {
        let q: Vec<f64> = r.iter().copied().collect();
        if let Some(j) = q.iter().position(|v| !v.is_finite()) {
            return Err(kind.err(format!(
                "`{name}` row {i} joint {j} is not finite: {}",
                q[j]
            )));
        }
        out.push(q);
    }
    Ok(out)
}

/// A finite 1-D vector; `len` checks its length.
pub(crate) fn vector(
    obj: &Bound<'_, PyAny>,
    name: &str,
    len: Option<usize>,
    kind: Kind,
) -> PyResult<Vec<f64>> {
    let expected = len.map_or("(n,)".to_string(), |n| format!("({n},)"));
    let ro = array1(obj, name, &expected, kind)?;
    let v: Vec<f64> = ro.as_array().iter().copied().collect();
    if let Some(n) = len {
        if v.len() != n {
            return Err(kind.err(format!(
                "`{name}` must have shape {expected}, got shape ({},)",
                v.len()
            )));
        }
    }
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        return Err(kind.err(format!("`{name}`[{i}] is not finite: {}", v[i])));
    }
    Ok(v)
}

/// A joint vector: 1-D, finite. Its length is checked by the model, whose
/// error says how many joints the chain has.
pub(crate) fn joints(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<f64>> {
    vector(obj, name, None, Kind::Kinematics)
}

/// A 3-vector.
pub(crate) fn vec3(obj: &Bound<'_, PyAny>, name: &str, kind: Kind) -> PyResult<[f64; 3]> {
    let v = vector(obj, name, Some(3), kind)?;
    Ok([v[0], v[1], v[2]])
}

/// A 4×4 homogeneous transform: finite, last row `0 0 0 1`, orthonormal
/// rotation with determinant +1 (tolerance 1e-6).
pub(crate) fn pose(obj: &Bound<'_, PyAny>, name: &str, kind: Kind) -> PyResult<Isometry3<f64>> {
    let ro = array2(obj, name, "(4, 4)", kind)?;
    let a = ro.as_array();
    if a.shape() != [4, 4] {
        return Err(kind.err(format!(
            "`{name}` must have shape (4, 4), got shape {}",
            shape_text(a.shape())
        )));
    }
    let mut m = [[0.0; 4]; 4];
    for (i, row) in m.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = a[[i, j]];
        }
    }
    goalgrasp::kinematics::frame::isometry_from_rows(&m)
        .map_err(|e| kind.err(format!("`{name}`: {e}")))
}

/// An isometry as a 4×4 array.
pub(crate) fn pose_array<'py>(
    py: Python<'py>,
    iso: &Isometry3<f64>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let m = iso.to_homogeneous();
    let mut flat = Vec::with_capacity(16);
    for i in 0..4 {
        for j in 0..4 {
            flat.push(m[(i, j)]);
        }
    }
    matrix(py, 4, 4, flat)
}

/// A `rows × cols` float64 array from row-major data.
pub(crate) fn matrix<'py>(
    py: Python<'py>,
    rows: usize,
    cols: usize,
    data: Vec<f64>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    PyArray1::from_vec(py, data).reshape([rows, cols])
}

/// Points as an `(N, 3)` array.
pub(crate) fn points_array<'py>(
    py: Python<'py>,
    pts: &[Point3<f64>],
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let flat: Vec<f64> = pts.iter().flat_map(|p| [p.x, p.y, p.z]).collect();
    matrix(py, pts.len(), 3, flat)
}
