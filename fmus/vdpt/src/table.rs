//! Interpolation tables: piecewise-linear 1-D curves and bilinear 2-D maps, clamped at the edges.
//!
//! Every axis remembers the cell of its last lookup ([`LastCell`]) and tries it first: the model
//! looks the same tables up every 1 ms at slowly moving operating points, so the cell is nearly
//! always the one of the previous lookup. A remembered cell only spares the search: the cell
//! found is the same (the axes are strictly increasing, so exactly one cell holds `x`) and the
//! interpolation is the same arithmetic on the same operands, so results are bit-identical
//! whatever was looked up before.

use std::cell::Cell;

/// The cell index of an axis's last interior lookup: a search hint, never part of a table's
/// value (ignored by `PartialEq`), starting at 0.
#[derive(Debug, Clone, Default)]
struct LastCell(Cell<usize>);

/// A piecewise-linear curve y(x) over strictly increasing breakpoints, clamped outside.
#[derive(Debug, Clone)]
pub struct Curve {
    x: Vec<f64>,
    y: Vec<f64>,
    last: LastCell,
}

impl PartialEq for Curve {
    fn eq(&self, other: &Self) -> bool {
        self.x == other.x && self.y == other.y
    }
}

/// Why a table was rejected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TableError {
    #[error("needs at least 2 breakpoints, has {0}")]
    TooShort(usize),
    #[error("breakpoints and values differ in length ({0} vs {1})")]
    LengthMismatch(usize, usize),
    #[error("breakpoints must be strictly increasing (at index {0})")]
    NotIncreasing(usize),
    #[error("value at index {0} is not finite")]
    NotFinite(usize),
}

fn check_axis(x: &[f64]) -> Result<(), TableError> {
    if x.len() < 2 {
        return Err(TableError::TooShort(x.len()));
    }
    for (i, v) in x.iter().enumerate() {
        if !v.is_finite() {
            return Err(TableError::NotFinite(i));
        }
    }
    for i in 1..x.len() {
        if x[i] <= x[i - 1] {
            return Err(TableError::NotIncreasing(i));
        }
    }
    Ok(())
}

/// Index `i` and weight `w` such that `x` lies between `axis[i]` and `axis[i+1]` (clamped);
/// the cell `last` is tried first and updated.
#[inline(always)]
fn locate(axis: &[f64], x: f64, last: &LastCell) -> (usize, f64) {
    let n = axis.len();
    if x <= axis[0] {
        return (0, 0.0);
    }
    if x >= axis[n - 1] {
        return (n - 2, 1.0);
    }
    let hint = last.0.get();
    if let Some(&[a, b]) = axis.get(hint..hint + 2)
        && a <= x
        && x < b
    {
        return (hint, (x - a) / (b - a));
    }
    // partition_point: first index with axis[k] > x (k ≥ 1 here, as x > axis[0]).
    let i = axis.partition_point(|&a| a <= x) - 1;
    last.0.set(i);
    (i, (x - axis[i]) / (axis[i + 1] - axis[i]))
}

impl Curve {
    /// Builds a curve; breakpoints strictly increasing, all values finite.
    pub fn new(x: Vec<f64>, y: Vec<f64>) -> Result<Self, TableError> {
        check_axis(&x)?;
        if x.len() != y.len() {
            return Err(TableError::LengthMismatch(x.len(), y.len()));
        }
        if let Some(i) = y.iter().position(|v| !v.is_finite()) {
            return Err(TableError::NotFinite(i));
        }
        Ok(Self {
            x,
            y,
            last: LastCell::default(),
        })
    }

    /// Linear interpolation, clamped to the end values outside the breakpoints.
    #[inline(always)]
    pub fn eval(&self, x: f64) -> f64 {
        let (i, w) = locate(&self.x, x, &self.last);
        interpolate(&self.y, i, w)
    }

    pub fn x(&self) -> &[f64] {
        &self.x
    }

    pub fn y(&self) -> &[f64] {
        &self.y
    }
}

/// Two piecewise-linear curves y0(x), y1(x) over the same breakpoints, looked up together: one
/// search for both, each value the same as that of a [`Curve`] over the same points.
#[derive(Debug, Clone)]
pub struct CurvePair {
    x: Vec<f64>,
    y0: Vec<f64>,
    y1: Vec<f64>,
    last: LastCell,
}

impl PartialEq for CurvePair {
    fn eq(&self, other: &Self) -> bool {
        self.x == other.x && self.y0 == other.y0 && self.y1 == other.y1
    }
}

/// Linear interpolation of `y` in cell `i` at weight `w` (as [`Curve::eval`]).
#[inline(always)]
fn interpolate(y: &[f64], i: usize, w: f64) -> f64 {
    y[i] + w * (y[i + 1] - y[i])
}

impl CurvePair {
    /// Builds the pair; breakpoints strictly increasing, all values finite.
    pub fn new(x: Vec<f64>, y0: Vec<f64>, y1: Vec<f64>) -> Result<Self, TableError> {
        check_axis(&x)?;
        for y in [&y0, &y1] {
            if x.len() != y.len() {
                return Err(TableError::LengthMismatch(x.len(), y.len()));
            }
            if let Some(i) = y.iter().position(|v| !v.is_finite()) {
                return Err(TableError::NotFinite(i));
            }
        }
        Ok(Self {
            x,
            y0,
            y1,
            last: LastCell::default(),
        })
    }

    /// (y0(x), y1(x)), clamped to the end values outside the breakpoints.
    #[inline(always)]
    pub fn eval(&self, x: f64) -> (f64, f64) {
        let (i, w) = locate(&self.x, x, &self.last);
        (interpolate(&self.y0, i, w), interpolate(&self.y1, i, w))
    }

    /// y0(x) alone.
    #[inline(always)]
    pub fn eval0(&self, x: f64) -> f64 {
        let (i, w) = locate(&self.x, x, &self.last);
        interpolate(&self.y0, i, w)
    }

    /// y1(x) alone.
    #[inline(always)]
    pub fn eval1(&self, x: f64) -> f64 {
        let (i, w) = locate(&self.x, x, &self.last);
        interpolate(&self.y1, i, w)
    }

    pub fn x(&self) -> &[f64] {
        &self.x
    }

    pub fn y0(&self) -> &[f64] {
        &self.y0
    }

    pub fn y1(&self) -> &[f64] {
        &self.y1
    }
}

/// A map z(x, y) on a full rectangular grid, bilinear inside, clamped outside.
#[derive(Debug, Clone)]
pub struct Map2 {
    x: Vec<f64>,
    y: Vec<f64>,
    /// Row-major: `z[i * y.len() + j]` = z(x[i], y[j]).
    z: Vec<f64>,
    last_x: LastCell,
    last_y: LastCell,
}

impl PartialEq for Map2 {
    fn eq(&self, other: &Self) -> bool {
        self.x == other.x && self.y == other.y && self.z == other.z
    }
}

impl Map2 {
    /// Builds a map; `z` is row-major over `x` (rows) and `y` (columns).
    pub fn new(x: Vec<f64>, y: Vec<f64>, z: Vec<f64>) -> Result<Self, TableError> {
        check_axis(&x)?;
        check_axis(&y)?;
        if z.len() != x.len() * y.len() {
            return Err(TableError::LengthMismatch(x.len() * y.len(), z.len()));
        }
        if let Some(i) = z.iter().position(|v| !v.is_finite()) {
            return Err(TableError::NotFinite(i));
        }
        Ok(Self {
            x,
            y,
            z,
            last_x: LastCell::default(),
            last_y: LastCell::default(),
        })
    }

    /// Bilinear interpolation, clamped to the grid's edges.
    #[inline(always)]
    pub fn eval(&self, x: f64, y: f64) -> f64 {
        let (i, wx) = locate(&self.x, x, &self.last_x);
        let (j, wy) = locate(&self.y, y, &self.last_y);
        let ny = self.y.len();
        let z00 = self.z[i * ny + j];
        let z01 = self.z[i * ny + j + 1];
        let z10 = self.z[(i + 1) * ny + j];
        let z11 = self.z[(i + 1) * ny + j + 1];
        let a = z00 + wy * (z01 - z00);
        let b = z10 + wy * (z11 - z10);
        a + wx * (b - a)
    }

    pub fn x(&self) -> &[f64] {
        &self.x
    }

    pub fn y(&self) -> &[f64] {
        &self.y
    }

    pub fn z(&self) -> &[f64] {
        &self.z
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn curve_interpolates_and_clamps() {
        let c = Curve::new(vec![0.0, 1.0, 3.0], vec![0.0, 10.0, 30.0]).unwrap();
        assert_eq!(c.eval(0.5), 5.0);
        assert_eq!(c.eval(2.0), 20.0);
        assert_eq!(c.eval(-1.0), 0.0);
        assert_eq!(c.eval(5.0), 30.0);
    }

    #[test]
    fn curve_rejects_bad_axis() {
        assert_eq!(
            Curve::new(vec![0.0, 0.0], vec![1.0, 2.0]),
            Err(TableError::NotIncreasing(1))
        );
        assert_eq!(
            Curve::new(vec![0.0], vec![1.0]),
            Err(TableError::TooShort(1))
        );
        assert_eq!(
            Curve::new(vec![0.0, 1.0], vec![1.0]),
            Err(TableError::LengthMismatch(2, 1))
        );
    }

    /// The lookup without a remembered cell (binary search every time), as before the cells.
    fn reference(axis: &[f64], y: &[f64], x: f64) -> f64 {
        let n = axis.len();
        let (i, w) = if x <= axis[0] {
            (0, 0.0)
        } else if x >= axis[n - 1] {
            (n - 2, 1.0)
        } else {
            let i = axis.partition_point(|&a| a <= x) - 1;
            (i, (x - axis[i]) / (axis[i + 1] - axis[i]))
        };
        y[i] + w * (y[i + 1] - y[i])
    }

    #[test]
    fn pair_gives_the_bits_of_two_curves_whatever_was_looked_up_before() {
        let x = vec![0.0, 0.3, 0.7, 1.0];
        let (y0, y1) = (vec![2.0, 1.7, 1.1, 1.0], vec![9.1, 8.3, 5.2, 0.0]);
        let pair = CurvePair::new(x.clone(), y0.clone(), y1.clone()).unwrap();
        let (c0, c1) = (
            Curve::new(x.clone(), y0).unwrap(),
            Curve::new(x, y1).unwrap(),
        );
        // Jumps across cells and edges, repeats in one cell: every remembered cell is exercised.
        for &q in &[
            0.5, 0.51, 0.1, 0.95, -1.0, 0.7, 0.69, 1.0, 2.0, 0.3, 0.0, 0.55, 0.05,
        ] {
            let expected = reference(c0.x(), c0.y(), q);
            assert_eq!(c0.eval(q).to_bits(), expected.to_bits(), "at {q}");
            let (a, b) = pair.eval(q);
            assert_eq!(a.to_bits(), c0.eval(q).to_bits(), "y0 at {q}");
            assert_eq!(b.to_bits(), c1.eval(q).to_bits(), "y1 at {q}");
            assert_eq!(pair.eval0(q).to_bits(), a.to_bits());
            assert_eq!(pair.eval1(q).to_bits(), b.to_bits());
        }
        assert_eq!(
            CurvePair::new(vec![0.0, 1.0], vec![1.0, 2.0], vec![1.0]),
            Err(TableError::LengthMismatch(2, 1))
        );
    }

    #[test]
    fn map_is_bilinear_and_exact_on_nodes() {
        // z = 2x + 3y + xy is reproduced exactly by bilinear interpolation on any grid.
        let xs = vec![0.0, 1.0, 4.0];
        let ys = vec![-1.0, 2.0];
        let f = |x: f64, y: f64| 2.0 * x + 3.0 * y + x * y;
        let z: Vec<f64> = xs
            .iter()
            .flat_map(|&x| ys.iter().map(move |&y| f(x, y)))
            .collect();
        let m = Map2::new(xs, ys, z).unwrap();
        for &(x, y) in &[(0.0, -1.0), (0.3, 0.7), (2.5, 1.9), (4.0, 2.0)] {
            assert!((m.eval(x, y) - f(x, y)).abs() < 1e-12, "at ({x}, {y})");
        }
        // Clamped outside.
        assert!((m.eval(10.0, 5.0) - f(4.0, 2.0)).abs() < 1e-12);
        // The remembered cells change no bit: each lookup against the search without them
        // (along y in every row, then along x), on a map that is not bilinear across cells.
        let z: Vec<f64> = (0..6)
            .map(|k| f64::from(k * k % 5) + 0.1 * f64::from(k))
            .collect();
        let m = Map2::new(m.x().to_vec(), m.y().to_vec(), z).unwrap();
        for &(x, y) in &[
            (3.0, 1.0),
            (0.5, -0.5),
            (3.9, 1.99),
            (-2.0, 0.0),
            (1.0, 2.0),
            (0.99, 0.1),
        ] {
            let (xs, ys) = (m.x(), m.y());
            let along_y: Vec<f64> = m
                .z()
                .chunks(ys.len())
                .map(|row| reference(ys, row, y))
                .collect();
            let expected = reference(xs, &along_y, x);
            assert_eq!(m.eval(x, y).to_bits(), expected.to_bits(), "at ({x}, {y})");
        }
    }
}
