//! `/scene`'s JSON written straight into the recorder's buffer: byte for byte what serde_json
//! writes for a [`SceneUpdate`] through [`crate::recorder::encode_json`] (tested against it
//! below), without the serializer's per-field work (the keys are literal bytes; each number
//! is rounded and formatted by the same functions). A scene is the largest message of a
//! `default` recording: two or three dozen cubes every half second.

use serde_json::ser::{CompactFormatter, Formatter};

use super::messages::{Color, Cube, FoxTime, Quat, SceneEntity, SceneUpdate, Vec3};
use crate::recorder::{encode_json, round_significant};

/// Writes `scene` as JSON into `out` (appended), numbers rounded to `float_digits`
/// significant digits if given. The parts this harness never fills (deletions, metadata) go
/// through serde_json when they are not empty.
pub fn write_scene(
    out: &mut Vec<u8>,
    scene: &SceneUpdate,
    float_digits: Option<u32>,
) -> serde_json::Result<()> {
    if !scene.deletions.is_empty() || scene.entities.iter().any(|e| !e.metadata.is_empty()) {
        let mut json = Vec::new();
        encode_json(&mut json, scene, float_digits)?;
        out.extend_from_slice(&json);
        return Ok(());
    }
    let mut w = SceneWriter {
        out,
        float_digits,
        memo: NumberMemo::default(),
    };
    w.raw(b"{\"deletions\":[],\"entities\":[");
    for (i, e) in scene.entities.iter().enumerate() {
        if i > 0 {
            w.raw(b",");
        }
        w.entity(e)?;
    }
    w.raw(b"]}");
    Ok(())
}

/// A number as serde_json writes it through the recorder's formatter
/// ([`crate::recorder::encode_json`]): `null` when not finite, else rounded to `float_digits`
/// significant digits (if given) and in the shortest form.
pub(super) fn write_number(out: &mut Vec<u8>, x: f64, float_digits: Option<u32>) {
    if !x.is_finite() {
        out.extend_from_slice(b"null");
        return;
    }
    let rounded = match float_digits {
        Some(d) => round_significant(x, d),
        None => x,
    };
    CompactFormatter
        .write_f64(out, rounded)
        .expect("writing to a Vec cannot fail");
}

struct SceneWriter<'a> {
    out: &'a mut Vec<u8>,
    float_digits: Option<u32>,
    memo: NumberMemo,
}

/// Slots of a [`NumberMemo`] (a power of two).
const MEMO_SLOTS: usize = 32;

/// The text of numbers already written in one scene, direct-mapped by their bits: most of a
/// cube's numbers (its size, orientation, colour and height) repeat from cube to cube, and
/// their rounding and formatting is most of the cost of a scene.
struct NumberMemo {
    /// Per slot: the number's bits and its text (`len` 0: empty).
    slots: [(u64, u8, [u8; 32]); MEMO_SLOTS],
}

impl Default for NumberMemo {
    fn default() -> Self {
        Self {
            slots: [(0, 0, [0; 32]); MEMO_SLOTS],
        }
    }
}

impl NumberMemo {
    fn slot(bits: u64) -> usize {
        ((bits ^ (bits >> 29)).wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 59) as usize % MEMO_SLOTS
    }

    fn get(&self, bits: u64) -> Option<&[u8]> {
        let (b, len, text) = &self.slots[Self::slot(bits)];
        (*len > 0 && *b == bits).then(|| &text[..usize::from(*len)])
    }

    /// Remembers `text` for `bits` (a text longer than a slot is not remembered).
    fn put(&mut self, bits: u64, text: &[u8]) {
        if let Ok(len) = u8::try_from(text.len()) {
            if (1..=32).contains(&len) {
                let slot = &mut self.slots[Self::slot(bits)];
                slot.0 = bits;
                slot.1 = len;
                slot.2[..text.len()].copy_from_slice(text);
            }
        }
    }
}

impl SceneWriter<'_> {
    fn raw(&mut self, bytes: &[u8]) {
        self.out.extend_from_slice(bytes);
    }

    /// A number as serde_json writes it through the recorder's formatter: `null` when not
    /// finite, else rounded (if the channel rounds) and in the shortest form.
    fn number(&mut self, x: f64) {
        if !x.is_finite() {
            self.raw(b"null");
            return;
        }
        let bits = x.to_bits();
        if let Some(text) = self.memo.get(bits) {
            self.out.extend_from_slice(text);
            return;
        }
        let start = self.out.len();
        write_number(self.out, x, self.float_digits);
        self.memo.put(bits, &self.out[start..]);
    }

    /// `key` (the bytes up to and including the colon) and the number `x`.
    fn field(&mut self, key: &[u8], x: f64) {
        self.raw(key);
        self.number(x);
    }

    fn string(&mut self, s: &str) -> serde_json::Result<()> {
        serde_json::to_writer(&mut *self.out, s)
    }

    fn time(&mut self, t: &FoxTime) {
        self.raw(b"{\"sec\":");
        CompactFormatter
            .write_u64(self.out, t.sec)
            .expect("writing to a Vec cannot fail");
        self.raw(b",\"nsec\":");
        CompactFormatter
            .write_u32(self.out, t.nsec)
            .expect("writing to a Vec cannot fail");
        self.raw(b"}");
    }

    fn entity(&mut self, e: &SceneEntity) -> serde_json::Result<()> {
        self.raw(b"{\"timestamp\":");
        self.time(&e.timestamp);
        self.raw(b",\"frame_id\":");
        self.string(e.frame_id)?;
        self.raw(b",\"id\":");
        self.string(&e.id)?;
        self.raw(b",\"lifetime\":");
        self.time(&e.lifetime);
        self.raw(if e.frame_locked {
            b",\"frame_locked\":true,\"metadata\":[],\"cubes\":["
        } else {
            b",\"frame_locked\":false,\"metadata\":[],\"cubes\":["
        });
        for (i, c) in e.cubes.iter().enumerate() {
            if i > 0 {
                self.raw(b",");
            }
            self.cube(c);
        }
        // `UnusedPrimitives`: every array empty (its fields are `[(); 0]`).
        self.raw(
            b"],\"arrows\":[],\"spheres\":[],\"cylinders\":[],\"lines\":[],\"triangles\":[],\
              \"texts\":[],\"models\":[]}",
        );
        Ok(())
    }

    fn vec3(&mut self, v: &Vec3) {
        self.field(b"{\"x\":", v.x);
        self.field(b",\"y\":", v.y);
        self.field(b",\"z\":", v.z);
        self.raw(b"}");
    }

    fn quat(&mut self, q: &Quat) {
        self.field(b"{\"x\":", q.x);
        self.field(b",\"y\":", q.y);
        self.field(b",\"z\":", q.z);
        self.field(b",\"w\":", q.w);
        self.raw(b"}");
    }

    fn color(&mut self, c: &Color) {
        self.field(b"{\"r\":", c.r);
        self.field(b",\"g\":", c.g);
        self.field(b",\"b\":", c.b);
        self.field(b",\"a\":", c.a);
        self.raw(b"}");
    }

    fn cube(&mut self, c: &Cube) {
        self.raw(b"{\"pose\":{\"position\":");
        self.vec3(&c.pose.position);
        self.raw(b",\"orientation\":");
        self.quat(&c.pose.orientation);
        self.raw(b"},\"size\":");
        self.vec3(&c.size);
        self.raw(b",\"color\":");
        self.color(&c.color);
        self.raw(b"}");
    }
}

#[cfg(test)]
mod tests {
    use proptest::prelude::*;

    use super::super::messages::{
        CAR_COLOR, KeyValue, Pose, UnusedPrimitives, round_cm, vehicle_cube,
    };
    use super::*;

    fn scene(
        t_s: f64,
        cubes: Vec<Cube>,
        frame_locked: bool,
        metadata: Vec<KeyValue>,
    ) -> SceneUpdate {
        SceneUpdate {
            deletions: Vec::new(),
            entities: vec![SceneEntity {
                timestamp: FoxTime::from_s(t_s),
                frame_id: "road",
                id: "world".into(),
                lifetime: FoxTime { sec: 0, nsec: 0 },
                frame_locked,
                metadata,
                cubes,
                unused: UnusedPrimitives::default(),
            }],
        }
    }

    fn assert_same(s: &SceneUpdate) {
        for digits in [None, Some(1), Some(6), Some(7), Some(15), Some(17)] {
            let mut want = Vec::new();
            encode_json(&mut want, s, digits).unwrap();
            let mut got = Vec::new();
            write_scene(&mut got, s, digits).unwrap();
            assert_eq!(
                String::from_utf8(got).unwrap(),
                String::from_utf8(want).unwrap(),
                "{digits:?}"
            );
        }
    }

    fn any_f64() -> impl Strategy<Value = f64> {
        prop_oneof![
            -1e6..1e6f64,
            any::<f64>(),
            Just(0.0),
            Just(-0.0),
            Just(1.0),
            Just(0.1),
            Just(f64::NAN),
            Just(f64::INFINITY),
            Just(f64::MAX),
        ]
    }

    fn any_cube() -> impl Strategy<Value = Cube> {
        prop::collection::vec(any_f64(), 14).prop_map(|x| Cube {
            pose: Pose {
                position: Vec3 {
                    x: x[0],
                    y: x[1],
                    z: x[2],
                },
                orientation: Quat {
                    x: x[3],
                    y: x[4],
                    z: x[5],
                    w: x[6],
                },
            },
            size: Vec3 {
                x: x[7],
                y: x[8],
                z: x[9],
            },
            color: Color {
                r: x[10],
                g: x[11],
                b: x[12],
                a: x[13],
            },
        })
    }

    proptest! {
        /// Any numbers (NaN, infinities, the largest, ties, decade edges), any number of cubes,
        /// every digit count: serde_json's bytes.
        #[test]
        fn the_scene_is_serde_jsons_bytes(
            t_s in 0.0..1e5f64,
            cubes in prop::collection::vec(any_cube(), 0..6),
            frame_locked in any::<bool>(),
        ) {
            assert_same(&scene(t_s, cubes, frame_locked, Vec::new()));
        }
    }

    #[test]
    fn a_run_like_scene_and_the_parts_left_to_serde_are_serde_jsons_bytes() {
        let cubes: Vec<Cube> = (0..30)
            .map(|i| {
                let s = 12_345.678 + 7.3 * f64::from(i);
                vehicle_cube(
                    s,
                    4.8,
                    round_cm(1.75 + 3.5 * f64::from(i % 3)),
                    1.85,
                    0.0,
                    CAR_COLOR,
                )
            })
            .collect();
        assert_same(&scene(1234.5, cubes.clone(), false, Vec::new()));
        // Numbers a few ulps apart (exact texts differ), far more than the memo has slots:
        // every slot is shared, and each must still be the number's own text.
        let neighbours: Vec<Cube> = (0..40u64)
            .map(|i| {
                let ulps = |k: u64| f64::from_bits(12.5f64.to_bits() + 14 * i + k);
                let mut c = cubes[0];
                c.pose.position = Vec3 {
                    x: ulps(0),
                    y: ulps(1),
                    z: ulps(2),
                };
                c.size = Vec3 {
                    x: ulps(3),
                    y: ulps(4),
                    z: ulps(5),
                };
                c.color = Color {
                    r: ulps(6),
                    g: ulps(7),
                    b: ulps(8),
                    a: ulps(9),
                };
                c
            })
            .collect();
        assert_same(&scene(2.0, neighbours, false, Vec::new()));
        let metadata = vec![KeyValue {
            key: "k\"ey".into(),
            value: "v\\al".into(),
        }];
        assert_same(&scene(0.0, cubes.clone(), false, metadata));
        let mut with_deletions = scene(3.0, cubes, true, Vec::new());
        with_deletions
            .deletions
            .push(serde_json::json!({"type": 1, "x": 0.123_456_789}));
        assert_same(&with_deletions);
        let mut strange = scene(3.0, Vec::new(), false, Vec::new());
        strange.entities[0].id = "quote \" and \u{1}".into();
        strange.entities.push(strange.entities[0].clone());
        assert_same(&strange);
    }
}
