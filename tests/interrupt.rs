//! Ctrl-C: a long solve stops cleanly with its best route and status
//! `Interrupted`; an interrupted experiment writes complete runs only.
#![cfg(unix)]

use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::Duration;

fn scratch(name: &str) -> PathBuf {
    let folder = std::env::temp_dir().join(format!("covertour-interrupt-{}", std::process::id()));
    std::fs::create_dir_all(&folder).unwrap();
    folder.join(name)
}

/// Runs `command` with piped output, sends it SIGINT after `delay` and
/// waits for it; the command must exit successfully.
fn interrupted_after(command: &mut Command, delay: Duration) -> std::process::Output {
    let child = command
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(delay);
    let status = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .expect("kill is available");
    assert!(status.success());
    let output = child.wait_with_output().unwrap();
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    output
}

#[test]
fn an_interrupted_solve_reports_its_incumbent() {
    let instance = scratch("big.json");
    let generated = Command::new(env!("CARGO_BIN_EXE_covertour"))
        .args([
            "generate",
            "--nodes",
            "150",
            "--targets",
            "8",
            "--kind",
            "free",
            "--seed",
            "3",
            "-o",
        ])
        .arg(&instance)
        .status()
        .unwrap();
    assert!(generated.success());
    let output = interrupted_after(
        Command::new(env!("CARGO_BIN_EXE_covertour"))
            .arg("solve")
            .arg(&instance)
            .args(["--json", "--no-enumeration"]),
        Duration::from_millis(1500),
    );
    let solution: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    // The instance takes far longer than 1.5 s to prove; should the machine
    // be fast enough to finish first, the answer is a proof, not a failure.
    let status = solution["status"].as_str().unwrap();
    assert!(status == "Interrupted" || status == "Optimal", "{status}");
    if status == "Interrupted" {
        let objective = solution["objective"]
            .as_f64()
            .expect("an incumbent is reported");
        assert!(solution["bound"].as_f64().unwrap() <= objective + 1e-9);
        assert!(String::from_utf8_lossy(&output.stderr).contains("interrupted"));
    }
}

#[test]
fn an_interrupted_experiment_writes_complete_runs_only() {
    let out = scratch("experiment");
    let output = interrupted_after(
        Command::new(env!("CARGO_BIN_EXE_rhtp"))
            .args(["experiment", "density", "--samples", "1000", "--out"])
            .arg(&out),
        Duration::from_millis(2500),
    );
    let runs = std::fs::read_to_string(out.join("runs.csv")).unwrap();
    let mut lines = runs.lines();
    let columns = lines.next().unwrap().split(',').count();
    let mut count = 0;
    for line in lines {
        assert_eq!(line.split(',').count(), columns, "incomplete row: {line}");
        count += 1;
    }
    assert!(count % 2 == 0, "both planners of every kept run");
    let stderr = String::from_utf8_lossy(&output.stderr);
    if stderr.contains("interrupted:") {
        assert!(count < 100_000, "{count} rows after an interrupt");
        assert!(stderr.contains("complete runs only"), "{stderr}");
    }
    let leftovers: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .map(|entry| entry.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|name| name.contains(".tmp-"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}
