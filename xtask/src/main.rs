//! `cargo xtask STAGE…`: the stages of `.ci/run` by name. `cargo xtask ci` runs every stage in
//! order and stops at the first that fails; `cargo xtask list` names them. Each stage is the
//! same command `.ci/run` runs, so a developer reruns the one that failed without the rest.

use std::process::{Command, ExitCode};
use std::time::Instant;

/// The test stage's build without running it: fresh after `cargo xtask test`, and it leaves
/// target/debug/rsmc built with the same features as the binary the tests ran.
const TEST_BUILD: &[&str] = &["cargo", "test", "-q", "--workspace", "--no-run"];

/// (name, what it checks, the commands it runs).
const STAGES: &[(&str, &str, &[&[&str]])] = &[
    (
        "lint",
        "rustfmt, clippy and rustdoc with warnings denied",
        &[
            // present on the machine's toolchain; tolerated when rustup cannot reach its server
            &[
                "sh",
                "-c",
                "rustup component add rustfmt clippy >/dev/null 2>&1 || true",
            ],
            &["cargo", "fmt", "--all", "--check"],
            &[
                "cargo",
                "clippy",
                "--workspace",
                "--all-targets",
                "--",
                "-D",
                "warnings",
            ],
            // the API docs: no broken or private intra-doc links (after clippy, which has
            // checked the dependencies this needs)
            &[
                "sh",
                "-c",
                "RUSTDOCFLAGS='-D warnings' cargo doc -q --no-deps --workspace",
            ],
        ],
    ),
    (
        "test",
        "the README's test command: every Rust test",
        &[&["cargo", "test", "--workspace"]],
    ),
    (
        "slurm",
        "a 4-shard Monte Carlo as a job array on a local single-node Slurm",
        &[
            // the test stage's build (target/debug/rsmc): `cargo build -p rsmc-cli` would
            // resolve features without the dev-dependencies (criterion turns on serde's
            // `alloc`, rsmc-wasm serde_json's `float_roundtrip`) and rebuild the simulator
            TEST_BUILD,
            &[
                "bash",
                "tools/slurm/test-local-cluster.sh",
                "target/debug/rsmc",
            ],
        ],
    ),
    (
        "python",
        "the Python package: pip install, the abi3 wheel without Rust, pytest, the notebook",
        &[
            TEST_BUILD,
            &["bash", "tools/python/test.sh", "target/debug/rsmc"],
        ],
    ),
    (
        "web",
        "the tuning page in headless Chromium",
        &[&["bash", "web/test.sh"]],
    ),
    (
        "firmware",
        "the firmware on an emulated Cortex-M4F against the host",
        &[&["bash", "tools/firmware/test-qemu.sh"]],
    ),
    (
        "no_std",
        "rsmc-core for thumbv7em-none-eabihf, debug and release",
        &[
            &["rustup", "target", "add", "thumbv7em-none-eabihf"],
            &[
                "cargo",
                "build",
                "-p",
                "rsmc-core",
                "--target",
                "thumbv7em-none-eabihf",
            ],
            &[
                "cargo",
                "build",
                "-p",
                "rsmc-core",
                "--target",
                "thumbv7em-none-eabihf",
                "--release",
            ],
        ],
    ),
];

fn run_stage(name: &str) -> Result<(), String> {
    let (_, what, commands) = STAGES
        .iter()
        .find(|(n, _, _)| *n == name)
        .ok_or_else(|| format!("no stage `{name}`; one of: ci, list, {}", names()))?;
    println!("== {name}: {what}");
    let started = Instant::now();
    for cmd in *commands {
        let status = Command::new(cmd[0])
            .args(&cmd[1..])
            .status()
            .map_err(|e| format!("{name}: could not start `{}`: {e}", cmd.join(" ")))?;
        if !status.success() {
            return Err(format!(
                "{name}: `{}` failed ({status}); rerun it alone with `cargo xtask {name}`",
                cmd.join(" ")
            ));
        }
    }
    println!("== {name}: ok in {:.0} s", started.elapsed().as_secs_f64());
    Ok(())
}

fn names() -> String {
    STAGES
        .iter()
        .map(|(n, _, _)| *n)
        .collect::<Vec<_>>()
        .join(", ")
}

fn main() -> ExitCode {
    // run from the workspace root whatever the caller's directory
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    if let Err(e) = std::env::set_current_dir(&root) {
        eprintln!("xtask: cannot enter {}: {e}", root.display());
        return ExitCode::from(2);
    }
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.is_empty() || args.iter().any(|a| a == "-h" || a == "--help") {
        eprintln!("usage: cargo xtask STAGE…   (ci = every stage in order; list = the stages)");
        return ExitCode::from(if args.is_empty() { 2 } else { 0 });
    }
    let mut stages: Vec<String> = Vec::new();
    for a in args {
        match a.as_str() {
            "ci" => stages.extend(STAGES.iter().map(|(n, _, _)| n.to_string())),
            "list" => {
                for (n, what, _) in STAGES {
                    println!("{n:<9} {what}");
                }
                return ExitCode::SUCCESS;
            }
            _ => stages.push(a),
        }
    }
    let started = Instant::now();
    for s in &stages {
        if let Err(e) = run_stage(s) {
            eprintln!("xtask: {e}");
            return ExitCode::FAILURE;
        }
    }
    println!(
        "xtask: {} stage(s) passed in {:.0} s",
        stages.len(),
        started.elapsed().as_secs_f64()
    );
    ExitCode::SUCCESS
}
