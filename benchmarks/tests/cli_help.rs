//! The CLI's help is the first thing a new user reads: every subcommand must be listed
//! and explain itself. (This test also makes cargo build the `terrabench` binary that the
//! end-to-end tests in `tests/` run.)

use std::process::Command;

fn help(args: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_terrabench"))
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

#[test]
fn top_level_help_lists_every_subcommand_with_an_example() {
    let text = help(&["--help"]);
    for cmd in ["convert", "inspect", "split"] {
        assert!(text.contains(cmd), "--help does not mention {cmd}:\n{text}");
    }
    assert!(
        text.contains("terrabench convert ../shared/data/vulpi"),
        "{text}"
    );
}

#[test]
fn subcommand_help_documents_required_flags() {
    let convert = help(&["convert", "--help"]);
    for flag in [
        "--format",
        "--out",
        "--force",
        "--skip-incomplete",
        "csv-runs",
    ] {
        assert!(convert.contains(flag), "convert --help lacks {flag}");
    }
    let split = help(&["split", "--help"]);
    for flag in [
        "--protocol",
        "--partition-s",
        "--folds",
        "--seed",
        "--validation-fraction",
        "grouped",
    ] {
        assert!(split.contains(flag), "split --help lacks {flag}");
    }
}
