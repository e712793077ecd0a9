//! Lookups along the route without binary searches over the map's structs: the segment holding
//! a position and the next signal ahead of it, each by a [`CellIndex`] over a contiguous copy of
//! the positions. The answers are those of `Map::segment_index_at` and of a binary search of
//! `Map::signals` (the same split of the same sorted positions); only the search is cheaper.
//! Per vehicle, the splits of the last step are kept as the next step's first guesses
//! ([`RouteHint`]; vehicles only move forward, so nearly always right or one off).

use crate::map::{CellIndex, LaneEnd, LaneInterval, Map, Signal};

/// Positions of the map's segment ends and stop lines with their cell indices (a world's map
/// never changes, so they are built once).
#[derive(Debug, Clone)]
pub(super) struct RouteIndex {
    /// Segment ends \[m\], in route order.
    segment_ends_m: Vec<f64>,
    segment_cells: CellIndex,
    /// Stop-line positions \[m\], in the order of `Map::signals` (ascending).
    stop_lines_m: Vec<f64>,
    stop_line_cells: CellIndex,
    /// Each lane's stretches that end in a lane drop (`LaneEnd::Drop`), in route order, by
    /// lane index.
    drop_stretches: Vec<Vec<LaneInterval>>,
}

impl RouteIndex {
    pub(super) fn new(map: &Map) -> Self {
        let segment_ends_m: Vec<f64> = map.segments.iter().map(|s| s.end_m).collect();
        let stop_lines_m: Vec<f64> = map.signals.iter().map(|g| g.stop_line_m).collect();
        Self {
            segment_cells: CellIndex::new(&segment_ends_m),
            segment_ends_m,
            stop_line_cells: CellIndex::new(&stop_lines_m),
            stop_lines_m,
            drop_stretches: map
                .lane_intervals
                .iter()
                .map(|ivs| {
                    let drops = ivs.iter().filter(|iv| iv.end == LaneEnd::Drop);
                    drops.copied().collect()
                })
                .collect(),
        }
    }

    /// The stretch of `lane` containing `s` if it ends in a lane drop less than `within_m`
    /// \[m\] ahead of `s` (`end_m − s < within_m`, the expression of `World::must_leave`), else
    /// `None`: `map.lane_interval_at(lane, s).filter(|iv| iv.end == LaneEnd::Drop &&
    /// iv.end_m − s < within_m)`. The same stretch, as a lane's stretches are disjoint
    /// (`[start_m, end_m)`, in route order): the one containing `s` is the first ending past
    /// it. No stretch contains a NaN `s`. Without a search: a lane has few drops.
    #[inline(always)]
    pub(super) fn drop_stretch_within(
        &self,
        lane: u8,
        s: f64,
        within_m: f64,
    ) -> Option<&LaneInterval> {
        let drops = self.drop_stretches.get(lane as usize)?;
        drops
            .iter()
            .find(|iv| iv.end_m - s < within_m && iv.start_m <= s && s < iv.end_m)
    }

    /// `map.segment_index_at(s)`: the segment containing `s`, clamped to the route.
    pub(super) fn segment_index_at(&self, s: f64) -> usize {
        let i = self.segment_cells.partition_point(&self.segment_ends_m, s);
        i.min(self.segment_ends_m.len() - 1)
    }

    /// [`Self::segment_index_at`] with `hint` the split found before (`CellIndex::
    /// partition_point_near`: any value gives the same answer), updated to this one.
    #[inline(always)]
    pub(super) fn segment_index_near(&self, s: f64, hint: &mut u32) -> usize {
        let i = self
            .segment_cells
            .partition_point_near(&self.segment_ends_m, s, *hint);
        *hint = i as u32;
        i.min(self.segment_ends_m.len() - 1)
    }

    /// [`Self::next_signal`] with `hint` the split found before (any value gives the same
    /// answer), updated to this one.
    /// The signal's index in `Map::signals` with its stop line's position \[m\] (read from
    /// the contiguous copy here).
    #[inline(always)]
    pub(super) fn next_signal_near(&self, s: f64, hint: &mut u32) -> Option<(usize, f64)> {
        let i = self
            .stop_line_cells
            .partition_point_near(&self.stop_lines_m, s, *hint);
        *hint = i as u32;
        self.stop_lines_m.get(i).map(|&x| (i, x))
    }

    /// The first signal of `map` whose stop line is strictly ahead of `s`
    /// (`map.signals.partition_point(|g| g.stop_line_m <= s)`).
    /// With its index in `map.signals`.
    pub(super) fn next_signal<'m>(&self, map: &'m Map, s: f64) -> Option<(usize, &'m Signal)> {
        let i = self.stop_line_cells.partition_point(&self.stop_lines_m, s);
        map.signals.get(i).map(|g| (i, g))
    }
}

/// Where a vehicle's position fell among the segment ends and the stop lines in the last step
/// (`World::route_hints`): the starting guesses of its lookups in the next (any values give
/// the same answers).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct RouteHint {
    /// Split among the segment ends (`RouteIndex::segment_index_near`).
    pub segment: u32,
    /// Split among the stop lines (`RouteIndex::next_signal_near`).
    pub signal: u32,
}

impl RouteHint {
    /// No guess (a vehicle new since the last lookups): the grid's lookup.
    pub const NONE: RouteHint = RouteHint {
        segment: u32::MAX,
        signal: u32::MAX,
    };
}
