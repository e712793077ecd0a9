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
    sequence: u32,
    /// The simulated second (log time / 1 s) of the open chunk.
    chunk_second: u64,
}

/// Log time [ns] per chunk at most: one simulated second.
pub const CHUNK_PERIOD_NS: u64 = 1_000_000_000;

/// The writer options of every run file (also used to rewrite a repaired one).
pub fn write_options() -> mcap::WriteOptions {
    mcap::WriteOptions::new()
        .compression(Some(mcap::Compression::Zstd))
        .compression_threads(0)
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
            sequence: 0,
            chunk_second: 0,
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
    /// `schema_name` (e.g. `foxglove.SceneUpdate`, which Foxglove recognises by name).
    pub fn add_channel(
        &mut self,
        topic: &str,
        schema_name: &str,
        schema_json: &str,
    ) -> Result<Channel, RecordError> {
        let writer = self.writer();
        let schema_id = writer
            .add_schema(schema_name, "jsonschema", schema_json.as_bytes())
            .and_then(|schema_id| writer.add_channel(schema_id, topic, "json", &BTreeMap::new()));
        let id = schema_id.map_err(|e| self.mcap_error(e))?;
        self.topics.insert(id, topic.to_owned());
        self.counts.entry(topic.to_owned()).or_insert(0);
        Ok(Channel { id })
    }

    /// Writes one message at simulation time `time_s`.
    pub fn write<T: Serialize>(
        &mut self,
        channel: Channel,
        time_s: f64,
        message: &T,
    ) -> Result<(), RecordError> {
        let topic = self.topics.get(&channel.id).cloned().unwrap_or_default();
        let data = serde_json::to_vec(message).map_err(|source| RecordError::Encode {
            path: self.path.clone(),
            topic: topic.clone(),
            source,
        })?;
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
        let result = self.writer().write_to_known_channel(&header, &data);
        result.map_err(|e| self.mcap_error(e))?;
        *self.counts.entry(topic).or_insert(0) += 1;
        Ok(())
    }

    /// Messages written so far, per topic.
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
