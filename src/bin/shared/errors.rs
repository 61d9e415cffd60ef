//! Error reporting and the Ctrl-C flag, shared by the `covertour` and
//! `rhtp` binaries.

/// The error and its causes as one line: `a: b: c`, leaving out a cause
/// whose text the line already holds (library errors such as
/// `covertour::ReadError` already show their source), with any line break
/// of a message turned into a space.
pub fn one_line(error: &anyhow::Error) -> String {
    let mut line = String::new();
    for cause in error.chain() {
        let text = cause.to_string().replace(['\r', '\n'], " ");
        if line.contains(text.trim()) {
            continue;
        }
        if !line.is_empty() {
            line.push_str(": ");
        }
        line.push_str(text.trim());
    }
    line
}

/// The process-wide interrupt flag, raised by the first Ctrl-C (a second
/// one ends the process at once with status 130).
pub fn interrupt() -> covertour::settings::Interrupt {
    static FLAG: std::sync::OnceLock<covertour::settings::Interrupt> = std::sync::OnceLock::new();
    FLAG.get_or_init(|| {
        let flag = covertour::settings::Interrupt::new();
        let handler_flag = flag.clone();
        // Without a handler (another one installed, no terminal) Ctrl-C
        // keeps its default effect; the flag then simply never rises.
        let _ = ctrlc::set_handler(move || {
            if handler_flag.is_raised() {
                std::process::exit(130);
            }
            eprintln!("interrupted: stopping at the next check (Ctrl-C again to abort)");
            handler_flag.raise();
        });
        flag
    })
    .clone()
}
