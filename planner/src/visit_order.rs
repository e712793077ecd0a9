//! The order in which a lane visits the velocity-keeping family: ascending weak lower bound,
//! ties in generation order — exactly what a stable sort by [`f64::total_cmp`] gives, without
//! a comparator: each candidate becomes one integer key, its bound's bits in the order of
//! `total_cmp` above its index, and the keys are sorted as integers.
//!
//! The keys are 64-bit whenever the bounds' bits span few enough values for the index to fit
//! below them (the bounds of one tick are of one magnitude, so they always do in practice):
//! the bound's ordered bits minus the lowest of them, shifted up by the bits of the largest
//! index. The difference is below `2^(64 − shift)`, so the shift loses nothing and the keys
//! order exactly as the pairs (bound, index) do. Otherwise the keys are 128-bit. Either way the
//! keys are distinct (they hold the index), so an unstable sort gives the one sorted order.

/// Indices in visiting order, and the sort's buffers (reused from tick to tick).
#[derive(Debug, Clone, Default)]
pub struct VisitOrder {
    /// Indices into the family, by ascending bound (ties in generation order).
    indices: Vec<u32>,
    /// The tick's bound bits in `total_cmp` order (buffer).
    bits: Vec<u64>,
    /// 64-bit keys (buffer).
    keys64: Vec<u64>,
    /// 128-bit keys, when the bounds span too many values for 64 (buffer).
    keys128: Vec<u128>,
}

impl VisitOrder {
    /// Sorts the family whose weak lower bounds [g], in generation order, are `bounds`.
    pub fn sort(&mut self, bounds: impl Iterator<Item = f64>) {
        self.bits.clear();
        self.bits.extend(bounds.map(total_order_bits));
        self.indices.clear();
        let Some(&first) = self.bits.first() else {
            return;
        };
        let (lo, hi) = self
            .bits
            .iter()
            .fold((first, first), |(lo, hi), &b| (lo.min(b), hi.max(b)));
        let last_index = (self.bits.len() - 1) as u64;
        let shift = u64::BITS - last_index.leading_zeros();
        if u32::try_from(last_index).is_ok() && fits_below_index(hi - lo, shift) {
            self.keys64.clear();
            self.keys64.extend(
                self.bits
                    .iter()
                    .zip(0u64..)
                    .map(|(&b, i)| ((b - lo) << shift) | i),
            );
            self.keys64.sort_unstable();
            let mask = (1u64 << shift) - 1;
            self.indices
                .extend(self.keys64.iter().map(|&k| (k & mask) as u32));
        } else {
            self.keys128.clear();
            self.keys128.extend(
                self.bits
                    .iter()
                    .zip(0u32..)
                    .map(|(&b, i)| (u128::from(b) << 32) | u128::from(i)),
            );
            self.keys128.sort_unstable();
            self.indices.extend(self.keys128.iter().map(|&k| k as u32));
        }
    }

    /// Indices into the family in visiting order.
    pub fn indices(&self) -> &[u32] {
        &self.indices
    }
}

/// `total_cmp`'s order of `x` as an unsigned integer: its transform to a signed integer of the
/// same order, then the sign bit flipped.
fn total_order_bits(x: f64) -> u64 {
    let bits = x.to_bits() as i64;
    let signed = bits ^ ((((bits >> 63) as u64) >> 1) as i64);
    (signed as u64) ^ (1 << 63)
}

/// Whether `span << shift` stays below `2^64` (`shift` ≤ 32: the index bits).
fn fits_below_index(span: u64, shift: u32) -> bool {
    shift == 0 || span >> (u64::BITS - shift) == 0
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The order of a stable sort by `total_cmp` (ties in index order).
    fn by_total_cmp(values: &[f64]) -> Vec<u32> {
        let mut by_cmp: Vec<(f64, u32)> = values.iter().copied().zip(0u32..).collect();
        by_cmp.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        by_cmp.into_iter().map(|(_, i)| i).collect()
    }

    /// Values of every sign, zeros, infinities and NaNs (128-bit keys), values of one
    /// magnitude with ties (64-bit keys), and sets from 0 to 600 values.
    #[test]
    fn sorts_like_total_cmp_then_index() {
        let wide = [
            3.5,
            -0.0,
            0.0,
            f64::INFINITY,
            -2.25,
            3.5,
            f64::NEG_INFINITY,
            1e-300,
            -1e-300,
            f64::NAN,
            -f64::NAN,
            41.2,
            -2.25,
        ];
        let mut order = VisitOrder::default();
        order.sort(wide.iter().copied());
        assert_eq!(order.indices(), by_total_cmp(&wide));
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        for n in [0usize, 1, 2, 3, 17, 255, 256, 257, 600] {
            let values: Vec<f64> = (0..n)
                .map(|_| {
                    seed ^= seed << 13;
                    seed ^= seed >> 7;
                    seed ^= seed << 17;
                    // Bounds of a tick's magnitude, with ties (a tenth of them on a coarse grid).
                    let x = 20.0 + 60.0 * ((seed >> 11) as f64 / (1u64 << 53) as f64);
                    if seed % 10 == 0 { x.round() } else { x }
                })
                .collect();
            order.sort(values.iter().copied());
            assert_eq!(order.indices(), by_total_cmp(&values), "{n} values");
            // The 64-bit keys were used (the span fits).
            if n > 1 {
                let (lo, hi) = values.iter().fold((u64::MAX, 0), |(lo, hi), &v| {
                    let b = total_order_bits(v);
                    (lo.min(b), hi.max(b))
                });
                let shift = u64::BITS - ((n - 1) as u64).leading_zeros();
                assert!(fits_below_index(hi - lo, shift));
            }
            // And with one outlier of another magnitude the 128-bit keys give the same order.
            let mut mixed = values.clone();
            mixed.push(-1e300);
            order.sort(mixed.iter().copied());
            assert_eq!(
                order.indices(),
                by_total_cmp(&mixed),
                "{n} values and -1e300"
            );
        }
    }
}
