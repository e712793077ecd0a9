//! A vehicle's pose in the road frame (`messages.rs`: x along the straightened route, y to the
//! left from the right edge of lane 0, both [m]) on nalgebra: the ego's, computed every FMU step
//! from its front bumper, its lateral offset and its yaw, and the traffic's (road-aligned).

use nalgebra::{Point2, UnitComplex, Vector2};

/// Where a vehicle is and where it points, relative to the road.
///
/// The reference point is the one the harness records (`/ego/state`, `/traffic`): x is the
/// front bumper's position along the route (`s_m`), y the lateral position of the vehicle's
/// centre (`lateral_m`). The yaw is kept as the angle it was computed as, beside its unit
/// complex number, so that what is recorded is that angle bit for bit (`UnitComplex::angle`
/// is an `atan2` of the sine and cosine and may differ from it in the last ulp).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RoadPose {
    reference: Point2<f64>,
    yaw_rad: f64,
    heading: UnitComplex<f64>,
}

impl RoadPose {
    /// Front bumper at `front_m` along the route, centre at `lateral_m`, heading `yaw_rad`
    /// relative to the road (positive: turning left).
    pub fn new(front_m: f64, lateral_m: f64, yaw_rad: f64) -> Self {
        Self {
            reference: Point2::new(front_m, lateral_m),
            yaw_rad,
            heading: UnitComplex::new(yaw_rad),
        }
    }

    /// A vehicle heading along the road: [`RoadPose::new`] with yaw 0, bit for bit (cos 0 = 1
    /// and sin 0 = 0 exactly), without computing them (once per traffic vehicle and tick).
    pub fn road_aligned(front_m: f64, lateral_m: f64) -> Self {
        Self {
            reference: Point2::new(front_m, lateral_m),
            yaw_rad: 0.0,
            heading: UnitComplex::identity(),
        }
    }

    /// Front bumper along the route [m].
    pub fn front_m(&self) -> f64 {
        self.reference.x
    }

    /// Lateral position of the centre [m].
    pub fn lateral_m(&self) -> f64 {
        self.reference.y
    }

    /// Heading relative to the road [rad].
    pub fn yaw_rad(&self) -> f64 {
        self.yaw_rad
    }

    /// Heading relative to the road as a rotation.
    pub fn heading(&self) -> UnitComplex<f64> {
        self.heading
    }

    /// The same pose `dx_m` further along the route.
    pub fn moved_along_m(&self, dx_m: f64) -> Self {
        Self {
            reference: self.reference + Vector2::new(dx_m, 0.0),
            ..*self
        }
    }

    /// The centre of a vehicle `length_m` long [m]: half a length behind the front bumper
    /// along the heading, at the lateral position of the reference.
    pub fn centre(&self, length_m: f64) -> Point2<f64> {
        Point2::new(
            self.reference.x - 0.5 * length_m * self.heading.cos_angle(),
            self.reference.y,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keeps_the_recorded_values_exactly() {
        let yaw = 0.054_321_f64;
        let p = RoadPose::new(1234.567, 5.25, yaw);
        assert_eq!(
            (p.front_m(), p.lateral_m(), p.yaw_rad()),
            (1234.567, 5.25, yaw)
        );
        assert!((p.heading().angle() - yaw).abs() < 1e-15);
        assert_eq!(p.moved_along_m(2.5).front_m(), 1234.567 + 2.5);
        assert_eq!(p.moved_along_m(2.5).lateral_m(), 5.25);
    }

    #[test]
    fn road_aligned_is_yaw_zero_bit_for_bit() {
        let (a, b) = (
            RoadPose::road_aligned(12.5, -1.75),
            RoadPose::new(12.5, -1.75, 0.0),
        );
        assert_eq!(a, b);
        let bits = |p: &RoadPose| {
            let h = p.heading();
            (
                h.cos_angle().to_bits(),
                h.sin_angle().to_bits(),
                p.yaw_rad().to_bits(),
            )
        };
        assert_eq!(bits(&a), bits(&b));
    }

    #[test]
    fn centre_is_half_a_length_behind_along_the_heading() {
        let aligned = RoadPose::road_aligned(100.0, 1.75);
        assert_eq!(aligned.centre(4.8), Point2::new(97.6, 1.75));
        let yawed = RoadPose::new(100.0, 1.75, 0.1);
        let c = yawed.centre(4.8);
        assert!((c.x - (100.0 - 2.4 * 0.1f64.cos())).abs() < 1e-12);
        assert_eq!(c.y, 1.75);
    }
}
