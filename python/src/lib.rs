//! Python bindings of `covertour` and `rhtp`: the native module
//! `covertour._native`, which the Python package `covertour` (beside this
//! crate, in `python/covertour/`) re-exports as `covertour` and
//! `covertour.rhtp`.
//!
//! Every call that runs the solver or the planner runs on a worker thread
//! while the calling thread waits without the GIL and looks for signals
//! ([`interruptible`]): Ctrl-C raises the solver's interrupt flag, so the
//! run stops at its next check and `KeyboardInterrupt` is raised, and a
//! panic becomes a Python exception instead of ending the interpreter.
//! Errors are typed exceptions (subclasses of `covertour.CovertourError`)
//! whose message is the line the command-line tools print after `error: `
//! ([`one_line`]).

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use covertour::settings::Interrupt;
use pyo3::exceptions::{PyException, PyRuntimeError};
use pyo3::prelude::*;

mod convert;
mod rhtp_api;
mod solver_api;

pyo3::create_exception!(
    covertour,
    CovertourError,
    PyException,
    "The base class of every error of covertour and covertour.rhtp."
);
pyo3::create_exception!(
    covertour,
    ReadError,
    CovertourError,
    "An instance that cannot be read: the file, the line and the field."
);
pyo3::create_exception!(
    covertour,
    SettingsError,
    CovertourError,
    "A setting that is unknown, of the wrong type or out of range."
);
pyo3::create_exception!(
    covertour,
    SolveError,
    CovertourError,
    "A solve that cannot start (an illegal starting route, a bad schedule)."
);
pyo3::create_exception!(
    covertour,
    SceneError,
    CovertourError,
    "A scene that cannot be used: the file, the field and the value."
);
pyo3::create_exception!(
    covertour,
    PlanError,
    CovertourError,
    "A valid scene that cannot be planned (infeasible, a limit before any plan)."
);
pyo3::create_exception!(
    covertour,
    FieldError,
    CovertourError,
    "Parameters of a generated field that cannot be used."
);
pyo3::create_exception!(
    covertour,
    ShardError,
    CovertourError,
    "Shards that do not make up one run, or a shard file that cannot be read."
);

/// The error and its causes as one line, `a: b: c`, leaving out a cause
/// whose text the line already holds, line breaks turned into spaces: the
/// rule of the command-line tools (`src/bin/shared/errors.rs`), so that an
/// exception says what `covertour` or `rhtp` print after `error: `.
pub(crate) fn one_line(context: Option<&str>, error: &dyn std::error::Error) -> String {
    let mut line = String::new();
    let mut push = |text: String| {
        let text = text.replace(['\r', '\n'], " ");
        if line.contains(text.trim()) {
            return;
        }
        if !line.is_empty() {
            line.push_str(": ");
        }
        line.push_str(text.trim());
    };
    if let Some(context) = context {
        push(context.to_string());
    }
    let mut cause: Option<&dyn std::error::Error> = Some(error);
    while let Some(current) = cause {
        push(current.to_string());
        cause = current.source();
    }
    line
}

/// A typed exception of `error`, with the one-line message.
pub(crate) fn raise<E: pyo3::PyTypeInfo>(
    context: Option<&str>,
    error: &dyn std::error::Error,
) -> PyErr {
    PyErr::new::<E, _>(one_line(context, error))
}

/// Runs `work` on a worker thread while this thread waits without the
/// GIL, looking for signals between waits: a signal handler that raises
/// (Ctrl-C's `KeyboardInterrupt`) raises `interrupt`, the work stops at
/// its next check, and the handler's exception is raised once the work
/// has returned. A panic of the work is a `RuntimeError`.
pub(crate) fn interruptible<T: Send>(
    py: Python<'_>,
    interrupt: &Interrupt,
    work: impl FnOnce() -> T + Send,
) -> PyResult<T> {
    let done = AtomicBool::new(false);
    let waiting = std::thread::current();
    std::thread::scope(|scope| {
        let (done, waiting) = (&done, &waiting);
        let worker = scope.spawn(move || {
            // Set on return and on a panic alike, so the wait below ends.
            let _finished = Finished { done, waiting };
            work()
        });
        let mut signal: Option<PyErr> = None;
        while !done.load(Ordering::SeqCst) {
            py.detach(|| std::thread::park_timeout(Duration::from_millis(100)));
            if signal.is_none() && !done.load(Ordering::SeqCst) {
                if let Err(error) = py.check_signals() {
                    interrupt.raise();
                    signal = Some(error);
                }
            }
        }
        let value = py.detach(|| worker.join()).map_err(|panic| {
            let message = panic
                .downcast_ref::<String>()
                .map(String::as_str)
                .or_else(|| panic.downcast_ref::<&str>().copied())
                .unwrap_or("no message");
            PyRuntimeError::new_err(format!("internal error (a panic): {message}"))
        })?;
        match signal {
            Some(error) => Err(error),
            None => Ok(value),
        }
    })
}

/// Marks the work of [`interruptible`] finished when dropped (after it
/// returned or while a panic unwinds) and wakes the waiting thread.
struct Finished<'a> {
    done: &'a AtomicBool,
    waiting: &'a std::thread::Thread,
}

impl Drop for Finished<'_> {
    fn drop(&mut self) {
        self.done.store(true, Ordering::SeqCst);
        self.waiting.unpark();
    }
}

/// The native module.
#[pymodule]
fn _native(module: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = module.py();
    module.add("CovertourError", py.get_type::<CovertourError>())?;
    module.add("ReadError", py.get_type::<ReadError>())?;
    module.add("SettingsError", py.get_type::<SettingsError>())?;
    module.add("SolveError", py.get_type::<SolveError>())?;
    module.add("SceneError", py.get_type::<SceneError>())?;
    module.add("PlanError", py.get_type::<PlanError>())?;
    module.add("FieldError", py.get_type::<FieldError>())?;
    module.add("ShardError", py.get_type::<ShardError>())?;
    solver_api::register(module)?;
    rhtp_api::register(module)?;
    Ok(())
}
