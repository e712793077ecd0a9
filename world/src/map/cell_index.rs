//! Where a position falls among sorted breakpoints, without a binary search: a uniform grid of
//! cells over the breakpoints' range, each remembering a starting guess, corrected by stepping.
//!
//! [`CellIndex::partition_point`] always equals `keys.partition_point(|&x| x <= s)` (the split
//! of a sorted slice is unique, so the guess only decides how many steps are taken, never the
//! answer); for breakpoints spread about evenly it takes one or two steps.

/// Cells per breakpoint (a few, so that a cell rarely holds more than one breakpoint).
const CELLS_PER_KEY: usize = 4;

/// Most cells of one index (bounds the memory of long, dense profiles).
const MAX_CELLS: usize = 4096;

/// The grid of an ascending key slice \[m\] (the slice itself is not stored: pass the same one
/// to [`CellIndex::partition_point`]).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct CellIndex {
    /// First key \[m\].
    lo_m: f64,
    /// Cells per metre \[1/m\].
    cells_per_m: f64,
    /// Index of the last cell, as a float (positions are clamped to it before the cast).
    last_cell: f64,
    /// Per cell, `keys.partition_point(|&x| x <= cell start)`; never empty.
    first: Vec<u32>,
}

impl Default for CellIndex {
    /// The index of an empty slice.
    fn default() -> Self {
        Self::new(&[])
    }
}

impl CellIndex {
    /// The grid for `keys` (ascending, finite; any other slice gives a valid but slow index).
    pub(crate) fn new(keys: &[f64]) -> Self {
        let one_cell = |lo_m: f64| Self {
            lo_m,
            cells_per_m: 0.0,
            last_cell: 0.0,
            first: vec![0],
        };
        let (Some(&lo), Some(&hi)) = (keys.first(), keys.last()) else {
            return one_cell(0.0);
        };
        let cells = (CELLS_PER_KEY * keys.len()).clamp(1, MAX_CELLS);
        let span_m = hi - lo;
        if !(span_m.is_finite() && span_m > 0.0) {
            return one_cell(lo);
        }
        let cells_per_m = cells as f64 / span_m;
        let first = (0..cells)
            .map(|c| {
                let start_m = lo + c as f64 / cells_per_m;
                keys.partition_point(|&x| x <= start_m) as u32
            })
            .collect();
        Self {
            lo_m: lo,
            cells_per_m,
            last_cell: (cells - 1) as f64,
            first,
        }
    }

    /// `keys.partition_point(|&x| x <= s)`: the number of keys at or before `s`. `keys` must be
    /// the slice the index was built from.
    pub(crate) fn partition_point(&self, keys: &[f64], s: f64) -> usize {
        // In [0, last_cell] (`max` maps NaN to 0), so the cast is exact and in range.
        let cell = ((s - self.lo_m) * self.cells_per_m)
            .max(0.0)
            .min(self.last_cell) as u32;
        let mut p = (self.first[cell as usize] as usize).min(keys.len());
        // The predicate of the binary search, negated as such (a NaN `s` is before every key).
        let at_or_before = |x: f64| x <= s;
        while p > 0 && !at_or_before(keys[p - 1]) {
            p -= 1;
        }
        while p < keys.len() && at_or_before(keys[p]) {
            p += 1;
        }
        p
    }

    /// [`Self::partition_point`], tried first at `hint` (a split found before: a vehicle's
    /// from the last step, as vehicles only move forward) and at the split after it, then by
    /// the grid. The split of a sorted slice is unique, so any `hint` gives the same answer;
    /// a poor one (`u32::MAX`, a stale or another vehicle's) costs only the grid's lookup.
    /// Always inlined: the two tests in line are the point.
    #[inline(always)]
    pub(crate) fn partition_point_near(&self, keys: &[f64], s: f64, hint: u32) -> usize {
        let h = hint as usize;
        let at_or_before = |x: f64| x <= s;
        // `k` is a split if `keys[k]` is past `s` (or there is none).
        let past = |k: usize| keys.get(k).is_none_or(|&x| !at_or_before(x));
        if h <= keys.len() && (h == 0 || at_or_before(keys[h - 1])) {
            if past(h) {
                return h;
            }
            // `keys[h] <= s`: `h + 1 <= keys.len()`.
            if past(h + 1) {
                return h + 1;
            }
        }
        self.partition_point(keys, s)
    }
}

#[cfg(test)]
mod tests {
    use super::CellIndex;

    #[test]
    fn equals_the_binary_search_for_every_position_and_hint() {
        // Uneven keys (clusters, wide gaps) and positions on and between them, outside, ±∞.
        let mut x = 0x9e37_79b9_7f4a_7c15_u64;
        for len in 0..30 {
            let mut keys: Vec<f64> = (0..len)
                .map(|_| {
                    x ^= x << 13;
                    x ^= x >> 7;
                    x ^= x << 17;
                    let u = (x % 1000) as f64;
                    if x % 3 == 0 { u * 0.01 } else { u * 7.3 }
                })
                .collect();
            keys.sort_by(f64::total_cmp);
            keys.dedup();
            let index = CellIndex::new(&keys);
            let mut probes = vec![f64::NEG_INFINITY, f64::INFINITY, -1.0e9, 1.0e9];
            for &k in &keys {
                probes.extend([k, k.next_down(), k.next_up(), k - 0.5, k + 0.5]);
            }
            for s2 in -100..8000 {
                probes.push(s2 as f64);
            }
            for s in probes {
                let want = keys.partition_point(|&k| k <= s);
                assert_eq!(index.partition_point(&keys, s), want, "{keys:?} {s}");
                // Every hint, in range or not, gives the same split.
                for hint in (0..keys.len() as u32 + 3).chain([u32::MAX]) {
                    assert_eq!(
                        index.partition_point_near(&keys, s, hint),
                        want,
                        "{keys:?} {s} hint {hint}"
                    );
                }
            }
        }
    }
}
