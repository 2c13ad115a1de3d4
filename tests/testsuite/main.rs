//! terrabench's end-to-end test suite: one test binary, one module per concept (the
//! layout of cargo's own `tests/testsuite`), over real recordings and generated data,
//! against independent Python references. Shared helpers are in `tests/support`
//! (`terrabench_e2e`).
//!
//! One binary means the whole stack is linked once, and a test file cannot be left out
//! silently: [`every_file_is_a_module_of_the_suite`] fails for a file no module declares.

mod board;
mod cli_help;
mod doc_tables;
mod duplicates;
mod fetch;
mod golden;
mod import;
mod limits;
mod python;
mod readme;
mod run;
mod scenes;
mod splits;
mod synth;
mod windows;

use std::path::Path;

/// Every `.rs` file and every folder under `tests/testsuite` is declared (`mod NAME;`) by
/// the module file of its folder (`main.rs` at the top, `mod.rs` below), so it is compiled
/// and its tests run.
#[test]
fn every_file_is_a_module_of_the_suite() {
    fn check(dir: &Path, module_file: &str, missing: &mut Vec<String>) {
        let text = std::fs::read_to_string(dir.join(module_file)).unwrap();
        for entry in std::fs::read_dir(dir).unwrap() {
            let path = entry.unwrap().path();
            let name = path.file_name().unwrap().to_string_lossy().into_owned();
            let stem = if path.is_dir() {
                check(&path, "mod.rs", missing);
                name
            } else if let Some(stem) = name.strip_suffix(".rs") {
                if stem == "main" || stem == "mod" {
                    continue;
                }
                stem.to_string()
            } else {
                continue;
            };
            if !text.lines().any(|l| l.trim() == format!("mod {stem};")) {
                missing.push(path.display().to_string());
            }
        }
    }
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("testsuite");
    let mut missing = Vec::new();
    check(&root, "main.rs", &mut missing);
    assert!(
        missing.is_empty(),
        "not declared as a module, so never compiled or run: {missing:?}"
    );
}
