//! The vehicle-specific fuel table `F(v, a)` [g/s]: the paper's "pre-loaded vehicle-specific
//! lookup table" (Sec. I), measured on the vehicle FMU by `multicruise calibrate`.
//!
//! A rectangular grid over speed [m/s] × acceleration [m/s²], bilinear interpolation between
//! grid points, clamped at the grid edges. Road grade enters as an equivalent acceleration
//! `a + g·sin θ` (the grade force `m·g·sin θ` loads the powertrain like `m·a`).
//!
//! # CSV contract
//! ```text
//! # comment lines start with '#'
//! speed_mps,accel_mps2,fuel_rate_gps
//! 0,-4,0.0
//! ...
//! ```
//! Blank lines and `#` comment lines are ignored anywhere; the first other line is the header,
//! exactly these three names. Rows may come in any order but must form a full rectangular grid
//! (every speed with every acceleration, each once), with at least two distinct speeds and two
//! distinct accelerations. Speeds and fuel rates must be finite and ≥ 0, accelerations finite.

use crate::grid_index::{IndexCap, floor_index};
use crate::params::GRAVITY_MPS2;
use thiserror::Error;

/// The CSV header line of the contract.
pub const CSV_HEADER: &str = "speed_mps,accel_mps2,fuel_rate_gps";

/// Errors building or parsing a fuel table. Line numbers are 1-based lines of the CSV text.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum FuelTableError {
    /// No header line before the end of the text.
    #[error("fuel table: no header line; expected `{CSV_HEADER}` as the first non-comment line")]
    MissingHeader,
    /// The header is not the contract's.
    #[error("fuel table line {line}: header is `{found}`, expected `{CSV_HEADER}`")]
    BadHeader {
        /// Line number.
        line: usize,
        /// The line as found.
        found: String,
    },
    /// A row without exactly three fields.
    #[error("fuel table line {line}: {found} field(s), expected 3 ({CSV_HEADER})")]
    FieldCount {
        /// Line number.
        line: usize,
        /// Number of fields found.
        found: usize,
    },
    /// A field that is not a number.
    #[error("fuel table line {line}: {field} = `{text}` is not a number")]
    NotANumber {
        /// Line number.
        line: usize,
        /// Column name.
        field: &'static str,
        /// The text found.
        text: String,
    },
    /// A NaN or infinite field.
    #[error("fuel table line {line}: {field} = {value} is not finite")]
    NonFinite {
        /// Line number (0 when built from arrays).
        line: usize,
        /// Column name.
        field: &'static str,
        /// The value.
        value: f64,
    },
    /// A negative speed or fuel rate.
    #[error("fuel table line {line}: {field} = {value} is negative; it must be ≥ 0")]
    Negative {
        /// Line number (0 when built from arrays).
        line: usize,
        /// Column name.
        field: &'static str,
        /// The value.
        value: f64,
    },
    /// The same grid point twice.
    #[error(
        "fuel table line {line}: grid point (speed {speed_mps} m/s, accel {accel_mps2} m/s²) \
         already given on line {first_line}"
    )]
    Duplicate {
        /// Line of the repetition.
        line: usize,
        /// Line of the first occurrence.
        first_line: usize,
        /// Speed [m/s].
        speed_mps: f64,
        /// Acceleration [m/s²].
        accel_mps2: f64,
    },
    /// A grid point with no row.
    #[error(
        "fuel table: grid point (speed {speed_mps} m/s, accel {accel_mps2} m/s²) is missing; \
         rows must form a full grid of {speeds} speeds × {accels} accelerations"
    )]
    MissingPoint {
        /// Speed [m/s].
        speed_mps: f64,
        /// Acceleration [m/s²].
        accel_mps2: f64,
        /// Distinct speeds found.
        speeds: usize,
        /// Distinct accelerations found.
        accels: usize,
    },
    /// Fewer than two distinct values on an axis.
    #[error("fuel table: {found} distinct {axis} value(s); at least 2 are needed")]
    TooFewPoints {
        /// `speed_mps` or `accel_mps2`.
        axis: &'static str,
        /// Distinct values found.
        found: usize,
    },
    /// Axis values not strictly increasing (array constructor).
    #[error("fuel table: {axis} values must be strictly increasing (index {index})")]
    NotIncreasing {
        /// Axis name.
        axis: &'static str,
        /// First offending index.
        index: usize,
    },
    /// Rate array of the wrong length (array constructor).
    #[error("fuel table: {found} fuel rates for a {speeds} × {accels} grid")]
    SizeMismatch {
        /// Rates given.
        found: usize,
        /// Speeds.
        speeds: usize,
        /// Accelerations.
        accels: usize,
    },
}

/// One grid axis with a fast path for uniform spacing.
#[derive(Debug, Clone, PartialEq)]
struct Axis {
    values: Vec<f64>,
    /// First value.
    first: f64,
    /// `1 / step` when the axis is uniformly spaced (within 1e-9 relative), else 0.
    inv_step: f64,
    /// Last value.
    last: f64,
    /// `n − 1` as f64.
    last_index: f64,
    /// The last cell's index `n − 2`.
    last_cell: IndexCap,
}

impl Axis {
    fn new(values: Vec<f64>) -> Self {
        let n = values.len();
        let step = (values[n - 1] - values[0]) / (n - 1) as f64;
        let uniform = values
            .windows(2)
            .all(|w| ((w[1] - w[0]) - step).abs() <= 1e-9 * step.abs().max(1.0));
        Self {
            first: values[0],
            last: values[n - 1],
            inv_step: if uniform { 1.0 / step } else { 0.0 },
            last_index: (n - 1) as f64,
            last_cell: IndexCap::new(n - 2),
            values,
        }
    }

    /// Cell index `i` and fraction `f ∈ [0, 1]` with `x ≈ v[i]·(1−f) + v[i+1]·f`, clamped.
    #[inline(always)]
    fn locate(&self, x: f64) -> (usize, f64) {
        if self.inv_step > 0.0 {
            // Uniform grid: no search, no division; `max` maps NaN to 0.
            let u_raw = (x - self.first) * self.inv_step;
            let u = u_raw.max(0.0).min(self.last_index);
            // The cell `min(⌊u⌋, n − 2)`: `⌊clamp(u_raw, 0, n − 2)⌋` (n − 2 is an integer), by
            // one conversion (`grid_index`); `f64::from` of the `u32` is `i as f64`.
            let i = floor_index(u_raw, self.last_cell);
            (i as usize, u - f64::from(i))
        } else {
            self.locate_search(x)
        }
    }

    // Cold and out of line: in the summations' loops the uniform grid is the path taken, and
    // a call there on the hot path made the register allocator spill around it every sample.
    #[cold]
    #[inline(never)]
    fn locate_search(&self, x: f64) -> (usize, f64) {
        let v = &self.values;
        let n = v.len();
        if x.is_nan() || x <= v[0] {
            return (0, 0.0);
        }
        if x >= v[n - 1] {
            return (n - 2, 1.0);
        }
        let i = v.partition_point(|&g| g <= x).saturating_sub(1).min(n - 2);
        (i, ((x - v[i]) / (v[i + 1] - v[i])).clamp(0.0, 1.0))
    }
}

/// A speed located on a [`FuelTable`]'s speed axis ([`FuelTable::speed_cell`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpeedCell {
    /// `i_speed · n_accels`.
    row: usize,
    /// Fraction within the speed cell [-].
    fraction: f64,
}

/// The grid cells a box of [`FuelTable::bilinear_minorant`] covers: the cell at its centre
/// (whose bilinear patch the minorant lowers) and the cells of its lowest and highest speed and
/// acceleration (whose corners it is lowered against).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MinorantCells {
    /// Speed and acceleration cell of the box's centre.
    centre: [u32; 2],
    /// Speed cells of `v_lo` and `v_hi`.
    speed: [u32; 2],
    /// Acceleration cells of `a_lo` and `a_hi`.
    accel: [u32; 2],
}

impl MinorantCells {
    /// A slot in `[0, 2^bits)` by a multiplicative hash of the cells (for a direct-mapped
    /// cache; `1 ≤ bits ≤ 32`).
    pub fn slot(&self, bits: u32) -> usize {
        // The cells in pairs, each pair one 64-bit word, three multiplications (the slot only
        // spreads boxes over the cache: a lookup compares every cell).
        let pair = |a: u32, b: u32| u64::from(a) | (u64::from(b) << 32);
        let h = pair(self.centre[0], self.centre[1]).wrapping_mul(0x9e37_79b9_7f4a_7c15)
            ^ pair(self.speed[0], self.speed[1]).wrapping_mul(0xc2b2_ae3d_27d4_eb4f)
            ^ pair(self.accel[0], self.accel[1]).wrapping_mul(0x1656_67b1_9e37_79f9);
        (h.wrapping_mul(0x9e37_79b9_7f4a_7c15) >> (64 - bits)) as usize
    }
}

/// Fuel rate `F(v, a)` [g/s] on a rectangular grid.
#[derive(Debug, Clone, PartialEq)]
pub struct FuelTable {
    speeds: Axis,
    accels: Axis,
    /// Row-major: `rates[i_speed * n_accels + j_accel]` [g/s].
    rates_gps: Vec<f64>,
    /// Lowest of `rates_gps` [g/s], computed once at construction (the planner's lower bounds
    /// ask for it per candidate).
    min_rate_gps: f64,
}

impl FuelTable {
    /// Builds a table from strictly increasing axes and row-major rates
    /// (`rates_gps[i_speed * accels.len() + j_accel]`).
    pub fn new(
        speeds_mps: Vec<f64>,
        accels_mps2: Vec<f64>,
        rates_gps: Vec<f64>,
    ) -> Result<Self, FuelTableError> {
        for (axis, values) in [("speed_mps", &speeds_mps), ("accel_mps2", &accels_mps2)] {
            if values.len() < 2 {
                return Err(FuelTableError::TooFewPoints {
                    axis,
                    found: values.len(),
                });
            }
            for &x in values.iter() {
                if !x.is_finite() {
                    return Err(FuelTableError::NonFinite {
                        line: 0,
                        field: axis,
                        value: x,
                    });
                }
            }
            if let Some(index) = values.windows(2).position(|w| w[1] <= w[0]) {
                return Err(FuelTableError::NotIncreasing {
                    axis,
                    index: index + 1,
                });
            }
        }
        if speeds_mps[0] < 0.0 {
            return Err(FuelTableError::Negative {
                line: 0,
                field: "speed_mps",
                value: speeds_mps[0],
            });
        }
        if rates_gps.len() != speeds_mps.len() * accels_mps2.len() {
            return Err(FuelTableError::SizeMismatch {
                found: rates_gps.len(),
                speeds: speeds_mps.len(),
                accels: accels_mps2.len(),
            });
        }
        for &r in &rates_gps {
            if !r.is_finite() {
                return Err(FuelTableError::NonFinite {
                    line: 0,
                    field: "fuel_rate_gps",
                    value: r,
                });
            }
            if r < 0.0 {
                return Err(FuelTableError::Negative {
                    line: 0,
                    field: "fuel_rate_gps",
                    value: r,
                });
            }
        }
        Ok(Self {
            speeds: Axis::new(speeds_mps),
            accels: Axis::new(accels_mps2),
            min_rate_gps: rates_gps.iter().copied().fold(f64::INFINITY, f64::min),
            rates_gps,
        })
    }

    /// Builds a table by evaluating `f(v [m/s], a [m/s²]) -> g/s` on the grid.
    pub fn from_fn(
        speeds_mps: Vec<f64>,
        accels_mps2: Vec<f64>,
        f: impl Fn(f64, f64) -> f64,
    ) -> Result<Self, FuelTableError> {
        let rates = speeds_mps
            .iter()
            .flat_map(|&v| accels_mps2.iter().map(move |&a| (v, a)))
            .map(|(v, a)| f(v, a))
            .collect();
        Self::new(speeds_mps, accels_mps2, rates)
    }

    /// Parses the CSV contract (see the module docs).
    pub fn from_csv_str(text: &str) -> Result<Self, FuelTableError> {
        let mut rows: Vec<(usize, f64, f64, f64)> = Vec::new();
        let mut header_seen = false;
        for (idx, raw) in text.lines().enumerate() {
            let line_no = idx + 1;
            let line = raw.trim();
            if line.is_empty() || line.starts_with('#') {
                continue;
            }
            if !header_seen {
                let names: Vec<&str> = line.split(',').map(str::trim).collect();
                if names != ["speed_mps", "accel_mps2", "fuel_rate_gps"] {
                    return Err(FuelTableError::BadHeader {
                        line: line_no,
                        found: line.to_owned(),
                    });
                }
                header_seen = true;
                continue;
            }
            let fields: Vec<&str> = line.split(',').map(str::trim).collect();
            if fields.len() != 3 {
                return Err(FuelTableError::FieldCount {
                    line: line_no,
                    found: fields.len(),
                });
            }
            let mut vals = [0.0; 3];
            for (k, name) in ["speed_mps", "accel_mps2", "fuel_rate_gps"]
                .into_iter()
                .enumerate()
            {
                let x: f64 = fields[k].parse().map_err(|_| FuelTableError::NotANumber {
                    line: line_no,
                    field: name,
                    text: fields[k].to_owned(),
                })?;
                if !x.is_finite() {
                    return Err(FuelTableError::NonFinite {
                        line: line_no,
                        field: name,
                        value: x,
                    });
                }
                if x < 0.0 && k != 1 {
                    return Err(FuelTableError::Negative {
                        line: line_no,
                        field: name,
                        value: x,
                    });
                }
                vals[k] = x;
            }
            rows.push((line_no, vals[0], vals[1], vals[2]));
        }
        if !header_seen {
            return Err(FuelTableError::MissingHeader);
        }
        let axis = |sel: fn(&(usize, f64, f64, f64)) -> f64| {
            let mut v: Vec<f64> = rows.iter().map(sel).collect();
            v.sort_by(f64::total_cmp);
            v.dedup();
            v
        };
        let speeds = axis(|r| r.1);
        let accels = axis(|r| r.2);
        for (name, a) in [("speed_mps", &speeds), ("accel_mps2", &accels)] {
            if a.len() < 2 {
                return Err(FuelTableError::TooFewPoints {
                    axis: name,
                    found: a.len(),
                });
            }
        }
        let (ns, na) = (speeds.len(), accels.len());
        // Line of the row that filled each grid point (0 = not yet filled).
        let mut filled = vec![0usize; ns * na];
        let mut rates = vec![0.0; ns * na];
        for &(line, v, a, r) in &rows {
            // Exact lookups: the axes were built from these very values.
            let i = speeds.partition_point(|&x| x < v);
            let j = accels.partition_point(|&x| x < a);
            let k = i * na + j;
            if filled[k] != 0 {
                return Err(FuelTableError::Duplicate {
                    line,
                    first_line: filled[k],
                    speed_mps: v,
                    accel_mps2: a,
                });
            }
            filled[k] = line;
            rates[k] = r;
        }
        if let Some(k) = filled.iter().position(|&l| l == 0) {
            return Err(FuelTableError::MissingPoint {
                speed_mps: speeds[k / na],
                accel_mps2: accels[k % na],
                speeds: ns,
                accels: na,
            });
        }
        Self::new(speeds, accels, rates)
    }

    /// Writes the CSV contract; `from_csv_str(to_csv())` gives back an equal table (Rust's
    /// float formatting round-trips exactly).
    pub fn to_csv(&self) -> String {
        let mut out = String::with_capacity(32 * self.rates_gps.len() + 128);
        out.push_str("# MultiCruise fuel table: fuel rate F(v, a) [g/s] over speed [m/s] x acceleration [m/s^2]\n");
        out.push_str("# bilinear interpolation, clamped at the grid edges; grade enters as a + g*sin(theta)\n");
        out.push_str(CSV_HEADER);
        out.push('\n');
        let na = self.accels.values.len();
        for (i, v) in self.speeds.values.iter().enumerate() {
            for (j, a) in self.accels.values.iter().enumerate() {
                out.push_str(&format!("{v},{a},{}\n", self.rates_gps[i * na + j]));
            }
        }
        out
    }

    /// Fuel rate [g/s] at speed `v` [m/s] and acceleration `a` [m/s²]: bilinear, clamped at
    /// the grid edges.
    #[inline(always)]
    pub fn rate_gps(&self, speed_mps: f64, accel_mps2: f64) -> f64 {
        self.rate_in_cell_gps(self.speed_cell(speed_mps), accel_mps2)
    }

    /// Where speed `v` [m/s] lies on the speed axis, for several lookups at the same speed
    /// ([`FuelTable::rate_in_cell_gps`]; the result is bit for bit that of `rate_gps`).
    #[inline(always)]
    pub fn speed_cell(&self, speed_mps: f64) -> SpeedCell {
        let (i, fv) = self.speeds.locate(speed_mps);
        SpeedCell {
            row: i * self.accels.values.len(),
            fraction: fv,
        }
    }

    /// `rate_gps(v, a)` [g/s] for the speed of `cell`.
    #[inline(always)]
    pub fn rate_in_cell_gps(&self, cell: SpeedCell, accel_mps2: f64) -> f64 {
        let (j, fa) = self.accels.locate(accel_mps2);
        let na = self.accels.values.len();
        let r = &self.rates_gps;
        let (i0, i1) = (cell.row + j, cell.row + na + j);
        let r00 = r[i0];
        let r01 = r[i0 + 1];
        let r10 = r[i1];
        let r11 = r[i1 + 1];
        let lo = r00 + (r01 - r00) * fa;
        let hi = r10 + (r11 - r10) * fa;
        lo + (hi - lo) * cell.fraction
    }

    /// A lower bound [g/s] of `rate_in_cell_gps(cell, a)` for every `a` in `[a_lo, a_hi]`
    /// [m/s²]: the lowest grid rate at the corners of the cells that range covers (the
    /// interpolation is a convex combination of its cell's corners; clamped accelerations take
    /// the edge's).
    pub fn min_rate_in_cell_gps(&self, cell: SpeedCell, a_lo_mps2: f64, a_hi_mps2: f64) -> f64 {
        let (j_lo, _) = self.accels.locate(a_lo_mps2);
        let (j_hi, _) = self.accels.locate(a_hi_mps2);
        let na = self.accels.values.len();
        let rows = [cell.row, cell.row + na];
        rows.iter()
            .flat_map(|&row| &self.rates_gps[row + j_lo.min(j_hi)..=row + j_hi.max(j_lo) + 1])
            .copied()
            .fold(f64::INFINITY, f64::min)
    }

    /// Fuel rate [g/s] on a grade `θ` [rad] (positive uphill): `F(v, a + g·sin θ)`.
    #[inline]
    pub fn rate_on_grade_gps(&self, speed_mps: f64, accel_mps2: f64, grade_rad: f64) -> f64 {
        self.rate_gps(
            speed_mps,
            equivalent_accel_mps2(accel_mps2, grade_rad.sin()),
        )
    }

    /// A bilinear minorant `g(v, a) = p0 + p1·v + p2·a + p3·v·a` [g/s] of the table over the
    /// box `[v_lo, v_hi] × [a_lo, a_hi]` (`F(v, a) ≥ g(v, a)` there, up to rounding), or `None`
    /// if the box leaves the grid (clamping would break the bilinear structure).
    ///
    /// On every grid cell both `F` and `g` are bilinear, so `F − g` takes its minimum over a
    /// cell at a corner: `g` is the bilinear patch of the cell at the box's centre, lowered
    /// by its largest excess over the table at the corners of the cells the box covers.
    pub fn bilinear_minorant(
        &self,
        v_lo: f64,
        v_hi: f64,
        a_lo: f64,
        a_hi: f64,
    ) -> Option<[f64; 4]> {
        self.minorant_cells(v_lo, v_hi, a_lo, a_hi)
            .and_then(|cells| self.minorant_of_cells(cells))
    }

    /// The grid cells that determine [`FuelTable::bilinear_minorant`] of a box, `None` if the
    /// box leaves the grid. The minorant is a function of these cells alone
    /// ([`FuelTable::minorant_of_cells`]), so boxes with the same cells share it bit for bit.
    #[inline]
    pub fn minorant_cells(
        &self,
        v_lo: f64,
        v_hi: f64,
        a_lo: f64,
        a_hi: f64,
    ) -> Option<MinorantCells> {
        // Within the grid, whose ends are finite: that excludes infinite and NaN ends too (a
        // NaN fails every comparison, −∞ the first, +∞ the last or, as `lo`, `lo ≤ hi`).
        let inside =
            |lo: f64, hi: f64, axis: &Axis| lo <= hi && lo >= axis.first && hi <= axis.last;
        if !inside(v_lo, v_hi, &self.speeds) || !inside(a_lo, a_hi, &self.accels) {
            return None;
        }
        let cell = |axis: &Axis, x: f64| axis.locate(x).0 as u32;
        Some(MinorantCells {
            centre: [
                cell(&self.speeds, 0.5 * (v_lo + v_hi)),
                cell(&self.accels, 0.5 * (a_lo + a_hi)),
            ],
            speed: [cell(&self.speeds, v_lo), cell(&self.speeds, v_hi)],
            accel: [cell(&self.accels, a_lo), cell(&self.accels, a_hi)],
        })
    }

    /// [`FuelTable::bilinear_minorant`] of the box covering `cells`.
    pub fn minorant_of_cells(&self, cells: MinorantCells) -> Option<[f64; 4]> {
        let (sv, sa) = (&self.speeds.values, &self.accels.values);
        let na = sa.len();
        let r = &self.rates_gps;
        let [ic, jc] = cells.centre.map(|x| x as usize);
        let [i_lo, i_hi] = cells.speed.map(|x| x as usize);
        let [j_lo, j_hi] = cells.accel.map(|x| x as usize);
        let (v0, dv) = (sv[ic], sv[ic + 1] - sv[ic]);
        let (a0, da) = (sa[jc], sa[jc + 1] - sa[jc]);
        let r00 = r[ic * na + jc];
        let r01 = r[ic * na + jc + 1];
        let r10 = r[(ic + 1) * na + jc];
        let r11 = r[(ic + 1) * na + jc + 1];
        let (gv, ga) = ((r10 - r00) / dv, (r01 - r00) / da);
        let p3 = (r11 - r10 - r01 + r00) / (dv * da);
        let p1 = gv - p3 * a0;
        let p2 = ga - p3 * v0;
        let mut p0 = r00 - gv * v0 - ga * a0 + p3 * v0 * a0;
        let mut excess = 0.0f64;
        let accels = &sa[j_lo..j_hi + 2];
        for (i, &v) in sv.iter().enumerate().take(i_hi + 2).skip(i_lo) {
            let rates = &r[i * na + j_lo..i * na + j_hi + 2];
            // The same operations per corner as `p0 + p1·v + p2·a + p3·v·a − r`, the parts
            // that depend on the row alone computed once per row.
            let (row, p3_v) = (p0 + p1 * v, p3 * v);
            for (&a, &rate) in accels.iter().zip(rates) {
                excess = excess.max(row + p2 * a + p3_v * a - rate);
            }
        }
        p0 -= excess;
        [p0, p1, p2, p3]
            .iter()
            .all(|x| x.is_finite())
            .then_some([p0, p1, p2, p3])
    }

    /// Grid speeds [m/s], ascending.
    pub fn speeds_mps(&self) -> &[f64] {
        &self.speeds.values
    }

    /// Grid accelerations [m/s²], ascending.
    pub fn accels_mps2(&self) -> &[f64] {
        &self.accels.values
    }

    /// Lowest fuel rate anywhere in the table [g/s] (bilinear interpolation never goes below).
    pub fn min_rate_gps(&self) -> f64 {
        self.min_rate_gps
    }

    /// Row-major rates [g/s], `[i_speed * n_accels + j_accel]`.
    pub fn rates_gps(&self) -> &[f64] {
        &self.rates_gps
    }
}

/// Grade as equivalent acceleration [m/s²]: `a + g·sin θ`, given `sin θ`.
#[inline]
pub fn equivalent_accel_mps2(accel_mps2: f64, sin_grade: f64) -> f64 {
    accel_mps2 + GRAVITY_MPS2 * sin_grade
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn min_rate_in_cell_bounds_every_rate_of_the_range() {
        let t = FuelTable::from_fn(
            (0..=20).map(|i| 2.0 * f64::from(i)).collect(),
            (0..=12).map(|j| -3.0 + 0.5 * f64::from(j)).collect(),
            |v, a| 0.1 + 0.002 * v * v * (a + 3.5) + 0.3 * (a - 0.7).abs(),
        )
        .unwrap();
        let mut tight = 0;
        for k in 0..2000 {
            let v = 0.023 * f64::from(k);
            let a_lo = -4.0 + 0.0031 * f64::from(k);
            let a_hi = a_lo + 0.0007 * f64::from(k % 1000);
            let cell = t.speed_cell(v);
            let lb = t.min_rate_in_cell_gps(cell, a_lo, a_hi);
            let mut lowest = f64::INFINITY;
            for i in 0..=50 {
                let a = a_lo + (a_hi - a_lo) * f64::from(i) / 50.0;
                let r = t.rate_in_cell_gps(cell, a);
                assert!(lb <= r, "v {v}, a {a}: {lb} > {r}");
                lowest = lowest.min(r);
            }
            tight += usize::from(lb >= 0.5 * lowest);
        }
        // Not a vacuous bound (0 would pass the assertion).
        assert!(
            tight > 1900,
            "{tight} of 2000 at least half the lowest rate"
        );
    }

    fn small() -> FuelTable {
        // F = 0.1 + 0.01 v + 0.2 max(a, 0) on v ∈ {0, 10, 20}, a ∈ {-1, 0, 1}.
        FuelTable::from_fn(vec![0.0, 10.0, 20.0], vec![-1.0, 0.0, 1.0], |v, a| {
            0.1 + 0.01 * v + 0.2 * a.max(0.0)
        })
        .unwrap()
    }

    #[test]
    fn bilinear_inside_and_clamped_outside() {
        let t = small();
        assert!((t.rate_gps(10.0, 0.0) - 0.2).abs() < 1e-12);
        assert!((t.rate_gps(5.0, 0.5) - (0.1 + 0.05 + 0.1)).abs() < 1e-12);
        // Clamped at the edges.
        assert!((t.rate_gps(100.0, 0.0) - t.rate_gps(20.0, 0.0)).abs() < 1e-12);
        assert!((t.rate_gps(-5.0, -9.0) - t.rate_gps(0.0, -1.0)).abs() < 1e-12);
        assert!(t.rate_gps(f64::NAN, 0.0).is_finite());
    }

    /// A box has cells only within the grid: every end finite, `lo ≤ hi`, inside both axes.
    #[test]
    fn minorant_cells_only_for_boxes_within_the_grid() {
        let t = small();
        let (inf, nan) = (f64::INFINITY, f64::NAN);
        let ends = [
            -inf, -1.5, -1.0, -0.0, 0.0, 0.5, 1.0, 10.0, 20.0, 20.5, inf, nan,
        ];
        let on = |x: f64, lo: f64, hi: f64| x.is_finite() && x >= lo && x <= hi;
        let mut inside = 0;
        for v_lo in ends {
            for v_hi in ends {
                for a_lo in ends {
                    for a_hi in ends {
                        let expected = on(v_lo, 0.0, 20.0)
                            && on(v_hi, 0.0, 20.0)
                            && v_lo <= v_hi
                            && on(a_lo, -1.0, 1.0)
                            && on(a_hi, -1.0, 1.0)
                            && a_lo <= a_hi;
                        let cells = t.minorant_cells(v_lo, v_hi, a_lo, a_hi);
                        assert_eq!(cells.is_some(), expected, "{v_lo} {v_hi} {a_lo} {a_hi}");
                        inside += usize::from(expected);
                    }
                }
            }
        }
        assert!(inside > 100, "{inside}");
    }

    #[test]
    fn grade_is_equivalent_acceleration() {
        let t = small();
        let theta = (0.5 / GRAVITY_MPS2).asin();
        assert!((t.rate_on_grade_gps(10.0, 0.0, theta) - t.rate_gps(10.0, 0.5)).abs() < 1e-12);
    }

    #[test]
    fn csv_round_trip_any_row_order() {
        let t = small();
        let csv = t.to_csv();
        assert_eq!(FuelTable::from_csv_str(&csv).unwrap(), t);
        // Reverse the data rows: same table.
        let mut lines: Vec<&str> = csv.lines().collect();
        let data = lines.split_off(3);
        let text = lines
            .into_iter()
            .chain(data.into_iter().rev())
            .collect::<Vec<_>>()
            .join("\n");
        assert_eq!(FuelTable::from_csv_str(&text).unwrap(), t);
    }

    #[test]
    fn non_uniform_axis_interpolates() {
        let t = FuelTable::from_fn(vec![0.0, 1.0, 5.0], vec![0.0, 1.0], |v, _| v).unwrap();
        assert!((t.rate_gps(3.0, 0.0) - 3.0).abs() < 1e-12);
        assert!((t.rate_gps(0.5, 0.0) - 0.5).abs() < 1e-12);
    }

    const HDR: &str = "# c\nspeed_mps,accel_mps2,fuel_rate_gps\n";

    #[test]
    fn missing_point_is_named() {
        let e = FuelTable::from_csv_str(&format!("{HDR}0,0,1\n0,1,1\n1,0,1\n")).unwrap_err();
        assert!(matches!(
            e,
            FuelTableError::MissingPoint { speed_mps, accel_mps2, .. } if speed_mps == 1.0 && accel_mps2 == 1.0
        ));
    }

    #[test]
    fn duplicate_names_both_lines() {
        let e = FuelTable::from_csv_str(&format!("{HDR}0,0,1\n0,1,1\n1,0,1\n1,1,1\n0,1,2\n"))
            .unwrap_err();
        assert_eq!(
            e,
            FuelTableError::Duplicate {
                line: 7,
                first_line: 4,
                speed_mps: 0.0,
                accel_mps2: 1.0
            }
        );
        assert!(e.to_string().contains("line 7") && e.to_string().contains("line 4"));
    }

    #[test]
    fn bad_values_name_line_and_field() {
        let e = FuelTable::from_csv_str(&format!("{HDR}0,0,1\n0,1,NaN\n")).unwrap_err();
        assert!(matches!(
            e,
            FuelTableError::NonFinite {
                line: 4,
                field: "fuel_rate_gps",
                ..
            }
        ));
        let e = FuelTable::from_csv_str(&format!("{HDR}0,0,-0.5\n")).unwrap_err();
        assert!(matches!(
            e,
            FuelTableError::Negative {
                line: 3,
                field: "fuel_rate_gps",
                ..
            }
        ));
        let e = FuelTable::from_csv_str(&format!("{HDR}0,x,1\n")).unwrap_err();
        assert!(matches!(
            e,
            FuelTableError::NotANumber {
                line: 3,
                field: "accel_mps2",
                ..
            }
        ));
        let e = FuelTable::from_csv_str(&format!("{HDR}0,1\n")).unwrap_err();
        assert_eq!(e, FuelTableError::FieldCount { line: 3, found: 2 });
        let e = FuelTable::from_csv_str("speed,accel,fuel\n").unwrap_err();
        assert!(matches!(e, FuelTableError::BadHeader { line: 1, .. }));
        assert_eq!(
            FuelTable::from_csv_str("# only\n\n").unwrap_err(),
            FuelTableError::MissingHeader
        );
        let e = FuelTable::from_csv_str(&format!("{HDR}0,0,1\n0,1,1\n")).unwrap_err();
        assert!(matches!(
            e,
            FuelTableError::TooFewPoints {
                axis: "speed_mps",
                found: 1
            }
        ));
        let e = FuelTable::from_csv_str(&format!("{HDR}-1,0,1\n")).unwrap_err();
        assert!(matches!(
            e,
            FuelTableError::Negative {
                field: "speed_mps",
                ..
            }
        ));
    }
}
