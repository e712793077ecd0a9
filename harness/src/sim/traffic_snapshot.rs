//! The traffic as the safety monitor sees it between planner ticks: every vehicle's footprint
//! captured at the tick, moved on at its speed for the FMU steps until the next tick.

use multicruise_world::World;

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
                    Footprint {
                        front_m: tv.s_m,
                        length_m: tv.length_m,
                        y_m: tv.lateral_m,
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
                    front_m: extrapolate_front_m(f.front_m, f.v_mps, since_tick_s),
                    ..*f
                },
            )
        })
    }
}

/// Position [m] after `dt_s` at constant speed `v_mps` from `front_m`.
fn extrapolate_front_m(front_m: f64, v_mps: f64, dt_s: f64) -> f64 {
    front_m + v_mps * dt_s
}
