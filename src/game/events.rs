//! The game's one event stream: what an event is and what a sink does with
//! it. Every record a step produces, and the one fact only the books need,
//! goes to every sink in turn (`sinks.rs`): the summary (`summary.rs`), the
//! scoring books (`books.rs`), the interval an outside controller is
//! playing, and the trace writer (both here). The phases of a step make
//! events; they never update a sink's state themselves, so the trace, the
//! summary and a controller's interval cannot disagree.

use super::trace::Record;
use std::io::Write;

/// What the game tells its sinks.
// Made and taken at once, never stored: boxing the record would only add an
// allocation per event.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, PartialEq)]
pub(super) enum Event {
    /// A trace record.
    Record(Record),
    /// An investigation succeeded (SPEC §6): its own sensor made the k-th
    /// distinct detection of the track it was sent to, in time. Not a
    /// trace record of its own: the trace shows it as that detection.
    InvestigationSucceeded,
}

/// One consumer of the stream.
pub(super) trait Sink {
    /// Takes one event, in the order the game made them.
    fn take(&mut self, event: &Event) -> std::io::Result<()>;
}

/// Writes every trace record as one line of JSON.
pub(super) struct TraceWriter<'a> {
    out: &'a mut dyn Write,
}

impl<'a> TraceWriter<'a> {
    /// A writer of trace records on `out`.
    pub(super) fn new(out: &'a mut dyn Write) -> Self {
        TraceWriter { out }
    }

    /// Flushes what was written.
    pub(super) fn flush(&mut self) -> std::io::Result<()> {
        self.out.flush()
    }
}

impl Sink for TraceWriter<'_> {
    fn take(&mut self, event: &Event) -> std::io::Result<()> {
        let Event::Record(record) = event else {
            return Ok(());
        };
        // Test builds check that serde's `type` is the listed name (both are
        // derived, configured separately).
        #[cfg(test)]
        assert_eq!(
            serde_json::to_value(record).unwrap()["type"],
            <&str>::from(record)
        );
        serde_json::to_writer(&mut *self.out, record).map_err(std::io::Error::from)?;
        self.out.write_all(b"\n")
    }
}

/// The events an outside controller is told of after each interval:
/// detections, deployments, captures and escapes, as the trace writes them.
#[derive(Default)]
pub(super) struct IntervalEvents {
    events: Vec<Record>,
}

impl IntervalEvents {
    /// The events kept since the last call.
    pub(super) fn take(&mut self) -> Vec<Record> {
        std::mem::take(&mut self.events)
    }
}

impl Sink for IntervalEvents {
    fn take(&mut self, event: &Event) -> std::io::Result<()> {
        if let Event::Record(
            record @ (Record::Detection { .. }
            | Record::Deploy { .. }
            | Record::Capture { .. }
            | Record::Escape { .. }),
        ) = event
        {
            self.events.push(record.clone());
        }
        Ok(())
    }
}
