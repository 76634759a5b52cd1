//! Drift check: the checked-in C header is what cbindgen generates from the crate now.
//! `UAMGPR_UPDATE_HEADER=1` rewrites it instead.
use std::path::Path;

#[test]
fn header_matches_cbindgen() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let config = cbindgen::Config::from_file(dir.join("cbindgen.toml")).expect("cbindgen.toml");
    let mut generated = Vec::new();
    cbindgen::Builder::new()
        .with_crate(dir)
        .with_config(config)
        .generate()
        .expect("cbindgen generates the header")
        .write(&mut generated);
    let path = dir.join("include/uamgpr.h");
    if std::env::var_os("UAMGPR_UPDATE_HEADER").is_some() {
        std::fs::write(&path, &generated).expect("write the header");
        return;
    }
    let checked_in = std::fs::read(&path).unwrap_or_default();
    assert!(
        checked_in == generated,
        "include/uamgpr.h is out of date with src/lib.rs: run \
         UAMGPR_UPDATE_HEADER=1 cargo test -p uam-ffi --release --test header"
    );
}
