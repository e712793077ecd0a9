//! Repairing the MCAP file of a worker that died mid-run.
//!
//! The recorder ends a chunk at least once per simulated second ([`crate::recorder`]), so a
//! killed worker leaves a file whose complete chunks hold everything up to the last second
//! before the fault, followed by at most one unfinished chunk. [`repair`] reads the complete
//! records (the Rust `mcap` crate's streaming reader, which stops at the first incomplete one),
//! writes them into a fresh file with the same options, adds an `/events` message of kind
//! `error` naming the cause, finishes it (summary, index, footer) and renames it over the
//! broken file.

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;

/// What a repaired file holds.
#[derive(Debug, Clone, Default)]
pub struct Salvage {
    /// Messages kept per topic (without the added error event).
    pub counts: BTreeMap<String, u64>,
    /// Log time of the last kept message [s].
    pub last_time_s: f64,
    /// The last `/ego/state` and `/ego/fmu` messages, as JSON.
    pub last_ego_state: Option<serde_json::Value>,
    pub last_fmu: Option<serde_json::Value>,
}

/// Errors of a repair, naming the file.
#[derive(Debug, thiserror::Error)]
pub enum RepairError {
    #[error("cannot read {path}: {}", super::atomic::describe_io(source))]
    Read {
        path: std::path::PathBuf,
        source: std::io::Error,
    },
    #[error("cannot repair MCAP file {path}: {message}")]
    Mcap {
        path: std::path::PathBuf,
        message: String,
    },
    #[error(transparent)]
    Write(#[from] super::atomic::WriteError),
}

const EVENTS_SCHEMA: &str = r#"{"title":"multicruise.Event","type":"object","properties":{"time_s":{"type":"number"},"kind":{"type":"string"},"text":{"type":"string"}},"required":["time_s","kind","text"]}"#;

/// Rewrites `path` as a finished MCAP file with every complete message plus an `/events` error
/// message `text` at the last kept time (or `event_time_s` if later and given).
pub fn repair(path: &Path, text: &str, event_time_s: Option<f64>) -> Result<Salvage, RepairError> {
    let bytes = match std::fs::read(path) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Vec::new(),
        Err(source) => {
            return Err(RepairError::Read {
                path: path.to_owned(),
                source,
            });
        }
    };
    let merr = |e: mcap::McapError| RepairError::Mcap {
        path: path.to_owned(),
        message: e.to_string(),
    };
    let tmp = super::atomic::temp_path(path);
    let file = super::atomic::create_output(&tmp).map_err(|source| super::atomic::WriteError {
        path: path.to_owned(),
        step: "create",
        source,
    })?;
    let mut w = crate::recorder::write_options()
        .create(std::io::BufWriter::new(file))
        .map_err(merr)?;
    let mut salvage = Salvage::default();
    let mut events: Option<Arc<mcap::Channel<'static>>> = None;
    let mut last_sequence = 0u32;
    if let Ok(stream) =
        mcap::MessageStream::new_with_options(&bytes, mcap::read::Options::IgnoreEndMagic.into())
    {
        for m in stream {
            let Ok(m) = m else { break };
            w.write(&m).map_err(merr)?;
            let topic = m.channel.topic.clone();
            *salvage.counts.entry(topic.clone()).or_insert(0) += 1;
            salvage.last_time_s = salvage.last_time_s.max(m.log_time as f64 * 1e-9);
            last_sequence = last_sequence.max(m.sequence);
            match topic.as_str() {
                "/ego/state" => salvage.last_ego_state = serde_json::from_slice(&m.data).ok(),
                "/ego/fmu" => salvage.last_fmu = serde_json::from_slice(&m.data).ok(),
                "/events" if events.is_none() => {
                    events = Some(Arc::new(mcap::Channel {
                        id: m.channel.id,
                        topic: m.channel.topic.clone(),
                        schema: m.channel.schema.as_ref().map(|s| {
                            Arc::new(mcap::Schema {
                                id: s.id,
                                name: s.name.clone(),
                                encoding: s.encoding.clone(),
                                data: std::borrow::Cow::Owned(s.data.to_vec()),
                            })
                        }),
                        message_encoding: m.channel.message_encoding.clone(),
                        metadata: m.channel.metadata.clone(),
                    }));
                }
                _ => {}
            }
        }
    }
    let events = match events {
        Some(c) => c,
        None => {
            let schema = w
                .add_schema("multicruise.Event", "jsonschema", EVENTS_SCHEMA.as_bytes())
                .map_err(merr)?;
            let id = w
                .add_channel(schema, "/events", "json", &BTreeMap::new())
                .map_err(merr)?;
            Arc::new(mcap::Channel {
                id,
                topic: "/events".into(),
                schema: Some(Arc::new(mcap::Schema {
                    id: schema,
                    name: "multicruise.Event".into(),
                    encoding: "jsonschema".into(),
                    data: std::borrow::Cow::Owned(EVENTS_SCHEMA.as_bytes().to_vec()),
                })),
                message_encoding: "json".into(),
                metadata: BTreeMap::new(),
            })
        }
    };
    let t = event_time_s.map_or(salvage.last_time_s, |e| e.max(salvage.last_time_s));
    let data = serde_json::to_vec(&serde_json::json!({
        "time_s": t, "kind": "error", "text": text
    }))
    .expect("event serialises");
    let log_time = crate::recorder::log_time_ns(t);
    w.write(&mcap::Message {
        channel: events,
        sequence: last_sequence.wrapping_add(1),
        log_time,
        publish_time: log_time,
        data: std::borrow::Cow::Owned(data),
    })
    .map_err(merr)?;
    w.finish().map_err(merr)?;
    let mut inner = w.into_inner();
    std::io::Write::flush(&mut inner).map_err(|source| super::atomic::WriteError {
        path: path.to_owned(),
        step: "write",
        source,
    })?;
    drop(inner);
    super::atomic::persist(&tmp, path)?;
    Ok(salvage)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::recorder::Recorder;

    #[test]
    fn a_truncated_file_keeps_its_complete_chunks_and_gets_the_error_event() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("run.mcap");
        let mut rec = Recorder::create(&p).unwrap();
        let ch = rec.add_channel("/x", "x", r#"{"type":"object"}"#).unwrap();
        for k in 0..250 {
            rec.write(ch, k as f64 * 0.01, &serde_json::json!({ "k": k }))
                .unwrap();
        }
        // The worker is killed: nothing of the open chunk (2.0 … 2.49 s) reached the file.
        std::mem::forget(rec);
        let s = repair(&p, "FMU crashed", None).unwrap();
        assert_eq!(s.counts["/x"], 200, "the two complete seconds are kept");
        let bytes = std::fs::read(&p).unwrap();
        let summary = mcap::Summary::read(&bytes).unwrap().expect("finished");
        assert_eq!(summary.stats.unwrap().message_count, 201);
    }

    #[test]
    fn a_missing_file_becomes_a_file_with_the_event_only() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("run.mcap");
        let s = repair(&p, "FMU crashed", Some(0.0)).unwrap();
        assert!(s.counts.is_empty());
        let bytes = std::fs::read(&p).unwrap();
        let summary = mcap::Summary::read(&bytes).unwrap().expect("finished");
        assert_eq!(summary.stats.unwrap().message_count, 1);
    }
}
