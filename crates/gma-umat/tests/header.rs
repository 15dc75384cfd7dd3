//! `include/gma.h` is what cbindgen makes of the crate's `extern "C"` items now: a change to
//! the C API or to `umat_` that is not regenerated fails here (set `GMA_WRITE_HEADER=1` to
//! write the header instead, `docs/umat.md`, "The header").

use std::path::Path;

#[test]
fn the_header_is_current() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let config = cbindgen::Config::from_file(dir.join("cbindgen.toml")).unwrap();
    let mut generated = Vec::new();
    cbindgen::Builder::new()
        .with_config(config)
        .with_src(dir.join("src/umat.rs"))
        .with_src(dir.join("src/capi.rs"))
        .generate()
        .unwrap()
        .write(&mut generated);
    let generated = String::from_utf8(generated).unwrap();
    let path = dir.join("include/gma.h");
    if std::env::var_os("GMA_WRITE_HEADER").is_some() {
        std::fs::write(&path, &generated).unwrap();
    }
    let committed = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        committed == generated,
        "include/gma.h is not current: run GMA_WRITE_HEADER=1 cargo test --release -p gma-umat \
         --test header"
    );
    for symbol in ["void umat_(", "GmaMaterial *gma_material_from_toml(", "gma_batch_integrate("] {
        assert!(generated.contains(symbol), "{symbol} missing from the header");
    }
}
