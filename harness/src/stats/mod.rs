//! The one home of every figure computed from run results: unit constants and conversions
//! ([`units`]), relative change ([`relative`]), mean and spread over seeds ([`spread`]) and the
//! kinetic-energy correction of fuel ([`energy`]) and the fuel–time trade ([`trade`]). `scenario`, `cycle`, `suite`, `report` and
//! `regress` all compute their figures here, so that a sign or an argument order is decided once.
//!
//! Sign convention of every relative figure in this product:
//! `relative_pct(value, reference) = (value − reference) / reference · 100 %`. For relative fuel
//! the value is MultiCruise's fuel and the reference the baseline's, so **negative = saving**;
//! for a regression the value is the new run and the reference the baseline run, so
//! **positive = worse**.

pub mod energy;
pub mod relative;
pub mod spread;
pub mod trade;
pub mod units;

pub use energy::ke_corrected_fuel_g;
pub use relative::relative_pct;
pub use spread::Spread;
