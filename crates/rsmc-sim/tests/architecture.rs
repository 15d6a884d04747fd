//! The architecture invariants of ARCHITECTURE.md, checked against the code: which folder of
//! rsmc-sim may import which, no import cycle between folders or files, who may know TOML,
//! no global stop flag, and a crate map in `lib.rs` that names every module.
//!
//! Imports are read as text (`crate::a::b` paths and `use crate::{…}` groups, comments left
//! out), which is what a reader of the code sees; a path the compiler would resolve through a
//! re-export at the root (`crate::Scenario`) is counted as the root's.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

fn src() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

/// Every source file: (module path as `folder::file`, code without comment lines).
fn files() -> BTreeMap<String, String> {
    fn walk(dir: &Path, base: &Path, out: &mut BTreeMap<String, String>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(&p, base, out);
            } else if p.extension().is_some_and(|x| x == "rs") {
                let rel = p.strip_prefix(base).unwrap().with_extension("");
                let mut parts: Vec<String> = rel
                    .components()
                    .map(|c| c.as_os_str().to_string_lossy().into_owned())
                    .collect();
                if parts.last().is_some_and(|l| l == "mod" || l == "lib") {
                    parts.pop();
                }
                let code = std::fs::read_to_string(&p)
                    .unwrap()
                    .lines()
                    .filter(|l| !l.trim_start().starts_with("//"))
                    .collect::<Vec<_>>()
                    .join("\n");
                out.insert(parts.join("::"), code);
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(&src(), &src(), &mut out);
    out
}

fn ident(s: &str) -> String {
    s.chars()
        .take_while(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || *c == '_')
        .collect()
}

/// The modules `code` refers to, as known module paths (`sim::engine`, `studies`, `run`).
fn refs(code: &str, modules: &BTreeSet<String>) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    let mut add = |path: &str| {
        // the longest known module that prefixes the path
        let parts: Vec<&str> = path.split("::").collect();
        for n in (1..=parts.len().min(2)).rev() {
            let m = parts[..n].join("::");
            if modules.contains(&m) {
                out.insert(m);
                return;
            }
        }
    };
    for (i, _) in code.match_indices("crate::") {
        let rest = &code[i + 7..];
        if let Some(group) = rest.strip_prefix('{') {
            // `use crate::{a::b, c}`: each part, braces within parts not nested further
            let body = &group[..group.find("};").or(group.find('}')).unwrap_or(0)];
            for part in body.split(',') {
                let p = part.trim().replace(' ', "");
                let p = p.trim_start_matches('{');
                let first = ident(p);
                let second = p
                    .strip_prefix(&first)
                    .and_then(|r| r.strip_prefix("::"))
                    .map(ident)
                    .unwrap_or_default();
                add(&format!("{first}::{second}"));
            }
            continue;
        }
        let first = ident(rest);
        let second = rest[first.len()..]
            .strip_prefix("::")
            .map(ident)
            .unwrap_or_default();
        add(&format!("{first}::{second}"));
    }
    out
}

/// The module graph: module → the modules it refers to (itself left out).
fn graph() -> BTreeMap<String, BTreeSet<String>> {
    let files = files();
    let modules: BTreeSet<String> = files.keys().cloned().collect();
    files
        .iter()
        .map(|(m, code)| {
            let mut r = refs(code, &modules);
            r.remove(m);
            r.remove("");
            (m.clone(), r)
        })
        .collect()
}

/// The layer of a module: its folder, or the top-level file.
fn layer(m: &str) -> &str {
    m.split("::").next().unwrap_or("")
}

/// ARCHITECTURE.md's "who may import whom", by layer (each may import itself).
const ALLOWED: &[(&str, &[&str])] = &[
    ("error", &[]),
    ("stl", &[]),
    ("sim", &["error"]),
    ("scenario", &["sim", "error"]),
    ("run", &["scenario", "sim", "error"]),
    ("batch", &["run", "scenario", "sim", "stl", "error"]),
    ("io", &["sim", "error"]),
    (
        "studies",
        &["batch", "run", "scenario", "sim", "io", "stl", "error"],
    ),
    ("paper", &["run", "scenario", "sim", "io", "error"]),
];

#[test]
fn every_layer_imports_only_the_layers_below_it() {
    let g = graph();
    let allowed: BTreeMap<&str, &[&str]> = ALLOWED.iter().copied().collect();
    let mut seen_layers = BTreeSet::new();
    let mut breaches = Vec::new();
    for (m, deps) in &g {
        if m.is_empty() {
            continue; // lib.rs: the crate root re-exports
        }
        let l = layer(m);
        seen_layers.insert(l.to_string());
        let ok = allowed
            .get(l)
            .unwrap_or_else(|| panic!("{m}: layer `{l}` is not in ARCHITECTURE.md's table"));
        for d in deps {
            let dl = layer(d);
            if dl != l && !ok.contains(&dl) {
                breaches.push(format!("{m} imports {d} ({l} may import {ok:?})"));
            }
        }
    }
    assert!(breaches.is_empty(), "{}", breaches.join("\n"));
    // the table names no layer that is gone
    for (l, _) in ALLOWED {
        assert!(seen_layers.contains(*l), "layer {l} has no module");
    }
}

#[test]
fn no_import_cycles_between_files_or_layers() {
    let g = graph();
    fn visit(
        g: &BTreeMap<String, BTreeSet<String>>,
        m: &str,
        stack: &mut Vec<String>,
        done: &mut BTreeSet<String>,
    ) {
        if done.contains(m) {
            return;
        }
        assert!(
            !stack.iter().any(|s| s == m),
            "import cycle: {} -> {m}",
            stack.join(" -> ")
        );
        stack.push(m.to_string());
        for d in g.get(m).into_iter().flatten() {
            visit(g, d, stack, done);
        }
        stack.pop();
        done.insert(m.to_string());
    }
    let mut done = BTreeSet::new();
    for m in g.keys().filter(|m| !m.is_empty()) {
        visit(&g, m, &mut Vec::new(), &mut done);
    }
    // the layers: collapse files into their folders
    let mut lg: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for (m, deps) in g.iter().filter(|(m, _)| !m.is_empty()) {
        let e = lg.entry(layer(m).to_string()).or_default();
        e.extend(
            deps.iter()
                .map(|d| layer(d).to_string())
                .filter(|d| d != layer(m)),
        );
    }
    let mut done = BTreeSet::new();
    for l in lg.keys() {
        visit(&lg, l, &mut Vec::new(), &mut done);
    }
}

#[test]
fn only_the_scenario_model_and_the_study_files_know_toml() {
    for (m, code) in files() {
        if matches!(layer(&m), "scenario" | "studies") {
            continue;
        }
        assert!(!code.contains("toml::"), "{m} uses the toml crate");
    }
}

#[test]
fn only_the_scenario_model_reads_urdf() {
    let mut readers = Vec::new();
    for (m, code) in files() {
        if code.contains("roxmltree::") {
            assert_eq!(layer(&m), "scenario", "{m} parses XML");
            readers.push(m);
        }
    }
    // the check can fail: the URDF reader is found where it is
    assert_eq!(readers, ["scenario::urdf"]);
}

#[test]
fn no_global_flag_is_read_by_the_runtime() {
    for (m, code) in files() {
        for line in code.lines() {
            let l = line.trim_start();
            let global = l.starts_with("static ") || l.starts_with("pub static ");
            assert!(
                !(global && l.contains("Atomic")),
                "{m}: a global atomic flag: {l} (pass a Cancel token instead)"
            );
        }
    }
}

#[test]
fn the_crate_map_names_every_module() {
    let lib = std::fs::read_to_string(src().join("lib.rs")).unwrap();
    let g = graph();
    let top: BTreeSet<&str> = g
        .keys()
        .map(|m| layer(m))
        .filter(|l| !l.is_empty())
        .collect();
    for l in top {
        assert!(
            lib.contains(&format!("pub mod {l};")),
            "lib.rs declares {l}"
        );
        assert!(
            lib.contains(&format!("[`{l}`]")),
            "lib.rs's map describes [`{l}`]"
        );
    }
    // each folder's mod.rs describes each of its files in its module doc: as a link, or as
    // code where the module is private (a public doc's link to a private item is a rustdoc
    // warning, and `.ci/run` denies those)
    for (m, _) in g.iter().filter(|(m, _)| m.contains("::")) {
        let (folder, file) = m.split_once("::").unwrap();
        let text = std::fs::read_to_string(src().join(folder).join("mod.rs")).unwrap();
        let doc: String = text
            .lines()
            .filter(|l| l.trim_start().starts_with("//!"))
            .collect::<Vec<_>>()
            .join("\n");
        assert!(
            doc.contains(&format!("`{file}`")),
            "{folder}/mod.rs's module doc describes `{file}`"
        );
    }
}

#[test]
fn the_reader_sees_what_the_checks_see() {
    // the parser of this file, on a known snippet: a check that cannot see imports cannot fail
    let modules: BTreeSet<String> = ["sim::engine", "io::output", "studies", "run", "error"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    let code = "use crate::sim::engine::Status;\nuse crate::{io::output::ResultDir, run};\nlet x = crate::studies::csv_cell(1.0);";
    let r = refs(code, &modules);
    let want: BTreeSet<String> = ["sim::engine", "io::output", "run", "studies"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    assert_eq!(r, want);
    // and the real graph has the edges everyone knows of
    let g = graph();
    assert!(g["run"].contains("sim::engine"), "{:?}", g["run"]);
    assert!(g["studies::montecarlo"].contains("batch"));
}

#[test]
fn the_cli_prints_only_through_its_pipe_safe_macros() {
    // ARCHITECTURE.md: a closed stdout must not panic the binary, so rsmc-cli writes with
    // say!/say_raw!/warn! (which drop the line) and never with the std print macros
    let cli = Path::new(env!("CARGO_MANIFEST_DIR")).join("../rsmc-cli/src");
    let mut seen = 0;
    for e in std::fs::read_dir(&cli).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_none_or(|x| x != "rs") {
            continue;
        }
        seen += 1;
        let text = std::fs::read_to_string(&p).unwrap();
        for (i, line) in text.lines().enumerate() {
            let code = line.split("//").next().unwrap_or("");
            for m in ["println!(", "print!(", "eprintln!(", "eprint!("] {
                let bare = code.match_indices(m).any(|(k, _)| {
                    k == 0
                        || !code.as_bytes()[k - 1].is_ascii_alphanumeric()
                            && code.as_bytes()[k - 1] != b'_'
                });
                assert!(!bare, "{}:{}: {m} (use say!/warn!)", p.display(), i + 1);
            }
        }
    }
    assert!(seen >= 10, "read the CLI's sources");
}

#[test]
fn every_example_the_docs_and_scripts_run_exists() {
    // a benchmark script or a doc naming `--example X` or `release/examples/X` must find X: five such
    // programs once went missing in an unrelated commit and only a reader of the scripts
    // would have noticed
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mut texts = Vec::new();
    let mut stack = vec![
        root.join("docs"),
        root.join("bench"),
        root.join("README.md"),
    ];
    while let Some(p) = stack.pop() {
        if p.is_dir() {
            for e in std::fs::read_dir(&p).unwrap() {
                let e = e.unwrap().path();
                if !e.ends_with(".venv") && !e.ends_with("target") {
                    stack.push(e);
                }
            }
        } else if p
            .extension()
            .is_some_and(|x| ["md", "sh", "py"].contains(&x.to_str().unwrap()))
        {
            texts.push((p.clone(), std::fs::read_to_string(&p).unwrap()));
        }
    }
    let mut named = BTreeSet::new();
    for (p, text) in &texts {
        for pat in ["--example ", "release/examples/"] {
            for (k, _) in text.match_indices(pat) {
                let name: String = text[k + pat.len()..]
                    .chars()
                    .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                    .collect();
                if !name.is_empty() {
                    named.insert((name, p.display().to_string()));
                }
            }
        }
    }
    assert!(
        named.len() >= 5,
        "found the examples the scripts run: {named:?}"
    );
    for (name, file) in &named {
        let found = std::fs::read_dir(root.join("crates")).unwrap().any(|c| {
            let ex = c.unwrap().path().join("examples");
            ex.join(format!("{name}.rs")).exists() || ex.join(name).join("main.rs").exists()
        });
        assert!(found, "{file} names example `{name}`, which no crate has");
    }
}

/// rsmc-core's invariants: `no_std`, and `unsafe` nowhere but `maths/glibc.rs` (which runs its
/// FMA code after checking that the CPU has FMA), with the crate denying it elsewhere.
#[test]
fn rsmc_core_is_no_std_and_unsafe_only_in_its_fma_maths() {
    let core = Path::new(env!("CARGO_MANIFEST_DIR")).join("../rsmc-core/src");
    let lib = std::fs::read_to_string(core.join("lib.rs")).unwrap();
    assert!(lib.contains("#![no_std]") && lib.contains("#![deny(unsafe_code)]"));
    let mut with_unsafe = BTreeSet::new();
    let mut stack = vec![core.clone()];
    while let Some(p) = stack.pop() {
        if p.is_dir() {
            stack.extend(std::fs::read_dir(&p).unwrap().map(|e| e.unwrap().path()));
        } else if p.extension().is_some_and(|x| x == "rs") {
            let text = std::fs::read_to_string(&p).unwrap();
            let code = text.lines().filter(|l| !l.trim_start().starts_with("//"));
            let attribute = |l: &str| l.trim_start().starts_with("#![deny(unsafe_code)]");
            if code.clone().any(|l| l.contains("unsafe") && !attribute(l)) {
                let rel = p
                    .strip_prefix(&core)
                    .unwrap()
                    .to_string_lossy()
                    .into_owned();
                with_unsafe.insert(rel.replace('\\', "/"));
            }
        }
    }
    assert_eq!(with_unsafe, BTreeSet::from(["maths/glibc.rs".to_string()]));
}
