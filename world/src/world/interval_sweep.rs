//! The stretch of a lane holding each of a sequence of positions, found by walking on from the
//! previous answer instead of a binary search per position: for the vehicles of one lane,
//! visited in ascending position, one pass over the lane's stretches.
//!
//! [`IntervalSweep::at`] always returns `Map::lane_interval_at(lane, s)` (the first stretch
//! not ending at or before `s`, if it starts at or before `s`; the split of the sorted stretches
//! is unique, so where the walk starts decides only its length, never the answer).

use crate::map::LaneInterval;

/// A walk over the stretches of one lane (`Map::lane_intervals`, ascending).
#[derive(Debug, Clone, Copy)]
pub(super) struct IntervalSweep<'m> {
    intervals: &'m [LaneInterval],
    /// `intervals.partition_point(|x| x.end_m <= s)` of the previous position `s`.
    split: usize,
}

impl<'m> IntervalSweep<'m> {
    /// A walk from the start of `intervals`.
    pub(super) fn new(intervals: &'m [LaneInterval]) -> Self {
        Self {
            intervals,
            split: 0,
        }
    }

    /// `Map::lane_interval_at(lane, s)`: the stretch containing `s` \[m\], if any. Fastest for
    /// ascending `s`; a position before the previous one falls back to a binary search.
    pub(super) fn at(&mut self, s: f64) -> Option<&'m LaneInterval> {
        let ivs = self.intervals;
        let mut p = self.split;
        if p > 0 && (ivs[p - 1].end_m > s || s.is_nan()) {
            p = ivs.partition_point(|x| x.end_m <= s);
        } else {
            // Every stretch before `p` ends at or before `s`: the split is at or after `p`.
            while p < ivs.len() && ivs[p].end_m <= s {
                p += 1;
            }
        }
        self.split = p;
        ivs.get(p).filter(|x| x.start_m <= s)
    }
}

#[cfg(test)]
mod tests {
    use super::IntervalSweep;
    use crate::map::{LaneEnd, LaneInterval};

    /// Any sequence of positions (ascending, descending, on the ends, NaN) gives the answers of
    /// the binary search of `Map::lane_interval_at`.
    #[test]
    fn sweep_equals_the_binary_search_for_any_sequence() {
        let iv = |start_m, end_m| LaneInterval {
            lane: 1,
            start_m,
            end_m,
            end: LaneEnd::Drop,
        };
        let sets = [
            vec![],
            vec![iv(0.0, 100.0)],
            vec![iv(0.0, 100.0), iv(150.0, 300.0), iv(300.0, 420.5)],
            vec![iv(10.0, 20.0), iv(20.0, 20.0), iv(25.0, 40.0)],
        ];
        let mut x = 0x9e37_79b9_7f4a_7c15_u64;
        for ivs in &sets {
            let want = |s: f64| {
                let i = ivs.partition_point(|x| x.end_m <= s);
                ivs.get(i).filter(|x| x.start_m <= s).copied()
            };
            let mut sweep = IntervalSweep::new(ivs);
            let mut ascending: Vec<f64> = (-10..900).map(|k| k as f64 * 0.5).collect();
            ascending.extend([20.0, 20.0, 100.0, 150.0, 300.0, 420.5]);
            ascending.sort_by(f64::total_cmp);
            for &s in &ascending {
                assert_eq!(sweep.at(s).copied(), want(s), "{ivs:?} {s}");
            }
            for _ in 0..2000 {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                let s = match x % 50 {
                    0 => f64::NAN,
                    1 => f64::INFINITY,
                    _ => (x % 1000) as f64 * 0.5 - 20.0,
                };
                assert_eq!(sweep.at(s).copied(), want(s), "{ivs:?} {s}");
            }
        }
    }
}
