//! `include/gnc_core.h` is what cbindgen generates from this crate's sources: a change of the C
//! interface that was not regenerated into the committed header fails here.
//!
//! The check is a test rather than a build script: a build script would run cbindgen (a full
//! parse of the crate) on every build of the library, also for a C program that only links it,
//! and may not write into the source tree; the test runs in `cargo test`, which CI runs.

use std::path::Path;

#[test]
fn the_committed_header_is_what_cbindgen_generates() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let config = cbindgen::Config::from_file(dir.join("cbindgen.toml")).expect("cbindgen.toml");
    let bindings = cbindgen::Builder::new()
        .with_config(config)
        .with_src(dir.join("src/lib.rs"))
        .generate()
        .expect("cbindgen generates the header");
    let mut fresh = Vec::new();
    bindings.write(&mut fresh);
    let path = dir.join("include/gnc_core.h");
    if std::env::var_os("GNC_CORE_C_BLESS").is_some() {
        std::fs::write(&path, &fresh).expect("writing include/gnc_core.h");
    }
    let committed = std::fs::read(&path).unwrap_or_default();
    if committed != fresh {
        let tmp = std::env::temp_dir().join(format!("gnc_core-{}.h", std::process::id()));
        std::fs::write(&tmp, &fresh).expect("writing the fresh header");
        panic!(
            "crates/gnc-core-c/include/gnc_core.h is not what cbindgen generates from src/ (the \
             fresh header is {}: diff it). Regenerate and commit it:\n  GNC_CORE_C_BLESS=1 cargo \
             test -p gnc-core-c --test header",
            tmp.display()
        );
    }
}
