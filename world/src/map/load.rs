//! Loading and checking map files.

use std::path::{Path, PathBuf};

use super::error::Checker;
use super::file::{MapFile, ScriptedFile, SegmentFile, VehicleKind};
use super::{
    DEFAULT_LANE_WIDTH_M, EgoStart, Exit, Map, MapError, Profile, ScriptedVehicle, Segment,
    SegmentKind, Signal, SignalPlan, lanes,
};
use crate::units::{grade_pct_to_rad, kmh_to_mps};

/// Largest lane count accepted.
pub const MAX_LANES: i64 = 8;
/// Largest speed limit accepted [km/h].
pub const MAX_SPEED_LIMIT_KMH: f64 = 200.0;
/// Largest absolute grade accepted [%].
pub const MAX_GRADE_PCT: f64 = 20.0;
/// Largest absolute curvature accepted [1/m] (radius 10 m).
pub const MAX_CURVATURE_1PM: f64 = 0.1;
/// Largest segment length accepted \[m\].
pub const MAX_SEGMENT_LENGTH_M: f64 = 200_000.0;
/// Largest map file accepted \[bytes\] (4 MiB; the bundled maps are under 13 kB).
pub const MAX_MAP_FILE_BYTES: u64 = 4 << 20;
/// Largest number of route segments accepted (the bundled maps have at most 12).
pub const MAX_SEGMENTS: usize = 1_000;
/// Largest number of scripted vehicles accepted.
pub const MAX_SCRIPTED: usize = 1_000;
/// Largest number of lane slowdowns accepted.
pub const MAX_SLOWDOWNS: usize = 1_000;
/// Default scripted car length \[m\] and width \[m\].
pub const CAR_LENGTH_M: f64 = 4.5;
/// Default car width \[m\].
pub const CAR_WIDTH_M: f64 = 1.8;
/// Default truck length \[m\].
pub const TRUCK_LENGTH_M: f64 = 12.0;
/// Default truck width \[m\].
pub const TRUCK_WIDTH_M: f64 = 2.5;

impl Map {
    /// Reads and checks a map file.
    pub fn load(path: impl AsRef<Path>) -> Result<Map, MapError> {
        let path = path.as_ref();
        let text = super::error::read_limited(path, MAX_MAP_FILE_BYTES, "a map file")?;
        Self::from_toml_str(&text, path)
    }

    /// Parses and checks map text; `file` is used in error messages only.
    pub fn from_toml_str(text: &str, file: impl AsRef<Path>) -> Result<Map, MapError> {
        let file: PathBuf = file.as_ref().to_path_buf();
        if text.len() as u64 > MAX_MAP_FILE_BYTES {
            return Err(MapError::TooLarge {
                file,
                bytes: text.len() as u64,
                limit_bytes: MAX_MAP_FILE_BYTES,
                what: "a map file",
            });
        }
        let raw: MapFile =
            toml::from_str(text).map_err(|e| MapError::from_toml(file.clone(), text, &e))?;
        check(raw, &Checker { file: &file })
    }
}

fn check(raw: MapFile, c: &Checker<'_>) -> Result<Map, MapError> {
    let lane_width_m = raw.lane_width_m.unwrap_or(DEFAULT_LANE_WIDTH_M);
    c.range("lane_width_m", lane_width_m, 2.5, 5.0, "m")?;
    if raw.segment.is_empty() {
        return Err(c.invalid(
            "segment",
            "the route has no segments",
            "one or more [[segment]] tables",
        ));
    }
    for (field, n, max) in [
        ("segment", raw.segment.len(), MAX_SEGMENTS),
        ("scripted", raw.scripted.len(), MAX_SCRIPTED),
        ("lane_slowdown", raw.lane_slowdown.len(), MAX_SLOWDOWNS),
    ] {
        if n > max {
            return Err(c.invalid(
                field,
                format!("{n} [[{field}]] tables"),
                format!("at most {max}"),
            ));
        }
    }
    let mut segments = Vec::with_capacity(raw.segment.len());
    let mut signals = Vec::new();
    let mut start = 0.0;
    for (i, sf) in raw.segment.iter().enumerate() {
        let seg = check_segment(i, sf, start, c, &mut signals)?;
        start = seg.end_m;
        segments.push(seg);
    }
    check_sequence(&segments, c)?;
    signals.sort_by(|a: &Signal, b: &Signal| a.stop_line_m.total_cmp(&b.stop_line_m));
    for (id, g) in signals.iter_mut().enumerate() {
        g.id = id;
    }
    let length = start;
    let lane_intervals = lanes::build_intervals(&segments);

    let mut map = Map {
        name: raw.name,
        description: raw.description,
        synthetic: raw.synthetic,
        lane_width_m,
        background_traffic: raw.background_traffic,
        ego_start: EgoStart {
            s_m: 0.0,
            lane: 0,
            speed_mps: 0.0,
        },
        segments,
        signals,
        scripted: Vec::new(),
        lane_slowdowns: Vec::new(),
        lane_intervals,
    };

    // Ego start.
    if !(raw.ego.start_s_m.is_finite() && raw.ego.start_s_m >= 0.0 && raw.ego.start_s_m < length) {
        return Err(c.invalid(
            "ego.start_s_m",
            format!(
                "start at {} m is not before the route end at {length} m (the run would \"arrive\" \
                 having driven 0 m)",
                raw.ego.start_s_m
            ),
            format!("0 <= start_s_m < {length} m"),
        ));
    }
    c.range(
        "ego.start_speed_kmh",
        raw.ego.start_speed_kmh,
        0.0,
        MAX_SPEED_LIMIT_KMH,
        "km/h",
    )?;
    let lane = check_lane(
        &map,
        "ego.start_lane",
        raw.ego.start_lane,
        raw.ego.start_s_m,
        c,
    )?;
    map.ego_start = EgoStart {
        s_m: raw.ego.start_s_m,
        lane,
        speed_mps: kmh_to_mps(raw.ego.start_speed_kmh),
    };

    for (i, sf) in raw.scripted.iter().enumerate() {
        let v = check_scripted(&map, i, sf, c)?;
        map.scripted.push(v);
    }
    check_no_overlap_at_start(&map.scripted, c)?;
    for (i, z) in raw.lane_slowdown.iter().enumerate() {
        let z = super::slowdown::check_slowdown(&map, i, z, c)?;
        map.lane_slowdowns.push(z);
    }
    Ok(map)
}

fn check_segment(
    i: usize,
    sf: &SegmentFile,
    start: f64,
    c: &Checker<'_>,
    signals: &mut Vec<Signal>,
) -> Result<Segment, MapError> {
    let f = |name: &str| format!("segment[{i}].{name}");
    c.positive(&f("length_m"), sf.length_m, MAX_SEGMENT_LENGTH_M, "m")?;
    if !(1..=MAX_LANES).contains(&sf.lanes) {
        return Err(c.invalid(
            f("lanes"),
            format!("{} lanes", sf.lanes),
            format!("1 to {MAX_LANES}"),
        ));
    }
    c.positive(
        &f("speed_limit_kmh"),
        sf.speed_limit_kmh,
        MAX_SPEED_LIMIT_KMH,
        "km/h",
    )?;
    let len = sf.length_m;

    // Grade profile.
    let mut gs = Vec::new();
    let mut gv = Vec::new();
    for (j, p) in sf.grade.iter().enumerate() {
        let field = f(&format!("grade[{j}]"));
        let value = match (p.grade_pct, p.grade_rad) {
            (Some(pct), None) => {
                c.range(
                    &format!("{field}.grade_pct"),
                    pct,
                    -MAX_GRADE_PCT,
                    MAX_GRADE_PCT,
                    "%",
                )?;
                grade_pct_to_rad(pct)
            }
            (None, Some(rad)) => {
                let lim = grade_pct_to_rad(MAX_GRADE_PCT);
                c.range(&format!("{field}.grade_rad"), rad, -lim, lim, "rad")?;
                rad
            }
            _ => {
                return Err(c.invalid(
                    field,
                    "needs exactly one of grade_pct and grade_rad",
                    "either grade_pct (percent) or grade_rad (radians)",
                ));
            }
        };
        gs.push(p.s_m);
        gv.push(value);
    }
    check_breakpoints(&f("grade"), &gs, len, c)?;

    let mut cs = Vec::new();
    let mut cv = Vec::new();
    for (j, p) in sf.curvature.iter().enumerate() {
        c.range(
            &f(&format!("curvature[{j}].curvature_1pm")),
            p.curvature_1pm,
            -MAX_CURVATURE_1PM,
            MAX_CURVATURE_1PM,
            "1/m",
        )?;
        cs.push(p.s_m);
        cv.push(p.curvature_1pm);
    }
    check_breakpoints(&f("curvature"), &cs, len, c)?;

    // Signals: arterials only, stop line inside the segment, a consistent plan.
    if !sf.signal.is_empty() && sf.kind != SegmentKind::Arterial {
        return Err(c.invalid(
            f("signal"),
            format!("signals on a {} segment", sf.kind.as_str()),
            "signals only on arterial segments",
        ));
    }
    for (j, g) in sf.signal.iter().enumerate() {
        let gf = |n: &str| f(&format!("signal[{j}].{n}"));
        if !(g.stop_line_m.is_finite() && g.stop_line_m > 0.0 && g.stop_line_m < len) {
            return Err(c.invalid(
                gf("stop_line_m"),
                format!("stop line at {} m is outside its segment", g.stop_line_m),
                format!("strictly between 0 and the segment length {len} m"),
            ));
        }
        c.positive(&gf("cycle_s"), g.cycle_s, 600.0, "s")?;
        c.positive(
            &gf("green_s"),
            g.green_s,
            g.cycle_s,
            "s (at most the cycle)",
        )?;
        c.range(&gf("yellow_s"), g.yellow_s, 0.0, 10.0, "s")?;
        if g.green_s + g.yellow_s > g.cycle_s {
            return Err(c.invalid(
                gf("yellow_s"),
                format!(
                    "green {} s + yellow {} s exceed the cycle {} s",
                    g.green_s, g.yellow_s, g.cycle_s
                ),
                "green_s + yellow_s <= cycle_s",
            ));
        }
        if !(g.offset_s.is_finite() && g.offset_s >= 0.0 && g.offset_s < g.cycle_s) {
            return Err(c.invalid(
                gf("offset_s"),
                format!("offset {} s", g.offset_s),
                format!("0 <= offset_s < cycle_s ({} s)", g.cycle_s),
            ));
        }
        signals.push(Signal {
            id: 0,
            name: g
                .name
                .clone()
                .unwrap_or_else(|| format!("segment[{i}].signal[{j}]")),
            stop_line_m: start + g.stop_line_m,
            segment: i,
            plan: SignalPlan {
                cycle_s: g.cycle_s,
                green_s: g.green_s,
                yellow_s: g.yellow_s,
                offset_s: g.offset_s,
            },
        });
    }

    // Exits: highways only, inside the segment.
    if !sf.exit.is_empty() && sf.kind != SegmentKind::Highway {
        return Err(c.invalid(
            f("exit"),
            format!("exits on a {} segment", sf.kind.as_str()),
            "exits only on highway segments (the exit the route takes is the following off_ramp)",
        ));
    }
    let mut exits = Vec::new();
    for (j, e) in sf.exit.iter().enumerate() {
        if !(e.at_m.is_finite() && e.at_m > 0.0 && e.at_m < len) {
            return Err(c.invalid(
                f(&format!("exit[{j}].at_m")),
                format!("exit at {} m is outside its segment", e.at_m),
                format!("strictly between 0 and the segment length {len} m"),
            ));
        }
        c.range(
            &f(&format!("exit[{j}].exit_share")),
            e.exit_share,
            0.0,
            1.0,
            "(a share)",
        )?;
        exits.push(Exit {
            name: e
                .name
                .clone()
                .unwrap_or_else(|| format!("segment[{i}].exit[{j}]")),
            at_m: start + e.at_m,
            exit_share: e.exit_share,
        });
    }

    Ok(Segment {
        index: i,
        kind: sf.kind,
        name: sf.name.clone().unwrap_or_else(|| format!("segment[{i}]")),
        start_m: start,
        end_m: start + len,
        lanes: sf.lanes as u8,
        speed_limit_mps: kmh_to_mps(sf.speed_limit_kmh),
        grade_rad: Profile::new(gs, gv),
        curvature_1pm: Profile::new(cs, cv),
        exits,
    })
}

/// Profile breakpoints must be finite, within the segment and strictly increasing.
fn check_breakpoints(field: &str, s: &[f64], len: f64, c: &Checker<'_>) -> Result<(), MapError> {
    for (j, &x) in s.iter().enumerate() {
        if !(x.is_finite() && (0.0..=len).contains(&x)) {
            return Err(c.invalid(
                format!("{field}[{j}].s_m"),
                format!("breakpoint at {x} m is outside its segment"),
                format!("0 to the segment length {len} m (segment-relative)"),
            ));
        }
        if j > 0 && x <= s[j - 1] {
            return Err(c.invalid(
                format!("{field}[{j}].s_m"),
                format!("breakpoint at {x} m does not come after the previous one at {} m (non-monotonic profile)", s[j - 1]),
                "strictly increasing s_m",
            ));
        }
    }
    Ok(())
}

/// Ramps must connect to highways: an on_ramp is followed by a highway, an off_ramp follows one.
fn check_sequence(segments: &[Segment], c: &Checker<'_>) -> Result<(), MapError> {
    for (i, seg) in segments.iter().enumerate() {
        match seg.kind {
            SegmentKind::OnRamp
                if segments.get(i + 1).map(|n| n.kind) != Some(SegmentKind::Highway) =>
            {
                return Err(c.invalid(
                    format!("segment[{i}].kind"),
                    "an on_ramp that does not lead onto a highway",
                    "on_ramp directly followed by a highway segment",
                ));
            }
            SegmentKind::OffRamp if i == 0 || segments[i - 1].kind != SegmentKind::Highway => {
                return Err(c.invalid(
                    format!("segment[{i}].kind"),
                    "an off_ramp that does not leave a highway",
                    "off_ramp directly after a highway segment",
                ));
            }
            _ => {}
        }
    }
    Ok(())
}

fn check_lane(map: &Map, field: &str, lane: i64, s: f64, c: &Checker<'_>) -> Result<u8, MapError> {
    let lanes = map.segment_at(s).lanes;
    if lane < 0 || lane >= i64::from(lanes) {
        return Err(c.invalid(
            field,
            format!("unknown lane {lane} at s = {s} m"),
            format!(
                "0 (rightmost) to {} (the road has {lanes} lanes there)",
                lanes - 1
            ),
        ));
    }
    Ok(lane as u8)
}

fn check_scripted(
    map: &Map,
    i: usize,
    sf: &ScriptedFile,
    c: &Checker<'_>,
) -> Result<ScriptedVehicle, MapError> {
    let f = |n: &str| format!("scripted[{i}].{n}");
    if sf.kind == VehicleKind::Ego {
        return Err(c.invalid(f("kind"), "kind \"ego\"", "\"car\" or \"truck\""));
    }
    let length = map.length_m();
    if !(sf.start_s_m.is_finite() && sf.start_s_m >= 0.0 && sf.start_s_m < length) {
        return Err(c.invalid(
            f("start_s_m"),
            format!("start at {} m is outside the route", sf.start_s_m),
            format!("0 <= start_s_m < {length} m"),
        ));
    }
    let lane = check_lane(map, &f("lane"), sf.lane, sf.start_s_m, c)?;
    let (ts, vs): (Vec<f64>, Vec<f64>) = match (sf.speed_kmh, sf.schedule.is_empty()) {
        (Some(v), true) => {
            c.range(&f("speed_kmh"), v, 0.0, MAX_SPEED_LIMIT_KMH, "km/h")?;
            (vec![0.0], vec![kmh_to_mps(v)])
        }
        (None, false) => {
            let mut ts = Vec::new();
            let mut vs = Vec::new();
            for (j, p) in sf.schedule.iter().enumerate() {
                c.range(
                    &f(&format!("schedule[{j}].speed_kmh")),
                    p.speed_kmh,
                    0.0,
                    MAX_SPEED_LIMIT_KMH,
                    "km/h",
                )?;
                if !(p.t_s.is_finite() && p.t_s >= 0.0) || (j > 0 && p.t_s <= ts[j - 1]) {
                    return Err(c.invalid(
                        f(&format!("schedule[{j}].t_s")),
                        format!("time {} s is negative or not after the previous one", p.t_s),
                        "t_s >= 0, strictly increasing",
                    ));
                }
                ts.push(p.t_s);
                vs.push(kmh_to_mps(p.speed_kmh));
            }
            (ts, vs)
        }
        _ => {
            return Err(c.invalid(
                format!("scripted[{i}]"),
                "needs exactly one of speed_kmh and schedule",
                "speed_kmh = <fixed speed> or schedule = [{ t_s, speed_kmh }, …]",
            ));
        }
    };
    let (dl, dw) = if sf.kind == VehicleKind::Truck {
        (TRUCK_LENGTH_M, TRUCK_WIDTH_M)
    } else {
        (CAR_LENGTH_M, CAR_WIDTH_M)
    };
    let length_m = sf.length_m.unwrap_or(dl);
    let width_m = sf.width_m.unwrap_or(dw);
    c.range(&f("length_m"), length_m, 2.0, 25.0, "m")?;
    c.range(&f("width_m"), width_m, 1.0, 3.0, "m")?;
    let oscillation = match &sf.oscillation {
        Some(o) => Some(super::script::check_oscillation(&f("oscillation"), o, c)?),
        None => None,
    };
    let mut braking = Vec::with_capacity(sf.braking.len());
    for (j, b) in sf.braking.iter().enumerate() {
        braking.push(super::script::check_braking(
            map,
            &f(&format!("braking[{j}]")),
            b,
            c,
        )?);
    }
    Ok(ScriptedVehicle {
        name: sf.name.clone().unwrap_or_else(|| format!("scripted[{i}]")),
        kind: sf.kind,
        lane,
        start_s_m: sf.start_s_m,
        schedule: Profile::new(ts, vs),
        length_m,
        width_m,
        oscillation,
        braking,
    })
}

/// Scripted vehicles in the same lane must not overlap at t = 0: each occupies
/// `[start_s_m - length_m, start_s_m]` (front-bumper position).
fn check_no_overlap_at_start(v: &[ScriptedVehicle], c: &Checker<'_>) -> Result<(), MapError> {
    let mut order: Vec<usize> = (0..v.len()).collect();
    order.sort_by(|&a, &b| {
        (v[a].lane, v[a].start_s_m)
            .partial_cmp(&(v[b].lane, v[b].start_s_m))
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    for w in order.windows(2) {
        let (behind, ahead) = (&v[w[0]], &v[w[1]]);
        if behind.lane == ahead.lane && ahead.start_s_m - ahead.length_m < behind.start_s_m {
            let (first, second) = (w[0].min(w[1]), w[0].max(w[1]));
            return Err(c.invalid(
                format!("scripted[{second}].start_s_m"),
                format!(
                    "{} (front at {} m, length {} m) and {} (front at {} m, length {} m) \
                     overlap in lane {} at t = 0",
                    v[first].name,
                    v[first].start_s_m,
                    v[first].length_m,
                    v[second].name,
                    v[second].start_s_m,
                    v[second].length_m,
                    ahead.lane
                ),
                "vehicles in the same lane at least their length apart (front to front)",
            ));
        }
    }
    Ok(())
}
