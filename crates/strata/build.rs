//! Lists every scenario file under the repository's `scenarios/` directory for the
//! `scenarios-solved` experiment, embedded as the files are (`include_str!`): a file added
//! there is run and checked without being named in the code.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

fn toml_files(dir: &Path, out: &mut Vec<PathBuf>) -> std::io::Result<()> {
    for entry in std::fs::read_dir(dir)? {
        let path = entry?.path();
        if path.is_dir() {
            toml_files(&path, out)?;
        } else if path.extension().is_some_and(|e| e == "toml") {
            out.push(path);
        }
    }
    Ok(())
}

fn main() {
    let manifest = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("CARGO_MANIFEST_DIR"));
    let root = manifest.join("../../scenarios");
    println!("cargo:rerun-if-changed={}", root.display());
    let mut files = Vec::new();
    if let Err(e) = toml_files(&root, &mut files) {
        panic!("cannot list the scenarios at {}: {e}", root.display());
    }
    files.sort();
    let mut code = String::from(
        "/// Every `*.toml` under `scenarios/`: its path relative to that directory and its text.\n\
         pub(super) const SCENARIO_FILES: &[(&str, &str)] = &[\n",
    );
    for path in &files {
        let relative = path
            .strip_prefix(&root)
            .expect("under scenarios/")
            .components()
            .map(|c| c.as_os_str().to_string_lossy().into_owned())
            .collect::<Vec<_>>()
            .join("/");
        let absolute = path.canonicalize().expect("a scenario path");
        writeln!(
            code,
            "    ({relative:?}, include_str!({:?})),",
            absolute.display().to_string()
        )
        .expect("writing to a string");
    }
    code.push_str("];\n");
    let out = PathBuf::from(std::env::var("OUT_DIR").expect("OUT_DIR")).join("scenario_files.rs");
    std::fs::write(&out, code).expect("writing scenario_files.rs");
}
