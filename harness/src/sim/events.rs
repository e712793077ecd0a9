//! The `/events` channel: one-line records of what happened in a run (start, lane changes,
//! fallbacks, errors, arrival).

use crate::recorder::{Channel, RecordError, Recorder};

use super::messages::EventMsg;

/// Writes events of one kind of message to the run's `/events` channel.
#[derive(Debug, Clone, Copy)]
pub struct Events {
    channel: Channel,
}

impl Events {
    pub fn new(channel: Channel) -> Self {
        Self { channel }
    }

    /// An event `kind` with `text` at `time_s`.
    pub fn emit(
        &self,
        rec: &mut Recorder,
        time_s: f64,
        kind: &'static str,
        text: String,
    ) -> Result<(), RecordError> {
        self.emit_with(rec, time_s, kind, text, serde_json::Value::Null)
    }

    /// An event with structured `data` (written unless null).
    pub fn emit_with(
        &self,
        rec: &mut Recorder,
        time_s: f64,
        kind: &'static str,
        text: String,
        data: serde_json::Value,
    ) -> Result<(), RecordError> {
        rec.write(
            self.channel,
            time_s,
            &EventMsg {
                time_s,
                kind,
                text,
                data,
            },
        )
    }
}
