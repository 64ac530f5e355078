//! The game's sinks, in the order each event reaches them: the summary,
//! the scoring books, the interval an outside controller is playing (once
//! it took control), and the trace (when one is written).

use super::books::Books;
use super::events::{Event, IntervalEvents, Sink, TraceWriter};
use super::summary::SummaryBook;
use super::trace::Record;
use std::io::Write;

/// The game's sinks, in the order each event reaches them.
pub(super) struct Sinks<'a> {
    summary: SummaryBook,
    books: Books,
    /// The events of the interval being played, under outside control.
    interval: Option<IntervalEvents>,
    trace: Option<TraceWriter<'a>>,
}

impl<'a> Sinks<'a> {
    /// The summary's and the books' sinks, and the trace writer on `trace`
    /// when there is one.
    pub(super) fn new(
        summary: SummaryBook,
        books: Books,
        trace: Option<&'a mut dyn Write>,
    ) -> Self {
        Sinks {
            summary,
            books,
            interval: None,
            trace: trace.map(TraceWriter::new),
        }
    }

    /// Gives `event` to every sink.
    pub(super) fn take(&mut self, event: &Event) -> std::io::Result<()> {
        let interval = self.interval.as_mut().map(|s| s as &mut dyn Sink);
        let trace = self.trace.as_mut().map(|s| s as &mut dyn Sink);
        let sinks = [
            Some(&mut self.summary as &mut dyn Sink),
            Some(&mut self.books),
            interval,
            trace,
        ];
        for sink in sinks.into_iter().flatten() {
            sink.take(event)?;
        }
        Ok(())
    }

    /// The summary so far.
    pub(super) fn summary(&self) -> &SummaryBook {
        &self.summary
    }

    /// The scoring books so far.
    pub(super) fn books(&self) -> &Books {
        &self.books
    }

    /// Whether a trace is being written.
    pub(super) fn traces(&self) -> bool {
        self.trace.is_some()
    }

    /// From now on, keep the events of each interval (outside control).
    pub(super) fn keep_intervals(&mut self) {
        self.interval.get_or_insert_with(IntervalEvents::default);
    }

    /// The events kept since the last call (none without outside control).
    pub(super) fn take_interval(&mut self) -> Vec<Record> {
        self.interval
            .as_mut()
            .map(IntervalEvents::take)
            .unwrap_or_default()
    }

    /// Flushes the trace.
    pub(super) fn flush(&mut self) -> std::io::Result<()> {
        match &mut self.trace {
            Some(t) => t.flush(),
            None => Ok(()),
        }
    }
}
