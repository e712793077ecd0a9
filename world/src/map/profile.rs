//! Piecewise-linear profiles over distance (grade, curvature).

use super::cell_index::CellIndex;

/// A piecewise-linear function of distance: value at breakpoints `s` \[m\], linear in between,
/// held constant before the first and after the last breakpoint. An empty profile is zero.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Profile {
    /// Breakpoint positions \[m\], strictly increasing (checked on load).
    s_m: Vec<f64>,
    /// Values at the breakpoints (unit of the quantity, SI).
    values: Vec<f64>,
    /// Finds the interval of `s_m` holding a position (same answer as a binary search).
    index: CellIndex,
}

impl Profile {
    /// A profile from breakpoints; the caller guarantees `s_m` is strictly increasing and both
    /// vectors have the same length (the map loader checks this).
    pub(crate) fn new(s_m: Vec<f64>, values: Vec<f64>) -> Self {
        debug_assert_eq!(s_m.len(), values.len());
        let index = CellIndex::new(&s_m);
        Self { s_m, values, index }
    }

    /// A profile that is `value` everywhere.
    pub fn constant(value: f64) -> Self {
        Self::new(vec![0.0], vec![value])
    }

    /// Breakpoints as (s \[m\], value) pairs.
    pub fn points(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        self.s_m.iter().copied().zip(self.values.iter().copied())
    }

    /// The value at distance `s` \[m\] (same frame as the breakpoints).
    pub fn at(&self, s: f64) -> f64 {
        if let Some(v) = self.outside(s) {
            return v;
        }
        // First breakpoint strictly greater than s; 1 <= i <= n-1 here.
        let i = self.index.partition_point(&self.s_m, s);
        self.interpolate(i, s)
    }

    /// The value where `s` is not strictly inside the breakpoints: 0 without breakpoints, the
    /// first value at or before the first breakpoint, the last at or past the last; `None`
    /// strictly inside.
    #[inline(always)]
    fn outside(&self, s: f64) -> Option<f64> {
        let n = self.s_m.len();
        if n == 0 {
            return Some(0.0);
        }
        if s <= self.s_m[0] {
            return Some(self.values[0]);
        }
        if s >= self.s_m[n - 1] {
            return Some(self.values[n - 1]);
        }
        None
    }

    /// Linear interpolation at `s` between breakpoints `i - 1` and `i` (1 <= i <= n-1).
    #[inline(always)]
    fn interpolate(&self, i: usize, s: f64) -> f64 {
        let (s0, s1) = (self.s_m[i - 1], self.s_m[i]);
        let (v0, v1) = (self.values[i - 1], self.values[i]);
        v0 + (v1 - v0) * (s - s0) / (s1 - s0)
    }

    /// [`Self::at`] for a caller whose positions never decrease between calls: `cursor` is
    /// the breakpoint index found the call before (start at 0), walked forward instead of
    /// searched. Bit for bit the same value as `at(s)` whenever `s` is at or past the position
    /// of the previous call with the same cursor.
    #[inline]
    pub(crate) fn at_walk(&self, s: f64, cursor: &mut usize) -> f64 {
        if let Some(v) = self.outside(s) {
            return v;
        }
        // First breakpoint strictly greater than s (as in `at`); 1 <= i <= n-1 since
        // s_m[0] < s < s_m[n-1].
        let mut i = (*cursor).max(1);
        while self.s_m[i] <= s {
            i += 1;
        }
        *cursor = i;
        self.interpolate(i, s)
    }

    /// Largest absolute value over [a, b] (breakpoints inside plus the ends).
    pub fn max_abs_over(&self, a: f64, b: f64) -> f64 {
        let mut m = self.at(a).abs().max(self.at(b).abs());
        for (s, v) in self.points() {
            if s > a && s < b {
                m = m.max(v.abs());
            }
        }
        m
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolates_and_holds_ends() {
        let p = Profile::new(vec![0.0, 100.0, 300.0], vec![0.0, 2.0, -2.0]);
        assert_eq!(p.at(-5.0), 0.0);
        assert!((p.at(50.0) - 1.0).abs() < 1e-12);
        assert!((p.at(200.0) - 0.0).abs() < 1e-12);
        assert_eq!(p.at(400.0), -2.0);
        assert_eq!(Profile::default().at(3.0), 0.0);
        assert_eq!(p.max_abs_over(0.0, 150.0), 2.0);
    }

    /// `at_walk` over non-decreasing positions gives `at`'s bits, through every interval,
    /// on breakpoints, before the first and past the last.
    #[test]
    fn walk_matches_at_bit_for_bit() {
        let p = Profile::new(
            vec![-3.0, 0.0, 0.5, 7.25, 100.0, 100.125, 300.0],
            vec![0.1, 2.0, -0.3, 1e-3, 4.0, -2.5, -2.0],
        );
        for step in [0.01, 0.125, 1.0, 3.7, 60.0, 500.0] {
            let mut cursor = 0;
            let mut s = -10.0;
            while s < 320.0 {
                assert_eq!(
                    p.at_walk(s, &mut cursor).to_bits(),
                    p.at(s).to_bits(),
                    "s {s}"
                );
                // The same position twice keeps the answer.
                assert_eq!(
                    p.at_walk(s, &mut cursor).to_bits(),
                    p.at(s).to_bits(),
                    "s {s}"
                );
                s += step;
            }
        }
        for (bp, _) in p.points() {
            let mut cursor = 0;
            assert_eq!(p.at_walk(bp, &mut cursor).to_bits(), p.at(bp).to_bits());
        }
        assert_eq!(Profile::default().at_walk(3.0, &mut 0), 0.0);
    }
}
