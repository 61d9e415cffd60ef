//! When planning must stop: the time limit of a planning request and the
//! interrupt flag, looked at by every long loop of the pipeline (PTRM
//! tables, raster scan, region distances, pose search) and handed on to the
//! solver as what remains of the limit.
//!
//! A [`Deadline`] is made from the solver [`Settings`] and the instant the
//! request started: `Settings::time_limit` bounds the whole request
//! (map, partition, distances, solve and poses), not the solve alone.

use std::fmt;
use std::time::{Duration, Instant};

use covertour::settings::Interrupt;
use covertour::Settings;

use crate::error::PlanError;

/// Default time limit of `rhtp plan`, seconds: long enough for the shipped
/// scenes and the 50-weed rows to be solved or nearly so, short enough that a
/// scene too large to be solved to optimality returns with its gap.
pub const DEFAULT_TIME_LIMIT_SECONDS: f64 = 60.0;

/// A stage of the pipeline, as named in the errors of a limit hit before
/// the solver ran.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    /// The reachability map's tables.
    Ptrm,
    /// The raster scan, the signatures and `P`.
    Partition,
    /// The region distances `e_d`.
    Distances,
}

impl fmt::Display for Stage {
    fn fmt(&self, formatter: &mut fmt::Formatter<'_>) -> fmt::Result {
        formatter.write_str(match self {
            Stage::Ptrm => "the reachability map (PTRM)",
            Stage::Partition => "the partition",
            Stage::Distances => "the region distances",
        })
    }
}

/// The time limit and interrupt flag of one planning request.
#[derive(Debug, Clone)]
pub struct Deadline {
    start: Instant,
    limit: Option<Duration>,
    interrupt: Option<Interrupt>,
}

impl Deadline {
    /// No limit and no interrupt: every check passes.
    pub fn none() -> Deadline {
        Deadline {
            start: Instant::now(),
            limit: None,
            interrupt: None,
        }
    }

    /// The deadline of a request that started at `start`, with the time
    /// limit and interrupt flag of the solver settings.
    pub fn new(start: Instant, settings: &Settings) -> Deadline {
        Deadline {
            start,
            limit: settings.time_limit,
            interrupt: settings.interrupt.clone(),
        }
    }

    /// The time limit of the whole request, if any.
    pub fn limit(&self) -> Option<Duration> {
        self.limit
    }

    /// When the request started.
    pub fn start(&self) -> Instant {
        self.start
    }

    /// What remains of the limit (zero once it has passed), if there is one.
    pub fn remaining(&self) -> Option<Duration> {
        self.limit
            .map(|limit| limit.saturating_sub(self.start.elapsed()))
    }

    /// Whether the limit has passed or the interrupt flag is raised.
    pub fn expired(&self) -> bool {
        self.interrupted()
            || self
                .limit
                .is_some_and(|limit| self.start.elapsed() >= limit)
    }

    /// Whether the interrupt flag is raised.
    fn interrupted(&self) -> bool {
        self.interrupt
            .as_ref()
            .is_some_and(|interrupt| interrupt.is_raised())
    }

    /// `Ok` while time remains; otherwise the error of a limit hit during
    /// `stage`.
    ///
    /// # Errors
    /// [`PlanError::Interrupted`] when the flag is raised,
    /// [`PlanError::TimeLimit`] when the limit has passed.
    pub fn check(&self, stage: Stage) -> Result<(), PlanError> {
        if self.interrupted() {
            return Err(PlanError::Interrupted { stage });
        }
        match self.limit {
            Some(limit) if self.start.elapsed() >= limit => Err(PlanError::TimeLimit {
                stage,
                limit: limit.as_secs_f64(),
            }),
            _ => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_deadline_never_expires() {
        let deadline = Deadline::none();
        assert!(!deadline.expired());
        assert!(deadline.check(Stage::Ptrm).is_ok());
        assert_eq!(deadline.remaining(), None);
    }

    #[test]
    fn a_passed_limit_is_a_time_limit_error_naming_the_stage() {
        let settings = Settings::default().with_time_limit(Duration::from_millis(1));
        let deadline = Deadline::new(Instant::now() - Duration::from_millis(5), &settings);
        assert!(deadline.expired());
        assert_eq!(deadline.remaining(), Some(Duration::ZERO));
        let message = deadline.check(Stage::Distances).unwrap_err().to_string();
        assert!(message.contains("region distances"), "{message}");
    }

    #[test]
    fn a_raised_interrupt_stops_at_once() {
        let interrupt = Interrupt::new();
        let settings = Settings::default().with_interrupt(interrupt.clone());
        let deadline = Deadline::new(Instant::now(), &settings);
        assert!(!deadline.expired());
        interrupt.raise();
        assert!(matches!(
            deadline.check(Stage::Partition),
            Err(PlanError::Interrupted { .. })
        ));
    }
}
