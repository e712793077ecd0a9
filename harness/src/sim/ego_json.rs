//! `/ego/state`'s and `/ego/fmu`'s JSON written straight into the recorder's buffer: byte for
//! byte what serde_json writes for an [`EgoStateMsg`] / [`FmuOutputsMsg`] through
//! [`crate::recorder::encode_json`] (tested against it below, proptest), without the
//! serializer's per-field work (the keys are literal bytes; each number goes through
//! [`write_number`], the one formatting `/scene` uses).

use serde_json::ser::{CompactFormatter, Formatter};

use super::messages::{EgoStateMsg, FmuOutputsMsg};
use super::scene_json::write_number;

/// Writes `m` as JSON into `out` (appended), numbers rounded to `float_digits` significant
/// digits if given.
pub fn write_ego_state(
    out: &mut Vec<u8>,
    m: &EgoStateMsg,
    float_digits: Option<u32>,
) -> serde_json::Result<()> {
    let num = |out: &mut Vec<u8>, key: &[u8], x: f64| {
        out.extend_from_slice(key);
        write_number(out, x, float_digits);
    };
    num(out, b"{\"time_s\":", m.time_s);
    num(out, b",\"s_m\":", m.s_m);
    num(out, b",\"v_mps\":", m.v_mps);
    num(out, b",\"a_mps2\":", m.a_mps2);
    num(out, b",\"accel_cmd_mps2\":", m.accel_cmd_mps2);
    out.extend_from_slice(b",\"lane\":");
    write_u8(out, m.lane);
    out.extend_from_slice(b",\"target_lane\":");
    match m.target_lane {
        Some(l) => write_u8(out, l),
        None => out.extend_from_slice(b"null"),
    }
    num(out, b",\"lateral_m\":", m.lateral_m);
    num(out, b",\"yaw_rad\":", m.yaw_rad);
    num(out, b",\"grade_rad\":", m.grade_rad);
    num(out, b",\"speed_limit_mps\":", m.speed_limit_mps);
    out.push(b'}');
    Ok(())
}

/// A lane number as serde_json writes a `u8`.
fn write_u8(out: &mut Vec<u8>, x: u8) {
    CompactFormatter
        .write_u8(out, x)
        .expect("writing to a Vec cannot fail");
}

/// Writes `m` as JSON into `out` (appended), numbers rounded to `float_digits` significant
/// digits if given (the signal names escaped as serde_json escapes them).
pub fn write_fmu_outputs(
    out: &mut Vec<u8>,
    m: &FmuOutputsMsg<'_>,
    float_digits: Option<u32>,
) -> serde_json::Result<()> {
    out.extend_from_slice(b"{\"time_s\":");
    write_number(out, m.time_s, float_digits);
    out.extend_from_slice(b",\"signals\":{");
    for (i, (name, &x)) in m.signals.iter().enumerate() {
        if i > 0 {
            out.push(b',');
        }
        serde_json::to_writer(&mut *out, name)?;
        out.push(b':');
        write_number(out, x, float_digits);
    }
    out.extend_from_slice(b"}}");
    Ok(())
}

#[cfg(test)]
mod tests {
    use std::collections::BTreeMap;

    use proptest::prelude::*;

    use super::*;
    use crate::recorder::encode_json;

    /// Any f64 bit pattern, with the specials and run-like values over-represented.
    fn number() -> impl Strategy<Value = f64> {
        prop_oneof![
            any::<u64>().prop_map(f64::from_bits),
            -1e5..1e5f64,
            Just(f64::NAN),
            Just(f64::INFINITY),
            Just(-0.0),
            Just(0.0),
            Just(1e-300),
        ]
    }

    const DIGITS: [Option<u32>; 4] = [None, Some(1), Some(6), Some(17)];

    proptest! {
        #[test]
        fn ego_state_is_serde_jsons_bytes(
            x in proptest::collection::vec(number(), 9),
            lane in any::<u8>(),
            target_lane in proptest::option::of(any::<u8>()),
        ) {
            let m = EgoStateMsg {
                time_s: x[0],
                s_m: x[1],
                v_mps: x[2],
                a_mps2: x[3],
                accel_cmd_mps2: x[4],
                lane,
                target_lane,
                lateral_m: x[5],
                yaw_rad: x[6],
                grade_rad: x[7],
                speed_limit_mps: x[8],
            };
            for digits in DIGITS {
                let mut want = Vec::new();
                encode_json(&mut want, &m, digits).unwrap();
                let mut got = b"kept".to_vec();
                write_ego_state(&mut got, &m, digits).unwrap();
                prop_assert_eq!(&got[..4], b"kept");
                prop_assert_eq!(
                    String::from_utf8_lossy(&got[4..]),
                    String::from_utf8_lossy(&want)
                );
            }
        }

        #[test]
        fn fmu_outputs_are_serde_jsons_bytes(
            t in number(),
            signals in proptest::collection::vec(("[a-z_\"\\\\\u{1}é]{0,12}", number()), 0..8),
        ) {
            let names: Vec<String> = signals.iter().map(|(n, _)| n.clone()).collect();
            let map: BTreeMap<&str, f64> = names
                .iter()
                .zip(&signals)
                .map(|(n, (_, x))| (n.as_str(), *x))
                .collect();
            let m = FmuOutputsMsg { time_s: t, signals: map };
            for digits in DIGITS {
                let mut want = Vec::new();
                encode_json(&mut want, &m, digits).unwrap();
                let mut got = Vec::new();
                write_fmu_outputs(&mut got, &m, digits).unwrap();
                prop_assert_eq!(
                    String::from_utf8_lossy(&got),
                    String::from_utf8_lossy(&want)
                );
            }
        }
    }
}
