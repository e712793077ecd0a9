//! Bounding boxes in the route frame, for collision checks.

use serde::Serialize;

/// Axis-aligned rectangle in the route frame: `s` along the route \[m\], `y` lateral from the right
/// edge of lane 0 \[m\]. The frame is straightened along the route, so curvature does not enter;
/// between vehicles a few metres apart that is exact to well under a centimetre on the maps' curves.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BoundingBox {
    /// Rear \[m\].
    pub s_min_m: f64,
    /// Front \[m\].
    pub s_max_m: f64,
    /// Right side \[m\].
    pub y_min_m: f64,
    /// Left side \[m\].
    pub y_max_m: f64,
}

impl BoundingBox {
    /// Whether the two boxes overlap (touching is not overlapping).
    pub fn overlaps(&self, other: &BoundingBox) -> bool {
        self.s_min_m < other.s_max_m
            && other.s_min_m < self.s_max_m
            && self.y_min_m < other.y_max_m
            && other.y_min_m < self.y_max_m
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overlap_needs_both_axes() {
        let a = BoundingBox {
            s_min_m: 0.0,
            s_max_m: 4.5,
            y_min_m: 0.85,
            y_max_m: 2.65,
        };
        let b = BoundingBox {
            s_min_m: 4.0,
            s_max_m: 8.5,
            y_min_m: 0.85,
            y_max_m: 2.65,
        };
        let c = BoundingBox {
            s_min_m: 4.0,
            s_max_m: 8.5,
            y_min_m: 4.35,
            y_max_m: 6.15,
        };
        let d = BoundingBox {
            s_min_m: 4.5,
            s_max_m: 9.0,
            y_min_m: 0.85,
            y_max_m: 2.65,
        };
        assert!(a.overlaps(&b));
        assert!(!a.overlaps(&c));
        assert!(!a.overlaps(&d));
    }
}
