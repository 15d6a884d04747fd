//! Embeds the page's static site (web/dist/, built by web/build.sh) for `rsmc serve`; without
//! it the binary still builds, and `rsmc serve` says how to build the site.
use std::fmt::Write as _;
use std::path::Path;

fn mime(name: &str) -> &'static str {
    match name.rsplit('.').next() {
        Some("html") => "text/html; charset=utf-8",
        Some("js") => "text/javascript; charset=utf-8",
        Some("css") => "text/css; charset=utf-8",
        Some("wasm") => "application/wasm",
        _ => "application/octet-stream",
    }
}

fn main() {
    let dist = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../web/dist");
    println!("cargo:rerun-if-changed={}", dist.display());
    let mut src = String::from("/// The site's files: (name, content type, bytes).\npub const SITE: &[(&str, &str, &[u8])] = &[\n");
    if let Ok(entries) = std::fs::read_dir(&dist) {
        let mut names: Vec<String> = entries
            .filter_map(|e| e.ok())
            .filter(|e| e.path().is_file())
            .filter_map(|e| e.file_name().into_string().ok())
            .collect();
        names.sort();
        for n in names {
            let p = dist.join(&n).canonicalize().expect("a file of web/dist");
            println!("cargo:rerun-if-changed={}", p.display());
            let _ = writeln!(
                src,
                "    ({n:?}, {:?}, include_bytes!({:?})),",
                mime(&n),
                p.display().to_string()
            );
        }
    }
    src.push_str("];\n");
    let out = std::env::var("OUT_DIR").expect("cargo sets OUT_DIR");
    std::fs::write(Path::new(&out).join("site.rs"), src).expect("OUT_DIR is writable");
}
