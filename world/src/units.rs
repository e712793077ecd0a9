//! Unit conversions at the edge (file formats use km/h, %, km); everything inside is SI.

/// km/h → m/s.
pub fn kmh_to_mps(kmh: f64) -> f64 {
    kmh / 3.6
}

/// m/s → km/h.
pub fn mps_to_kmh(mps: f64) -> f64 {
    mps * 3.6
}

/// Grade in percent (rise over run × 100) → angle in rad.
pub fn grade_pct_to_rad(pct: f64) -> f64 {
    (pct / 100.0).atan()
}
