//! The run recorder: every step of a co-simulation run as JSON messages in an MCAP file.
//!
//! Log time is *simulation* time (ns), never the wall clock, so that two runs with the same inputs
//! give byte-identical files. Compression is single-threaded zstd for the same reason.
//! The file is always finished (summary and index written): explicitly by [`Recorder::finish`],
//! or by `Drop` when a run ends early through an error or a panic that unwinds.
//!
//! Crash safety: a chunk ends (and is written out) whenever a message's log time enters a new
//! simulated second, so a process killed mid-run leaves complete chunks up to the last whole
//! second; [`crate::supervise::repair`] turns them into a finished file. The cost is one integer
//! comparison per message and one chunk write per simulated second.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use serde::Serialize;

/// Errors of the recorder, naming the file.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    #[error("cannot create MCAP file {path}: {source}")]
    Create {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("MCAP file {path}: {source}")]
    Mcap {
        path: PathBuf,
        source: mcap::McapError,
    },
    #[error(
        "cannot write MCAP file {path}: {}",
        crate::supervise::atomic::describe_io(source)
    )]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("MCAP file {path}: cannot encode a {topic} message as JSON: {source}")]
    Encode {
        path: PathBuf,
        topic: String,
        source: serde_json::Error,
    },
}

/// A channel added to a [`Recorder`]: JSON messages with a JSON schema.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Channel {
    id: u16,
}

/// Writes JSON-encoded messages with JSON schemas to an MCAP file.
pub struct Recorder {
    path: PathBuf,
    writer: Option<mcap::Writer<BufWriter<File>>>,
    topics: BTreeMap<u16, String>,
    counts: BTreeMap<String, u64>,
    /// Per channel: its period and when its next message is due (log time [ns]).
    gates: BTreeMap<u16, Gate>,
    sequence: u32,
    /// The simulated second (log time / 1 s) of the open chunk.
    chunk_second: u64,
    /// The JSON of the message being written, reused from message to message.
    buffer: Vec<u8>,
}

/// A channel's decimation: a message is written when its log time reaches `next_ns`, which then
/// moves to the next multiple of `period_ns` (so samples lie on a fixed grid: 0, 0.1 s, …).
#[derive(Debug, Clone, Copy)]
struct Gate {
    period_ns: u64,
    next_ns: u64,
    /// Significant digits of every number written (`None`: the shortest exact form).
    float_digits: Option<u32>,
}

/// How a channel is recorded.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ChannelOptions {
    /// A message is recorded only when its simulation time reaches the next multiple of this
    /// period [s] (0: every message); the others are dropped.
    pub period_s: f64,
    /// Numbers are written rounded to this many significant digits (`None`: exact, the shortest
    /// form that reads back as the same `f64`).
    pub float_digits: Option<u32>,
}

/// `x` rounded to `digits` significant digits (decimal, round half to even as `format!` does).
pub fn round_significant(x: f64, digits: u32) -> f64 {
    if !x.is_finite() || x == 0.0 || digits == 0 {
        return x;
    }
    fast_round_significant(x, digits).unwrap_or_else(|| exact_round_significant(x, digits))
}

/// Powers of ten that are exact in an `f64` (10^0 … 10^22).
const EXACT_POWERS_OF_TEN: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// [`round_significant`] in floating point, where it provably gives the same value as the
/// decimal text (`None` elsewhere: a value at a rounding tie, a mantissa outside its decade
/// (`log10` a decade off), or a power of ten beyond 10^22). `|x|` is scaled by one exact power
/// of ten to a mantissa `m` (one correctly rounded operation, so monotonic; its exact value
/// `m*`). Every `n + ½` and the decade's ends `10^(d−1)`, `10^d` are exact `f64`s for
/// `d ≤ 15`, so `m` lies on the same side of each as `m*` or on it: unless `m` is a tie,
/// `m.round()` is the integer that the exact decimal rounding of `m*` gives (up to `10^d`
/// where `m*` rounds into the next decade, the same value). At the lower end, `m = 10^(d−1)`
/// may stand for an `m*` just below it (the decade below, error at most `10^(d−1)·2^−53`,
/// under 0.012): that rounds to `10^(d−1)` too, the grid there being 0.1. That integer (below
/// 2^53) times or over the exact power is one correctly rounded operation: the `f64` nearest
/// to the decimal, which is what parsing its text gives.
fn fast_round_significant(x: f64, digits: u32) -> Option<f64> {
    if digits > 15 {
        return None;
    }
    let a = x.abs();
    let decade = a.log10().floor();
    if !decade.is_finite() {
        return None;
    }
    // x = m · 10^k with m in [10^(digits−1), 10^digits).
    let k = decade as i32 - (digits as i32 - 1);
    let power = *EXACT_POWERS_OF_TEN.get(k.unsigned_abs() as usize)?;
    let m = if k >= 0 { a / power } else { a * power };
    let (low, high) = (
        EXACT_POWERS_OF_TEN[digits as usize - 1],
        EXACT_POWERS_OF_TEN[digits as usize],
    );
    // A log10 a decade off: the exact path.
    if !(m >= low && m < high) {
        return None;
    }
    let n = m.round();
    if ((m - m.floor()) - 0.5).abs() < 1e-6 {
        return None;
    }
    let r = if k >= 0 { n * power } else { n / power };
    Some(if x < 0.0 { -r } else { r })
}

/// [`round_significant`] through the decimal text `{:.*e}` (Rust's exact formatting) and back.
fn exact_round_significant(x: f64, digits: u32) -> f64 {
    // The text fits a stack buffer for any sensible digit count (no allocation per number);
    // a longer one takes the same text through a String.
    let mut buf = [0u8; 48];
    let mut cursor = std::io::Cursor::new(&mut buf[..]);
    if std::io::Write::write_fmt(
        &mut cursor,
        format_args!("{:.*e}", (digits - 1) as usize, x),
    )
    .is_ok()
    {
        let n = cursor.position() as usize;
        return std::str::from_utf8(&buf[..n])
            .ok()
            .and_then(|t| t.parse().ok())
            .unwrap_or(x);
    }
    let text = format!("{:.*e}", (digits - 1) as usize, x);
    text.parse().unwrap_or(x)
}

/// JSON without whitespace whose numbers are rounded to a number of significant digits.
struct RoundingFormatter {
    digits: u32,
}

impl serde_json::ser::Formatter for RoundingFormatter {
    fn write_f64<W: ?Sized + std::io::Write>(
        &mut self,
        writer: &mut W,
        value: f64,
    ) -> std::io::Result<()> {
        let rounded = round_significant(value, self.digits);
        serde_json::ser::CompactFormatter.write_f64(writer, rounded)
    }

    fn write_f32<W: ?Sized + std::io::Write>(
        &mut self,
        writer: &mut W,
        value: f32,
    ) -> std::io::Result<()> {
        self.write_f64(writer, f64::from(value))
    }
}

/// `message` as JSON, numbers rounded to `float_digits` significant digits if given.
#[cfg(test)]
fn encode<T: Serialize>(message: &T, float_digits: Option<u32>) -> serde_json::Result<Vec<u8>> {
    let mut out = Vec::new();
    encode_into(&mut out, message, float_digits)?;
    Ok(out)
}

/// `message` as JSON into `out` (cleared first), numbers rounded to `float_digits` significant
/// digits if given: what every channel records.
pub fn encode_json<T: Serialize + ?Sized>(
    out: &mut Vec<u8>,
    message: &T,
    float_digits: Option<u32>,
) -> serde_json::Result<()> {
    encode_into(out, message, float_digits)
}

/// [`encode_json`].
fn encode_into<T: Serialize + ?Sized>(
    out: &mut Vec<u8>,
    message: &T,
    float_digits: Option<u32>,
) -> serde_json::Result<()> {
    out.clear();
    match float_digits {
        None => serde_json::to_writer(out, message),
        Some(digits) => {
            let mut ser = serde_json::Serializer::with_formatter(out, RoundingFormatter { digits });
            message.serialize(&mut ser)
        }
    }
}

impl Gate {
    fn due(&self, log_time_ns: u64) -> bool {
        log_time_ns >= self.next_ns
    }

    fn advance(&mut self, log_time_ns: u64) {
        self.next_ns = match self.period_ns {
            0 => log_time_ns,
            p => (log_time_ns / p + 1) * p,
        };
    }
}

/// Log time [ns] per chunk at most: one simulated second.
pub const CHUNK_PERIOD_NS: u64 = 1_000_000_000;

/// zstd level of every run file. Chosen by measurement (`harness/benches/mcap_levels.rs`,
/// its output): with one chunk per simulated second, level 9 writes 4 % more than level 19 in
/// a twentieth of the encoding time, and 4–6 % less than levels 1–3.
pub const ZSTD_LEVEL: u32 = 9;

/// Uncompressed size [bytes] at which a chunk ends before its simulated second is over. A second of
/// a `default` recording is far smaller, so in practice chunks end at the second boundaries;
/// the cap bounds the memory of a `full` one.
pub const CHUNK_SIZE_BYTES: u64 = 4 * 1024 * 1024;

/// The writer options of every run file (also used to rewrite a repaired one).
pub fn write_options() -> mcap::WriteOptions {
    write_options_with(ZSTD_LEVEL, Some(CHUNK_SIZE_BYTES))
}

/// [`write_options`] with another zstd level and chunk size (for the benchmark that chose them).
pub fn write_options_with(zstd_level: u32, chunk_size_bytes: Option<u64>) -> mcap::WriteOptions {
    mcap::WriteOptions::new()
        .compression(Some(mcap::Compression::Zstd))
        .compression_level(zstd_level)
        .compression_threads(0)
        .chunk_size(chunk_size_bytes)
        // Message indexes (16 bytes per message) were a fifth of a `default` file; chunks of one
        // simulated second are read whole anyway, and the chunk index still locates them.
        .emit_message_indexes(false)
        .profile("")
        .library(concat!("multicruise ", env!("CARGO_PKG_VERSION")))
}

/// Simulation time in seconds as MCAP log time in nanoseconds.
pub fn log_time_ns(time_s: f64) -> u64 {
    (time_s.max(0.0) * 1e9).round() as u64
}

impl Recorder {
    /// Creates (truncates) the MCAP file at `path`.
    pub fn create(path: &Path) -> Result<Self, RecordError> {
        let file = crate::supervise::atomic::create_output(path).map_err(|source| {
            RecordError::Create {
                path: path.to_owned(),
                source,
            }
        })?;
        let writer = write_options()
            .create(BufWriter::new(file))
            .map_err(|source| RecordError::Mcap {
                path: path.to_owned(),
                source,
            })?;
        Ok(Self {
            path: path.to_owned(),
            writer: Some(writer),
            topics: BTreeMap::new(),
            counts: BTreeMap::new(),
            gates: BTreeMap::new(),
            sequence: 0,
            chunk_second: 0,
            buffer: Vec::new(),
        })
    }

    fn mcap_error(&self, source: mcap::McapError) -> RecordError {
        RecordError::Mcap {
            path: self.path.clone(),
            source,
        }
    }

    fn writer(&mut self) -> &mut mcap::Writer<BufWriter<File>> {
        self.writer
            .as_mut()
            .expect("recorder used after finish (a bug in the harness)")
    }

    /// Adds a channel on `topic` whose messages follow the JSON schema `schema_json`, named
    /// `schema_name` (e.g. `foxglove.SceneUpdate`, which Foxglove recognises by name). Every
    /// message written to it is recorded.
    pub fn add_channel(
        &mut self,
        topic: &str,
        schema_name: &str,
        schema_json: &str,
    ) -> Result<Channel, RecordError> {
        self.add_channel_with(topic, schema_name, schema_json, ChannelOptions::default())
    }

    /// [`Recorder::add_channel`] recorded as `options` say (decimated, numbers rounded).
    pub fn add_channel_with(
        &mut self,
        topic: &str,
        schema_name: &str,
        schema_json: &str,
        options: ChannelOptions,
    ) -> Result<Channel, RecordError> {
        let writer = self.writer();
        let schema_id = writer
            .add_schema(schema_name, "jsonschema", schema_json.as_bytes())
            .and_then(|schema_id| writer.add_channel(schema_id, topic, "json", &BTreeMap::new()));
        let id = schema_id.map_err(|e| self.mcap_error(e))?;
        self.topics.insert(id, topic.to_owned());
        self.counts.entry(topic.to_owned()).or_insert(0);
        let gate = Gate {
            period_ns: log_time_ns(options.period_s),
            next_ns: 0,
            float_digits: options.float_digits,
        };
        self.gates.insert(id, gate);
        Ok(Channel { id })
    }

    /// Writes a metadata record `name` (key → value), e.g. the recording level of the run.
    pub fn write_metadata(
        &mut self,
        name: &str,
        metadata: BTreeMap<String, String>,
    ) -> Result<(), RecordError> {
        let record = mcap::records::Metadata {
            name: name.to_owned(),
            metadata,
        };
        let result = self.writer().write_metadata(&record);
        result.map_err(|e| self.mcap_error(e))
    }

    /// Whether a message on `channel` at `time_s` would be recorded (its decimation).
    pub fn is_due(&self, channel: Channel, time_s: f64) -> bool {
        self.gates
            .get(&channel.id)
            .is_none_or(|g| g.due(log_time_ns(time_s)))
    }

    /// Writes one message at simulation time `time_s`, unless the channel's decimation drops it.
    pub fn write<T: Serialize>(
        &mut self,
        channel: Channel,
        time_s: f64,
        message: &T,
    ) -> Result<(), RecordError> {
        self.write_json_with(channel, time_s, |out, float_digits| {
            encode_into(out, message, float_digits)
        })
    }

    /// [`Recorder::write`] of a message whose JSON `encode` writes itself into the buffer it
    /// is given (empty), with the channel's significant digits (`None`: exact); it must write
    /// what [`encode_json`] would. Called only when the channel's decimation lets the message
    /// through.
    pub fn write_json_with(
        &mut self,
        channel: Channel,
        time_s: f64,
        encode: impl FnOnce(&mut Vec<u8>, Option<u32>) -> serde_json::Result<()>,
    ) -> Result<(), RecordError> {
        let mut float_digits = None;
        if let Some(gate) = self.gates.get_mut(&channel.id) {
            let t_ns = log_time_ns(time_s);
            if !gate.due(t_ns) {
                return Ok(());
            }
            gate.advance(t_ns);
            float_digits = gate.float_digits;
        }
        let mut data = std::mem::take(&mut self.buffer);
        data.clear();
        let encoded = encode(&mut data, float_digits);
        let result = encoded
            .map_err(|source| RecordError::Encode {
                path: self.path.clone(),
                topic: self.topics.get(&channel.id).cloned().unwrap_or_default(),
                source,
            })
            .and_then(|()| self.write_encoded(channel, time_s, &data));
        self.buffer = data;
        result
    }

    /// Writes the JSON `data` of one message on `channel` at `time_s` (already let through
    /// its decimation).
    fn write_encoded(
        &mut self,
        channel: Channel,
        time_s: f64,
        data: &[u8],
    ) -> Result<(), RecordError> {
        let header = mcap::records::MessageHeader {
            channel_id: channel.id,
            sequence: self.sequence,
            log_time: log_time_ns(time_s),
            publish_time: log_time_ns(time_s),
        };
        self.sequence = self.sequence.wrapping_add(1);
        let second = header.log_time / CHUNK_PERIOD_NS;
        if second != self.chunk_second {
            self.chunk_second = second;
            let flushed = self.writer().flush();
            flushed.map_err(|e| self.mcap_error(e))?;
        }
        let result = self.writer().write_to_known_channel(&header, data);
        result.map_err(|e| self.mcap_error(e))?;
        let topic = self.topics.get(&channel.id).map_or("", String::as_str);
        match self.counts.get_mut(topic) {
            Some(n) => *n += 1,
            None => {
                self.counts.insert(topic.to_owned(), 1);
            }
        }
        Ok(())
    }

    /// Messages written so far, per topic (after decimation).
    pub fn message_counts(&self) -> &BTreeMap<String, u64> {
        &self.counts
    }

    /// Writes the summary and index and closes the file; returns the message counts per topic.
    pub fn finish(mut self) -> Result<BTreeMap<String, u64>, RecordError> {
        self.finish_in_place()?;
        Ok(std::mem::take(&mut self.counts))
    }

    fn finish_in_place(&mut self) -> Result<(), RecordError> {
        if let Some(mut writer) = self.writer.take() {
            writer.finish().map_err(|e| self.mcap_error(e))?;
            // On disk before the summary that says the run is complete.
            let io = |source| RecordError::Io {
                path: self.path.clone(),
                source,
            };
            let file = writer
                .into_inner()
                .into_inner()
                .map_err(|e| io(e.into_error()))?;
            file.sync_all().map_err(io)?;
        }
        Ok(())
    }
}

impl Drop for Recorder {
    fn drop(&mut self) {
        // A run that ends through an error still leaves a readable, indexed file.
        let _ = self.finish_in_place();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_time_is_simulation_time_in_ns() {
        assert_eq!(log_time_ns(0.0), 0);
        assert_eq!(log_time_ns(1.5), 1_500_000_000);
        assert_eq!(log_time_ns(0.01), 10_000_000);
    }

    #[test]
    fn numbers_round_to_significant_digits() {
        assert_eq!(round_significant(16_872.534_218_7, 7), 16_872.53);
        assert_eq!(round_significant(-0.000_123_456_789, 3), -0.000_123);
        assert_eq!(round_significant(0.0, 7), 0.0);
        // The stack buffer and the String path give the same value (60 digits do not fit it).
        for x in [1.0 / 3.0, -2.5e-300, 6.02e23, 16_872.534_218_7] {
            for digits in [1, 7, 17, 30, 60] {
                let text = format!("{:.*e}", (digits - 1) as usize, x);
                assert_eq!(round_significant(x, digits), text.parse::<f64>().unwrap());
            }
        }
        let json = encode(&serde_json::json!({"v": 1.0 / 3.0, "n": 7}), Some(4)).unwrap();
        assert_eq!(String::from_utf8(json).unwrap(), r#"{"n":7,"v":0.3333}"#);
    }

    #[test]
    fn the_fast_rounding_is_the_decimal_texts_bit_for_bit() {
        // Every magnitude a run writes and then some, every digit count, the ties of `format!`
        // (half to even) and the edges of decades: the same bits as through the text.
        let mut x: u64 = 0x9E37_79B9_7F4A_7C15;
        let mut next = || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x
        };
        let mut values = vec![
            0.125, 2.5, 0.5, 1.5e-7, 999_999.5, 99_999.95, 1e22, 1e23, 9.999_995,
        ];
        // Every decade's edge and its neighbouring floats (1.0, 0.1, 1e6 … are the colours,
        // quaternions and sizes of every /scene cube), and just below the next decade.
        for e in -30..=30 {
            for edge in [10f64.powi(e), 9.999_999_999_5 * 10f64.powi(e - 1)] {
                for ulps in -3i64..=3 {
                    values.push(f64::from_bits((edge.to_bits() as i64 + ulps) as u64));
                }
            }
        }
        for _ in 0..200_000 {
            let r = next();
            let mantissa = (r >> 11) as f64 / (1u64 << 53) as f64;
            let exponent = (r % 60) as i32 - 30;
            let sign = if r & 1 == 0 { 1.0 } else { -1.0 };
            values.push(sign * (1.0 + 9.0 * mantissa) * 10f64.powi(exponent));
        }
        for &v in &values {
            for digits in 1..=17 {
                let text = format!("{:.*e}", (digits - 1) as usize, v);
                let exact: f64 = text.parse().unwrap();
                assert_eq!(
                    round_significant(v, digits).to_bits(),
                    exact.to_bits(),
                    "{v:e} to {digits} digits"
                );
            }
        }
    }

    #[test]
    fn a_decimated_channel_keeps_the_grid_and_drops_the_rest() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("run.mcap");
        let mut rec = Recorder::create(&path).unwrap();
        let options = ChannelOptions {
            period_s: 0.1,
            float_digits: None,
        };
        let ch = rec
            .add_channel_with("/x", "x", r#"{"type":"object"}"#, options)
            .unwrap();
        for k in 0..100 {
            let t = k as f64 * 0.01;
            assert_eq!(rec.is_due(ch, t), k % 10 == 0, "step {k}");
            rec.write(ch, t, &serde_json::json!({"k": k})).unwrap();
        }
        assert_eq!(rec.finish().unwrap()["/x"], 10);
    }

    #[test]
    fn a_dropped_recorder_leaves_a_finished_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("run.mcap");
        {
            let mut rec = Recorder::create(&path).unwrap();
            let ch = rec.add_channel("/x", "x", r#"{"type":"object"}"#).unwrap();
            rec.write(ch, 0.1, &serde_json::json!({"v": 1.0})).unwrap();
            // dropped without finish(), as on an error path
        }
        let bytes = std::fs::read(&path).unwrap();
        let summary = mcap::Summary::read(&bytes)
            .unwrap()
            .expect("summary written");
        assert_eq!(summary.stats.unwrap().message_count, 1);
        // MCAP files end with the magic bytes.
        assert_eq!(&bytes[bytes.len() - 8..], b"\x89MCAP0\r\n");
    }
}
