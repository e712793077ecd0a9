//! `--shard K/N`: a deterministic share of a plan, for batch schedulers (a Slurm job array, a
//! Kubernetes Indexed Job, a CI matrix) where N independent workers each run one share.
//!
//! Shard K of N (1 ≤ K ≤ N) takes the runs at positions K−1, K−1+N, K−1+2N, … of the plan
//! (sorted by run id key, as in results.json): round-robin, so that each map's runs spread over
//! the shards. The N shards together take every run exactly once; the same plan gives the same
//! shares on every machine.

use std::fmt;
use std::str::FromStr;

/// Shard K of N, 1-based.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// This shard, 1..=`count`.
    pub index: usize,
    /// Number of shards.
    pub count: usize,
}

impl Shard {
    /// Whether the run at `position` (0-based, in plan order) belongs to this shard.
    pub fn takes(&self, position: usize) -> bool {
        position % self.count == self.index - 1
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl FromStr for Shard {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        let bad = || format!("`{s}`: expected K/N with whole numbers 1 ≤ K ≤ N, e.g. 2/8");
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let index: usize = k.trim().parse().map_err(|_| bad())?;
        let count: usize = n.trim().parse().map_err(|_| bad())?;
        if index == 0 || count == 0 || index > count {
            return Err(bad());
        }
        Ok(Self { index, count })
    }
}

#[cfg(test)]
mod tests {
    use super::Shard;

    #[test]
    fn shards_partition_the_plan_and_bad_forms_are_refused() {
        let shards: Vec<Shard> = ["1/3", "2/3", "3/3"]
            .iter()
            .map(|s| s.parse().unwrap())
            .collect();
        for pos in 0..10 {
            assert_eq!(shards.iter().filter(|s| s.takes(pos)).count(), 1, "{pos}");
        }
        assert!(shards[1].takes(1) && shards[1].takes(4) && !shards[1].takes(2));
        assert_eq!(shards[2].to_string(), "3/3");
        for bad in ["0/3", "4/3", "3", "a/b", "1/0", ""] {
            assert!(bad.parse::<Shard>().is_err(), "{bad}");
        }
    }
}
