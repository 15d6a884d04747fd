//! The bench scripts' shared handling of signals and arguments (`bench/lib.sh`): a script
//! that runs a long child through `run` stops within a second of SIGTERM or SIGINT, with the
//! child stopped and the scratch removed, and a count that is not a whole number is refused
//! naming its parameter. (bash defers a trap until its foreground child ends, so without
//! `run` a build or a study would hold the signal for minutes.)

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn lib() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../bench/lib.sh")
}

fn tmp(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rsmc-bench-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// True while `pid` is a live process (not gone, not a zombie waiting to be reaped).
fn alive(pid: u32) -> bool {
    match std::fs::read_to_string(format!("/proc/{pid}/stat")) {
        // the state follows the parenthesised command name
        Ok(stat) => !stat
            .rsplit_once(") ")
            .is_some_and(|(_, rest)| rest.starts_with('Z')),
        Err(_) => false,
    }
}

/// Starts `script` in bash with `LIB` (bench/lib.sh) and `D` (the directory `d`) set.
fn spawn(script: &str, d: &Path) -> std::process::Child {
    Command::new("bash")
        .arg("-c")
        .arg(script)
        .env("LIB", lib())
        .env("D", d)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("bash runs")
}

/// Waits for the script to write the pid of the process it started to `file` (written whole,
/// by a rename), and returns it once that process runs.
fn started(file: &Path, what: &str) -> u32 {
    let start = Instant::now();
    while !file.exists() {
        assert!(
            start.elapsed() < Duration::from_secs(20),
            "the script's {what} never started"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    let pid: u32 = std::fs::read_to_string(file)
        .unwrap()
        .trim()
        .parse()
        .unwrap();
    while !alive(pid) {
        assert!(
            start.elapsed() < Duration::from_secs(20),
            "the script's {what} {pid} never ran"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    pid
}

/// Sends `sig` to the script and returns its exit code, failing unless it exits within a
/// second; also returns the instant the signal was sent.
fn signal_and_wait(script: &mut std::process::Child, sig: libc::c_int) -> (i32, Instant) {
    // SAFETY: kill(2) on our own child's pid; no memory is shared with the callee
    let rc = unsafe { libc::kill(script.id() as libc::pid_t, sig) };
    assert_eq!(rc, 0);
    let sent = Instant::now();
    let code = loop {
        if let Some(s) = script.try_wait().unwrap() {
            break s.code().unwrap_or(-1);
        }
        assert!(
            sent.elapsed() < Duration::from_secs(1),
            "the script did not stop within a second of signal {sig}"
        );
        std::thread::sleep(Duration::from_millis(10));
    };
    (code, sent)
}

/// Starts a script that sources bench/lib.sh, registers a scratch directory and runs a
/// 30-s child through `run`; sends `sig` once the child is running, and checks what is left.
fn stops_on(sig: libc::c_int, expected_code: i32) {
    let d = tmp(&format!("sig{sig}"));
    let script = r#"
set -euo pipefail
source "$LIB"
s=$(mktemp -d -p "$D")
scratch "$s"
touch "$s/partial"
run bash -c 'echo $$ > "$D/child.tmp" && mv "$D/child.tmp" "$D/child" && exec sleep 30'
touch "$D/finished"
"#;
    let mut script_proc = spawn(script, &d);
    let child = started(&d.join("child"), "child");
    let (code, sent) = signal_and_wait(&mut script_proc, sig);
    assert_eq!(code, expected_code, "exit code after signal {sig}");
    // the child is stopped, not orphaned: gone (or reaped) within the same second
    while alive(child) {
        assert!(
            sent.elapsed() < Duration::from_secs(1),
            "the script's child {child} outlived it"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    let left: Vec<String> = std::fs::read_dir(&d)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(
        left,
        vec!["child".to_string()],
        "the scratch directory is removed and the script went no further"
    );
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn sigterm_stops_a_bench_script_and_its_child_within_a_second() {
    stops_on(libc::SIGTERM, 143);
}

#[test]
fn sigint_stops_a_bench_script_and_its_child_within_a_second() {
    stops_on(libc::SIGINT, 130);
}

/// A child that has a child of its own (cargo and its rustc): on the signal both are stopped,
/// the grandchild is left an orphan that has ended but waits for init to reap it, and the
/// script must not wait on it as if it still ran (it did, for its two seconds' grace, before).
#[test]
fn an_ended_grandchild_awaiting_its_reaper_does_not_hold_the_stop() {
    let d = tmp("orphan");
    let script = r#"
set -euo pipefail
source "$LIB"
run bash -c 'bash -c "exec sleep 30" & echo $! > "$D/grandchild.tmp" && mv "$D/grandchild.tmp" "$D/grandchild"; wait'
"#;
    let mut script_proc = spawn(script, &d);
    let grandchild = started(&d.join("grandchild"), "grandchild");
    let (code, _) = signal_and_wait(&mut script_proc, libc::SIGTERM);
    assert_eq!(code, 143);
    assert!(
        !alive(grandchild),
        "the grandchild {grandchild} was stopped"
    );
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_count_that_is_not_a_whole_number_is_refused_by_name() {
    let check = |value: &str| {
        Command::new("bash")
            .arg("-c")
            .arg(r#"source "$LIB"; whole_count RUNS "$V"; echo accepted"#)
            .env("LIB", lib())
            .env("V", value)
            .output()
            .expect("bash runs")
    };
    for bad in ["0", "", "x", "-1", "2.5"] {
        let out = check(bad);
        assert_eq!(out.status.code(), Some(2), "{bad:?} is refused with exit 2");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains(&format!(
                "RUNS must be a whole number of at least 1, got '{bad}'"
            )),
            "{bad:?}: {err}"
        );
        assert!(out.stdout.is_empty(), "{bad:?} goes no further");
    }
    let out = check("3");
    assert_eq!(out.status.code(), Some(0));
    assert_eq!(String::from_utf8_lossy(&out.stdout).trim(), "accepted");
}
