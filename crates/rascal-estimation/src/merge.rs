//! Timestamp order out of arrival order. Sensors arrive on their own clocks and links: a
//! GPS fix can reach the log after IMU samples stamped later than it. Each stream is given
//! in arrival order; a message is held in a buffer until `window_s` has passed on the
//! arrival clock (the latest stamp seen on its stream), then released in stamp order. A
//! message stamped before one already released arrived too late: it is rejected and
//! counted, never applied out of order. A non-finite stamp is rejected too.
//!
//! An unbounded window sorts the whole log; the default (0.5 s) is what a live robot
//! could afford.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// One message: which stream, and its index in that stream.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub struct Slot {
    pub stream: usize,
    pub index: usize,
}

/// Processing order and what was left out.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Merged {
    pub order: Vec<Slot>,
    /// Arrived more than the window after a later-stamped message was processed.
    pub late: Vec<Slot>,
    /// NaN or infinite stamps.
    pub bad_stamp: Vec<Slot>,
    /// Stamps far from their stream's clock that the next message does not confirm (one
    /// message dated years ahead, or one from 1970 before the rest).
    pub future_stamp: Vec<Slot>,
}

/// A stamp this far from its stream's clock is a jump: real (a logging gap) when the
/// stream's next message agrees with it, else an outlier [s].
pub const JUMP_S: f64 = 10.0;

/// The finite stamps after `index`.
fn finite_after(stamps: &[f64], index: usize) -> impl Iterator<Item = f64> + '_ {
    stamps[index + 1..].iter().copied().filter(|t| t.is_finite())
}

/// Stamps of a total order (NaN excluded beforehand).
#[derive(Debug, Clone, Copy)]
struct Key(f64, Slot);

impl PartialEq for Key {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other).is_eq()
    }
}

impl Eq for Key {}

impl PartialOrd for Key {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Key {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.0.total_cmp(&other.0).then(self.1.cmp(&other.1))
    }
}

/// What a stream's clock says of a message arriving live.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// In order: process it.
    Take,
    /// Stamped before what the stream already gave.
    Late,
    /// Far ahead of the stream's clock and not (yet) confirmed by the next message.
    Future,
    /// NaN or infinite.
    BadStamp,
}

/// The streaming form of [`merge`]'s stamp check, for one stream's messages as they
/// arrive (a running robot): a stamp behind the stream's clock is late; one more than
/// [`JUMP_S`] ahead of it is held as a suspect and rejected, and a real jump (a logging
/// gap) is taken from the next message that agrees with the suspect.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StreamClock {
    clock: f64,
    suspect: Option<f64>,
}

impl Default for StreamClock {
    fn default() -> Self {
        Self { clock: f64::NEG_INFINITY, suspect: None }
    }
}

impl StreamClock {
    pub fn admit(&mut self, t: f64) -> Verdict {
        if !t.is_finite() {
            return Verdict::BadStamp;
        }
        if t < self.clock {
            return Verdict::Late;
        }
        if self.clock.is_finite() && t - self.clock > JUMP_S {
            let confirmed = self.suspect.is_some_and(|s| (t - s).abs() <= JUMP_S);
            if !confirmed {
                self.suspect = Some(t);
                return Verdict::Future;
            }
        }
        self.suspect = None;
        self.clock = t;
        Verdict::Take
    }
}

/// Merges `streams` (stamps [s], each in arrival order) with a reorder buffer of `window_s`.
pub fn merge(streams: &[&[f64]], window_s: f64) -> Merged {
    let mut merged = Merged::default();
    // (arrival clock, slot): the arrival clock of a message is the latest stamp its stream
    // had shown when it came.
    let mut arrivals: Vec<(f64, Slot)> = Vec::with_capacity(streams.iter().map(|s| s.len()).sum());
    for (stream, stamps) in streams.iter().enumerate() {
        let mut clock = f64::NEG_INFINITY;
        for (index, &t) in stamps.iter().enumerate() {
            let slot = Slot { stream, index };
            if !t.is_finite() {
                merged.bad_stamp.push(slot);
                continue;
            }
            let mut after = finite_after(stamps, index);
            let outlier = if clock.is_finite() {
                // Ahead of the clock by more than a jump, and the next message stays behind.
                t - clock > JUMP_S && after.next().is_none_or(|n| (n - t).abs() > JUMP_S)
            } else {
                // The first message: behind the rest by more than a jump (a stamp from
                // before the clock was set), where the next two agree with each other.
                match (after.next(), after.next()) {
                    (Some(n), Some(m)) => n - t > JUMP_S && (m - n).abs() <= JUMP_S,
                    _ => false,
                }
            };
            if outlier {
                merged.future_stamp.push(slot);
                continue;
            }
            clock = clock.max(t);
            arrivals.push((clock, slot));
        }
    }
    arrivals.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    let mut buffer: BinaryHeap<Reverse<Key>> = BinaryHeap::new();
    let mut released = f64::NEG_INFINITY;
    let mut release = |key: Key, merged: &mut Merged| {
        if key.0 < released {
            merged.late.push(key.1);
        } else {
            released = key.0;
            merged.order.push(key.1);
        }
    };
    for (clock, slot) in arrivals {
        buffer.push(Reverse(Key(streams[slot.stream][slot.index], slot)));
        while let Some(Reverse(head)) = buffer.peek().copied() {
            if head.0 > clock - window_s {
                break;
            }
            buffer.pop();
            release(head, &mut merged);
        }
    }
    while let Some(Reverse(head)) = buffer.pop() {
        release(head, &mut merged);
    }
    merged
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stamps(m: &Merged, streams: &[&[f64]]) -> Vec<f64> {
        m.order.iter().map(|s| streams[s.stream][s.index]).collect()
    }

    #[test]
    fn in_order_streams_interleave_by_stamp_with_ties_by_stream() {
        let (a, b): (&[f64], &[f64]) = (&[0.0, 1.0, 2.0], &[0.5, 1.0]);
        let m = merge(&[a, b], 0.5);
        assert_eq!(stamps(&m, &[a, b]), vec![0.0, 0.5, 1.0, 1.0, 2.0]);
        assert_eq!(m.order[2], Slot { stream: 0, index: 1 });
        assert!(m.late.is_empty());
    }

    #[test]
    fn a_message_late_within_the_window_is_reordered_beyond_it_rejected() {
        // Stream 1's 0.8 arrives after stream 1 had shown 1.0 (0.2 s late): buffered.
        let (a, b): (&[f64], &[f64]) = (&[0.0, 0.5, 1.0, 1.5, 2.0, 2.5], &[1.0, 0.8]);
        let m = merge(&[a, b], 0.5);
        assert_eq!(stamps(&m, &[a, b]), vec![0.0, 0.5, 0.8, 1.0, 1.0, 1.5, 2.0, 2.5]);
        // Its 0.1 arrives after 1.0 on stream 1, long after 0.5 on stream 0 was released.
        let b: &[f64] = &[1.0, 0.1];
        let m = merge(&[a, b], 0.5);
        assert_eq!(m.late, vec![Slot { stream: 1, index: 1 }]);
        assert_eq!(m.order.len(), 7);
        // An unbounded window sorts everything.
        assert!(merge(&[a, b], f64::INFINITY).late.is_empty());
    }

    #[test]
    fn a_stamp_years_away_is_rejected_and_its_stream_goes_on() {
        // One IMU sample dated 2036 in a 2026 log, and a first one from 1970.
        let base = 1.767e9;
        let mut a: Vec<f64> = (0..100).map(|k| base + 0.01 * k as f64).collect();
        a[40] = base + 3.2e8;
        a[0] = 0.0;
        let m = merge(&[&a], 0.5);
        assert_eq!(m.future_stamp, vec![Slot { stream: 0, index: 0 }, Slot { stream: 0, index: 40 }]);
        assert!(m.late.is_empty());
        assert_eq!(m.order.len(), 98);
        // A real gap (the next message agrees) is kept.
        let gap: Vec<f64> = (0..10).map(|k| if k < 5 { k as f64 } else { 100.0 + k as f64 }).collect();
        let m = merge(&[&gap], 0.5);
        assert!(m.future_stamp.is_empty() && m.order.len() == 10);
    }

    #[test]
    fn a_live_stream_clock_rejects_an_outlier_and_follows_a_real_gap() {
        let mut c = StreamClock::default();
        let take = |c: &mut StreamClock, t| c.admit(t);
        assert_eq!(take(&mut c, 100.0), Verdict::Take);
        assert_eq!(take(&mut c, 100.1), Verdict::Take);
        assert_eq!(take(&mut c, 1e9), Verdict::Future); // one stamped decades ahead
        assert_eq!(take(&mut c, 100.2), Verdict::Take); // the stream goes on
        assert_eq!(take(&mut c, 100.15), Verdict::Late);
        assert_eq!(take(&mut c, 160.0), Verdict::Future); // a 60 s gap: held ...
        assert_eq!(take(&mut c, 160.2), Verdict::Take); // ... and followed
        assert_eq!(take(&mut c, f64::NAN), Verdict::BadStamp);
    }

    #[test]
    fn non_finite_stamps_are_rejected() {
        let a: &[f64] = &[0.0, f64::NAN, 1.0];
        let m = merge(&[a], 0.5);
        assert_eq!(m.bad_stamp, vec![Slot { stream: 0, index: 1 }]);
        assert_eq!(m.order.len(), 2);
    }
}
