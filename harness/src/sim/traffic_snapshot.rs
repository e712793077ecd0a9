//! The traffic as the safety monitor sees it between planner ticks: every vehicle's footprint
//! captured at the tick, moved on at its speed for the FMU steps until the next tick.

use multicruise_world::World;

use super::pose::RoadPose;
use super::safety::Footprint;

/// Footprints of every traffic vehicle at the last planner tick, by vehicle id.
#[derive(Debug, Clone, Default)]
pub struct TrafficSnapshot {
    vehicles: Vec<(u64, Footprint)>,
}

impl TrafficSnapshot {
    /// The traffic of `world` now.
    pub fn capture(world: &World) -> Self {
        let vehicles = world
            .vehicles()
            .map(|tv| {
                (
                    u64::from(tv.id.0),
                    // The world gives no yaw (its lane changes are a lateral offset only).
                    Footprint {
                        pose: RoadPose::road_aligned(tv.s_m, tv.lateral_m),
                        length_m: tv.length_m,
                        width_m: tv.width_m,
                        v_mps: tv.v_mps,
                    },
                )
            })
            .collect();
        Self { vehicles }
    }

    /// The footprints `since_tick_s` after the capture, each vehicle at constant speed.
    pub fn extrapolated(&self, since_tick_s: f64) -> impl Iterator<Item = (u64, Footprint)> + '_ {
        self.vehicles.iter().map(move |(id, f)| {
            (
                *id,
                Footprint {
                    pose: f
                        .pose
                        .moved_along_m(extrapolated_advance_m(f.v_mps, since_tick_s)),
                    ..*f
                },
            )
        })
    }
}

/// Distance [m] covered in `dt_s` at constant speed `v_mps`.
fn extrapolated_advance_m(v_mps: f64, dt_s: f64) -> f64 {
    v_mps * dt_s
}
