//! `include/rsmc.h` is what cbindgen makes of the sources: a stale header fails the suite
//! (`RSMC_BLESS=1 cargo test -p rsmc-ffi --test header` rewrites it).

use std::path::Path;

#[test]
fn the_committed_header_is_current() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let config = cbindgen::Config::from_file(dir.join("cbindgen.toml")).expect("cbindgen.toml");
    let mut fresh = Vec::new();
    cbindgen::Builder::new()
        .with_crate(dir)
        .with_config(config)
        .generate()
        .expect("cbindgen parses the crate")
        .write(&mut fresh);
    let path = dir.join("include/rsmc.h");
    if std::env::var_os("RSMC_BLESS").is_some() {
        std::fs::write(&path, &fresh).unwrap();
    }
    let committed = std::fs::read(&path).unwrap_or_default();
    assert!(
        committed == fresh,
        "include/rsmc.h is stale: run RSMC_BLESS=1 cargo test -p rsmc-ffi --test header"
    );
}
