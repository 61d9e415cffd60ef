//! The relaxation the search talks to: a backend that counts its
//! unreliable answers and, after [`Settings::unreliable_fallback`] of them
//! in a row, hands the same call to the next backend of the fallback cycle
//! and keeps that one for the rest of the search.
//!
//! A switch never weakens a proof: the new backend answers the same model
//! and the search treats its answers as it treats any backend's (prunes
//! only on `Optimal` bounds and `Infeasible`).

use crate::formulation::Formulation;
use crate::limits::StopCheck;
use crate::relax::{
    DualSimplexBackend, InteriorPointBackend, LpModel, Relaxation, RelaxationOutcome,
    SimplexBackend,
};
use crate::settings::{Backend, Settings, Verbosity};
use crate::solution::BackendSwitch;

/// The backend after `kind` in the fallback cycle dual simplex -> simplex
/// (microlp) -> interior point (clarabel) -> dual simplex.
pub(crate) fn next_backend(kind: Backend) -> Backend {
    match kind {
        Backend::DualSimplex => Backend::Simplex,
        Backend::Simplex => Backend::InteriorPoint,
        Backend::InteriorPoint => Backend::DualSimplex,
    }
}

/// A new backend of a kind for a formulation (the dual simplex starts from
/// the candidate columns of [`Settings::candidate_neighbours`]).
pub(crate) fn build_backend(
    kind: Backend,
    formulation: &Formulation,
    settings: &Settings,
) -> Box<dyn Relaxation> {
    match kind {
        Backend::Simplex => Box::new(SimplexBackend::new()),
        Backend::InteriorPoint => Box::new(InteriorPointBackend::new()),
        Backend::DualSimplex => Box::new(
            match formulation.candidate_columns(settings.candidate_neighbours) {
                Some(candidates) => DualSimplexBackend::with_candidates(candidates),
                None => DualSimplexBackend::new(),
            },
        ),
    }
}

/// A backend with unreliability accounting and fallback.
pub(crate) struct FallbackRelaxation<'a> {
    formulation: &'a Formulation,
    settings: &'a Settings,
    inner: Box<dyn Relaxation>,
    /// The kind of `inner` (`None`: a backend handed in by the caller).
    kind: Option<Backend>,
    /// Kinds used so far (each is used at most once).
    used: Vec<Backend>,
    stop: StopCheck,
    /// Unreliable answers in a row (solves and probes).
    streak: u32,
    /// Nodes processed, as the search last said ([`Self::at_node`]).
    node: u64,
    /// Unreliable solves and probes, and the switches made.
    pub(crate) unreliable_solves: u64,
    pub(crate) unreliable_probes: u64,
    pub(crate) switches: Vec<BackendSwitch>,
    /// Iterations of the backends switched away from.
    retired_iterations: u64,
}

impl<'a> FallbackRelaxation<'a> {
    /// Wraps `inner`, of kind `kind` (`None` for a caller's backend).
    pub(crate) fn new(
        formulation: &'a Formulation,
        settings: &'a Settings,
        inner: Box<dyn Relaxation>,
        kind: Option<Backend>,
    ) -> Self {
        FallbackRelaxation {
            formulation,
            settings,
            inner,
            kind,
            used: kind.into_iter().collect(),
            stop: StopCheck::never(),
            streak: 0,
            retired_iterations: 0,
            node: 0,
            unreliable_solves: 0,
            unreliable_probes: 0,
            switches: Vec::new(),
        }
    }

    /// Tells the wrapper how many nodes the search has processed (for the
    /// switch records).
    pub(crate) fn at_node(&mut self, node: u64) {
        self.node = node;
    }

    /// The next backend kind not used yet: a caller's backend falls back to
    /// [`Settings::backend`] first, then the cycle goes on from there.
    fn next_kind(&self) -> Option<Backend> {
        let mut kind = match self.kind {
            Some(kind) => next_backend(kind),
            None => self.settings.backend,
        };
        for _ in 0..3 {
            if !self.used.contains(&kind) {
                return Some(kind);
            }
            kind = next_backend(kind);
        }
        None
    }

    /// Counts an answer; on the streak's limit switches backends and
    /// returns true (the caller then repeats the call).
    fn note(&mut self, outcome: &RelaxationOutcome, probe: bool) -> bool {
        match outcome {
            RelaxationOutcome::Unreliable(_) => {
                if probe {
                    self.unreliable_probes += 1;
                } else {
                    self.unreliable_solves += 1;
                }
                self.streak += 1;
            }
            RelaxationOutcome::Stopped(_) => return false,
            _ => {
                self.streak = 0;
                return false;
            }
        }
        let limit = self.settings.unreliable_fallback;
        if limit == 0 || self.streak < limit {
            return false;
        }
        let Some(kind) = self.next_kind() else {
            return false;
        };
        let mut backend = build_backend(kind, self.formulation, self.settings);
        backend.set_stop(self.stop.clone());
        let from = self.inner.name().to_string();
        let to = backend.name().to_string();
        if self.settings.verbosity == Verbosity::Normal {
            eprintln!(
                "backend: {from} gave {} unreliable answers in a row at node {}; switching to {to}",
                self.streak, self.node
            );
        }
        self.switches.push(BackendSwitch {
            node: self.node,
            from,
            to,
        });
        self.retired_iterations += self.inner.iterations();
        self.inner = backend;
        self.kind = Some(kind);
        self.used.push(kind);
        self.streak = 0;
        true
    }
}

impl Relaxation for FallbackRelaxation<'_> {
    fn solve(&mut self, model: &LpModel) -> RelaxationOutcome {
        loop {
            let outcome = self.inner.solve(model);
            if !self.note(&outcome, false) {
                return outcome;
            }
        }
    }

    fn probe(&mut self, model: &LpModel, column: usize, value: f64) -> RelaxationOutcome {
        loop {
            let outcome = self.inner.probe(model, column, value);
            if !self.note(&outcome, true) {
                return outcome;
            }
        }
    }

    fn remove_rows(&mut self, rows: &[usize]) -> bool {
        self.inner.remove_rows(rows)
    }

    fn set_stop(&mut self, stop: StopCheck) {
        self.inner.set_stop(stop.clone());
        self.stop = stop;
    }

    fn iterations(&self) -> u64 {
        self.retired_iterations + self.inner.iterations()
    }

    fn name(&self) -> &'static str {
        self.inner.name()
    }
}
