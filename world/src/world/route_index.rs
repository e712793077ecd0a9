//! Lookups along the route without binary searches over the map's structs: the segment holding
//! a position and the next signal ahead of it, each by a [`CellIndex`] over a contiguous copy of
//! the positions. The answers are those of `Map::segment_index_at` and of a binary search of
//! `Map::signals` (the same split of the same sorted positions); only the search is cheaper.

use crate::map::{CellIndex, Map, Signal};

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
        }
    }

    /// `map.segment_index_at(s)`: the segment containing `s`, clamped to the route.
    pub(super) fn segment_index_at(&self, s: f64) -> usize {
        let i = self.segment_cells.partition_point(&self.segment_ends_m, s);
        i.min(self.segment_ends_m.len() - 1)
    }

    /// The first signal of `map` whose stop line is strictly ahead of `s`
    /// (`map.signals.partition_point(|g| g.stop_line_m <= s)`).
    /// With its index in `map.signals`.
    pub(super) fn next_signal<'m>(&self, map: &'m Map, s: f64) -> Option<(usize, &'m Signal)> {
        let i = self.stop_line_cells.partition_point(&self.stop_lines_m, s);
        map.signals.get(i).map(|g| (i, g))
    }
}
