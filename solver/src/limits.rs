//! One stop check for every long loop: the search's node loop and cut
//! rounds, strong-branching probes, the cardinality-bounded enumeration and
//! the dual simplex iterations all ask the same [`StopCheck`] whether the
//! time limit, the interrupt flag or the memory limit of the
//! [`Settings`](crate::Settings) has been reached.
//!
//! A loop whose steps are short calls [`StopCheck::poll`], which looks at
//! the clock only every [`StopCheck::with_interval`] calls; a loop whose
//! steps are long calls [`StopCheck::check`]. The resident memory is read
//! from `/proc` at most once per [`MEMORY_CHECK_PERIOD`] by each copy of the
//! check (the read costs microseconds, the clock nanoseconds). Once a limit
//! is seen it sticks: every later call answers it at once, so a deep
//! recursion unwinds without looking again.
//!
//! The node limit is not part of it: it counts whole nodes and is checked by
//! the search between nodes only.

use std::time::{Duration, Instant};

use crate::settings::Interrupt;
use crate::solution::Status;

/// Each copy of a [`StopCheck`] reads the resident memory at most once per
/// this period.
pub const MEMORY_CHECK_PERIOD: Duration = Duration::from_millis(10);

/// The limits a long loop must respect, and the state of looking at them.
/// Copies share the interrupt flag; each copy keeps its own call counter and
/// memory-read schedule.
#[derive(Debug, Clone, Default)]
pub struct StopCheck {
    deadline: Option<Instant>,
    interrupt: Option<Interrupt>,
    memory_limit: Option<u64>,
    /// [`StopCheck::poll`] looks every this many calls (at least 1).
    interval: u32,
    calls: u32,
    last_memory_read: Option<Instant>,
    /// The limit seen, once one was.
    reached: Option<Status>,
}

impl StopCheck {
    /// A check of a deadline, an interrupt flag and a limit on resident
    /// memory in bytes (each optional).
    pub fn new(
        deadline: Option<Instant>,
        interrupt: Option<Interrupt>,
        memory_limit: Option<u64>,
    ) -> Self {
        StopCheck {
            deadline,
            interrupt,
            memory_limit,
            interval: 1,
            calls: 0,
            last_memory_read: None,
            reached: None,
        }
    }

    /// A check that never stops anything.
    pub fn never() -> Self {
        StopCheck::new(None, None, None)
    }

    /// The same limits, with [`StopCheck::poll`] looking only every `calls`
    /// calls (0 counts as 1).
    pub fn with_interval(mut self, calls: u32) -> Self {
        self.interval = calls.max(1);
        self.calls = 0;
        self
    }

    /// The same limits with the deadline brought forward to `deadline`
    /// when that is earlier (a part of the search with a time of its own).
    pub fn with_deadline_by(mut self, deadline: Instant) -> Self {
        self.deadline = Some(self.deadline.map_or(deadline, |own| own.min(deadline)));
        self
    }

    /// Whether any limit is set at all (a loop may skip the bookkeeping
    /// when none is).
    pub fn is_active(&self) -> bool {
        self.deadline.is_some() || self.interrupt.is_some() || self.memory_limit.is_some()
    }

    /// The deadline, if any (for backends that take a time limit of their
    /// own).
    pub fn deadline(&self) -> Option<Instant> {
        self.deadline
    }

    /// The memory limit in bytes, if any.
    pub fn memory_limit(&self) -> Option<u64> {
        self.memory_limit
    }

    /// The limit already seen by this copy, without looking again.
    pub fn reached(&self) -> Option<Status> {
        self.reached
    }

    /// Counts a call and looks at the limits every
    /// [`StopCheck::with_interval`] calls; answers a limit seen before at
    /// once. Returns the status of the limit reached, if one was.
    pub fn poll(&mut self) -> Option<Status> {
        if self.reached.is_some() {
            return self.reached;
        }
        self.calls += 1;
        if self.calls < self.interval {
            return None;
        }
        self.calls = 0;
        self.check()
    }

    /// Looks at the limits now: the interrupt flag
    /// ([`Status::Interrupted`]), the deadline ([`Status::TimeLimit`]) and,
    /// at most once per [`MEMORY_CHECK_PERIOD`], the resident memory
    /// ([`Status::MemoryLimit`]).
    pub fn check(&mut self) -> Option<Status> {
        if self.reached.is_some() {
            return self.reached;
        }
        if self
            .interrupt
            .as_ref()
            .is_some_and(|interrupt| interrupt.is_raised())
        {
            self.reached = Some(Status::Interrupted);
            return self.reached;
        }
        if self.deadline.is_none() && self.memory_limit.is_none() {
            return None;
        }
        let now = Instant::now();
        if self.deadline.is_some_and(|deadline| now >= deadline) {
            self.reached = Some(Status::TimeLimit);
            return self.reached;
        }
        if let Some(limit) = self.memory_limit {
            let due = self
                .last_memory_read
                .is_none_or(|last| now.duration_since(last) >= MEMORY_CHECK_PERIOD);
            if due {
                self.last_memory_read = Some(now);
                if resident_memory().is_some_and(|bytes| bytes > limit) {
                    self.reached = Some(Status::MemoryLimit);
                    return self.reached;
                }
            }
        }
        None
    }
}

/// The process's resident memory in bytes (Linux `/proc/self/statm`,
/// assuming 4 KiB pages), or `None` where it cannot be read.
pub fn resident_memory() -> Option<u64> {
    /// Page size assumed for `statm` (the size on the platforms this runs on).
    const PAGE_BYTES: u64 = 4096;
    let statm = std::fs::read_to_string("/proc/self/statm").ok()?;
    let pages: u64 = statm.split_whitespace().nth(1)?.parse().ok()?;
    Some(pages * PAGE_BYTES)
}

/// The memory the system can still give this process without swapping
/// (Linux `MemAvailable` in `/proc/meminfo`), or `None` where it cannot be
/// read.
pub fn available_memory() -> Option<u64> {
    /// `/proc/meminfo` counts in KiB.
    const KIB: u64 = 1024;
    let meminfo = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = meminfo
        .lines()
        .find(|line| line.starts_with("MemAvailable:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * KIB)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_check_without_limits_never_stops() {
        let mut stop = StopCheck::never();
        assert!(!stop.is_active());
        for _ in 0..1000 {
            assert_eq!(stop.poll(), None);
        }
        assert_eq!(stop.check(), None);
    }

    #[test]
    fn a_past_deadline_stops_and_sticks() {
        let mut stop = StopCheck::new(Some(Instant::now()), None, None);
        assert_eq!(stop.check(), Some(Status::TimeLimit));
        assert_eq!(stop.reached(), Some(Status::TimeLimit));
        assert_eq!(stop.poll(), Some(Status::TimeLimit));
    }

    #[test]
    fn poll_looks_only_every_interval_calls() {
        let mut stop = StopCheck::new(Some(Instant::now()), None, None).with_interval(4);
        assert_eq!(stop.poll(), None);
        assert_eq!(stop.poll(), None);
        assert_eq!(stop.poll(), None);
        assert_eq!(stop.poll(), Some(Status::TimeLimit));
    }

    #[test]
    fn an_interrupt_wins_and_is_shared_by_copies() {
        let interrupt = Interrupt::new();
        let mut stop = StopCheck::new(None, Some(interrupt.clone()), None);
        let mut copy = stop.clone();
        assert_eq!(stop.check(), None);
        interrupt.raise();
        assert_eq!(stop.check(), Some(Status::Interrupted));
        assert_eq!(copy.check(), Some(Status::Interrupted));
    }

    #[cfg(target_os = "linux")]
    #[test]
    fn a_memory_limit_of_one_byte_stops() {
        let mut stop = StopCheck::new(None, None, Some(1));
        assert_eq!(stop.check(), Some(Status::MemoryLimit));
        assert!(available_memory().is_some_and(|bytes| bytes > 0));
    }
}
