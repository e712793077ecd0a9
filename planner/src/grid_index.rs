//! Cell indices on the planner's uniform grids (the fuel table's axes, the road table): `⌊u⌋`
//! of a grid coordinate `u` clamped into `[0, cap]`, as a `u32`.
//!
//! `u as u32` saturates (NaN and values below 0 to 0, values above `u32::MAX` to `u32::MAX`),
//! which on x86-64 costs four instructions around the conversion even when the coordinate has
//! just been clamped into range; [`floor_index`] clamps once and converts with one instruction.
//! Its result is `u.max(0.0).min(cap) as u32` for every `u`, NaN and infinities included.

/// The highest index [`floor_index`] gives [-]: `min(max_index, u32::MAX)`, as f64 (exact:
/// every integer up to `u32::MAX` is one).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct IndexCap(f64);

impl IndexCap {
    /// The cap for indices up to `max_index` (beyond `u32::MAX`, `u32::MAX`, where `as u32`
    /// saturates too).
    pub fn new(max_index: usize) -> Self {
        Self(max_index.min(u32::MAX as usize) as f64)
    }

    /// The cap as f64.
    #[inline(always)]
    pub fn get(self) -> f64 {
        self.0
    }
}

/// `⌊min(max(u, 0), cap)⌋` as a `u32` (0 for a NaN `u`): the value of `u.max(0.0).min(cap) as
/// u32`, by one truncating conversion.
#[inline(always)]
pub fn floor_index(u: f64, cap: IndexCap) -> u32 {
    let v = u.max(0.0).min(cap.0);
    // SAFETY: `max` gives 0 for a NaN `u` and `min` caps +∞, so `v` is finite and in
    // `[0, cap] ⊆ [0, u32::MAX]`, where truncation gives a `u32`, the one `as u32` gives.
    unsafe { v.to_int_unchecked::<u32>() }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn floor_index_is_the_saturating_conversion_of_the_clamped_coordinate() {
        let caps = [
            0usize,
            1,
            7,
            654,
            u32::MAX as usize - 1,
            u32::MAX as usize,
            usize::MAX,
        ];
        let specials = [
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            -0.0,
            0.0,
            -0.5,
            -1.0,
            1e-300,
            0.999_999_999_999_999_9,
            1.0,
            6.5,
            7.0,
            653.999_999_999,
            4_294_967_294.5,
            4_294_967_295.0,
            4_294_967_296.0,
            1e300,
        ];
        let mut rng = crate::testing::XorShift64::new(0x853c_49e6_748f_ea9b);
        let mut next = || rng.next_f64_bits();
        for cap in caps {
            let c = IndexCap::new(cap);
            assert_eq!(c.get(), cap.min(u32::MAX as usize) as f64);
            let randoms: Vec<f64> = (0..2000).map(|_| next()).collect();
            for u in specials.iter().copied().chain(randoms) {
                let expected = u.max(0.0).min(c.get()) as u32;
                assert_eq!(floor_index(u, c), expected, "u = {u:e}, cap = {cap}");
                // … which is `min(⌊u⌋, cap)` saturated, for u ≥ 0.
                if u >= 0.0 {
                    assert_eq!(expected, (u as u32).min(c.get() as u32), "u = {u:e}");
                }
            }
        }
    }
}
