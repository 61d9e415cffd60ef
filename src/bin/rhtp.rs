//! The `rhtp` command. The planner (`rhtp plan SCENE.rhtp`) is not
//! implemented yet; this binary says so instead of pretending.

use std::process::ExitCode;

fn main() -> ExitCode {
    eprintln!(
        "rhtp {}: the scene planner is not implemented yet (see the project's issues); \
         use `covertour solve` on a covertour/1 instance in the meantime",
        rhtp::solver_version()
    );
    ExitCode::FAILURE
}
