//! Oriented rectangles in the road frame and their overlap by the separating-axis theorem: two
//! convex polygons are disjoint exactly when their projections onto some edge normal of one of
//! them are disjoint; a rectangle has two such normals, its own axes.

use nalgebra::{Point2, UnitComplex, Vector2};

/// A rectangle with its centre, its heading (the direction of its first half-extent) and its
/// half-extents along its own axes [m].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OrientedBox {
    pub centre: Point2<f64>,
    pub heading: UnitComplex<f64>,
    /// Half the length (along the heading) and half the width (across it) [m].
    pub half_extents: Vector2<f64>,
}

impl OrientedBox {
    /// The box's own unit axes: along its heading and to its left.
    pub fn axes(&self) -> [Vector2<f64>; 2] {
        [self.heading * Vector2::x(), self.heading * Vector2::y()]
    }

    /// Half the length [m] of the box's projection onto the unit vector `n`.
    pub fn radius_along(&self, n: &Vector2<f64>) -> f64 {
        let [u, v] = self.axes();
        self.half_extents.x * u.dot(n).abs() + self.half_extents.y * v.dot(n).abs()
    }

    /// Whether the projections of `self` and `other` onto the unit vector `n` overlap with a
    /// positive length (boxes that only touch do not).
    fn overlap_along(&self, other: &OrientedBox, n: &Vector2<f64>) -> bool {
        (other.centre - self.centre).dot(n).abs() < self.radius_along(n) + other.radius_along(n)
    }

    /// Whether the two boxes share an area: no axis of either separates them. Boxes that only
    /// touch along an edge or at a corner do not overlap.
    pub fn overlaps(&self, other: &OrientedBox) -> bool {
        let [a0, a1] = self.axes();
        let [b0, b1] = other.axes();
        [a0, a1, b0, b1]
            .iter()
            .all(|n| self.overlap_along(other, n))
    }
}

#[cfg(test)]
mod tests {
    use std::f64::consts::FRAC_PI_4;

    use super::*;

    fn square(x: f64, y: f64, yaw_rad: f64) -> OrientedBox {
        OrientedBox {
            centre: Point2::new(x, y),
            heading: UnitComplex::new(yaw_rad),
            half_extents: Vector2::new(1.0, 1.0),
        }
    }

    #[test]
    fn overlapping_and_separated_aligned_boxes() {
        assert!(square(0.0, 0.0, 0.0).overlaps(&square(1.5, 0.5, 0.0)));
        assert!(!square(0.0, 0.0, 0.0).overlaps(&square(2.5, 0.0, 0.0)));
        assert!(!square(0.0, 0.0, 0.0).overlaps(&square(0.0, -2.1, 0.0)));
        // Overlap is symmetric.
        assert!(square(1.5, 0.5, 0.0).overlaps(&square(0.0, 0.0, 0.0)));
    }

    #[test]
    fn touching_boxes_do_not_overlap() {
        // Edge to edge (all values exact in binary).
        assert!(!square(0.0, 0.0, 0.0).overlaps(&square(2.0, 0.5, 0.0)));
        // Corner to corner.
        assert!(!square(0.0, 0.0, 0.0).overlaps(&square(2.0, 2.0, 0.0)));
        // Just inside: an overlap.
        assert!(square(0.0, 0.0, 0.0).overlaps(&square(1.999, 0.5, 0.0)));
    }

    #[test]
    fn rotated_45_degrees() {
        // A diamond with corners √2 from its centre: its corner reaches into a square whose
        // near edge is at 1.3 ...
        let diamond = square(0.0, 0.0, FRAC_PI_4);
        assert!(diamond.overlaps(&square(0.0, 2.3, 0.0)));
        // ... but not into one at 1.5.
        assert!(!diamond.overlaps(&square(0.0, 2.5, 0.0)));
        // On the diagonal the diamond's edge is 1 from its centre: a square whose corner is at
        // (0.9, 0.9) (1.27 along the diagonal) is clear, though the boxes' road-aligned bounds
        // ([−1.41, 1.41] and [0.9, 2.9] on both axes) overlap. The separating axis is the
        // diamond's own.
        assert!(!diamond.overlaps(&square(1.9, 1.9, 0.0)));
        assert!(diamond.overlaps(&square(1.6, 1.6, 0.0)));
        // Two diamonds side by side along the diagonal of one of their edges.
        assert!(!diamond.overlaps(&square(1.5, 1.5, FRAC_PI_4)));
        assert!(diamond.overlaps(&square(1.4, 1.4, FRAC_PI_4)));
    }

    #[test]
    fn quarter_turn_swaps_the_extents() {
        let long = |yaw_rad| OrientedBox {
            centre: Point2::origin(),
            heading: UnitComplex::new(yaw_rad),
            half_extents: Vector2::new(3.0, 1.0),
        };
        let probe = square(0.0, 3.5, 0.0);
        assert!(!long(0.0).overlaps(&probe));
        assert!(long(std::f64::consts::FRAC_PI_2).overlaps(&probe));
        assert!(
            (long(0.3).radius_along(&Vector2::x()) - (3.0 * 0.3f64.cos() + 0.3f64.sin())).abs()
                < 1e-12
        );
    }
}
