//! The board tables in `docs/` are views of the committed boards
//! (`leaderboards/BOARD/board.json`): `terrabench leaderboard doc-tables --check` fails,
//! naming the file, the block and the command that refreshes it, when a doc and a board
//! disagree. Reads board.json files only, so it needs no dataset.

use std::path::Path;
use std::process::{Command, Output};

use terrabench_e2e::{path_str, repo_root, terrabench_bin};

/// `terrabench leaderboard doc-tables ARGS` run in `dir`.
fn doc_tables(dir: &Path, args: &[&str]) -> Output {
    Command::new(terrabench_bin())
        .args(["leaderboard", "doc-tables"])
        .args(args)
        .current_dir(dir)
        .output()
        .expect("terrabench starts")
}

/// Its stdout and stderr, one after the other.
fn said(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

#[test]
fn every_board_table_in_the_docs_matches_its_committed_board() {
    let o = doc_tables(
        &repo_root(),
        &["docs", "--boards", "leaderboards", "--check"],
    );
    assert!(
        o.status.success(),
        "a board table in docs/ disagrees with its board:\n{}",
        said(&o)
    );
    let out = String::from_utf8_lossy(&o.stdout);
    let blocks: usize = out
        .split_whitespace()
        .next()
        .and_then(|n| n.parse().ok())
        .unwrap_or(0);
    assert!(blocks >= 16, "the check saw too few blocks: {out}");
}

/// `docs/results/earthlib.md` copied to `dir/docs/`, with the first table row of each
/// block replaced; returns the original text.
fn stale_copy(dir: &Path) -> String {
    let original = std::fs::read_to_string(repo_root().join("docs/results/earthlib.md")).unwrap();
    let mut inside = false;
    let mut stale = String::new();
    for line in original.split_inclusive('\n') {
        if line.starts_with("<!-- board-table:") {
            inside = !line.starts_with("<!-- board-table: end");
        } else if inside && line.starts_with("| `") {
            stale.push_str("| `stale` |\n");
            continue;
        }
        stale.push_str(line);
    }
    assert_ne!(stale, original);
    std::fs::create_dir(dir.join("docs")).unwrap();
    std::fs::write(dir.join("docs/earthlib.md"), stale).unwrap();
    original
}

#[test]
fn a_stale_table_is_named_with_its_refresh_command_and_refreshed_by_it() {
    let dir = tempfile::tempdir().unwrap();
    let original = stale_copy(dir.path());
    let boards = path_str(&repo_root().join("leaderboards"));
    let o = doc_tables(dir.path(), &["docs", "--boards", &boards, "--check"]);
    let text = said(&o);
    assert_eq!(o.status.code(), Some(1), "{text}");
    for view in ["presets", "seeds"] {
        let marker = format!("<!-- board-table: earthlib-spectra {view} -->");
        let line = original.lines().position(|l| l == marker).unwrap() + 1;
        let named = format!("docs/earthlib.md:{line}: `earthlib-spectra {view}` differs");
        assert!(text.contains(&named), "{named}: {text}");
    }
    assert!(text.contains("the doc has `| `stale` |`"), "{text}");
    let refresh = format!("terrabench leaderboard doc-tables docs --boards {boards}");
    assert!(text.contains(&refresh), "{text}");
    let o = doc_tables(dir.path(), &["docs", "--boards", &boards]);
    assert!(o.status.success(), "{}", said(&o));
    let refreshed = std::fs::read_to_string(dir.path().join("docs/earthlib.md")).unwrap();
    assert_eq!(
        refreshed, original,
        "refreshed from the board, as committed"
    );
    let o = doc_tables(dir.path(), &["docs", "--boards", &boards, "--check"]);
    assert!(o.status.success(), "{}", said(&o));
}

#[test]
fn an_unknown_view_or_board_is_refused_naming_the_file_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let boards = path_str(&repo_root().join("leaderboards"));
    let good = "<!-- board-table: earthlib-spectra seeds -->\n<!-- board-table: end -->\n";
    for (bad, says) in [
        (
            "x\n<!-- board-table: earthlib-spectra sideways -->\n",
            "bad.md: line 2: unknown view `sideways`",
        ),
        (
            "<!-- board-table: no-such-board presets -->\n<!-- board-table: end -->\n",
            "bad.md: line 1: board `no-such-board`",
        ),
    ] {
        std::fs::write(dir.path().join("a.md"), good).unwrap();
        std::fs::write(dir.path().join("bad.md"), bad).unwrap();
        let o = doc_tables(dir.path(), &["a.md", "bad.md", "--boards", &boards]);
        let text = said(&o);
        assert_eq!(o.status.code(), Some(1), "{text}");
        assert!(text.contains(says), "{text}");
        assert_eq!(
            std::fs::read_to_string(dir.path().join("a.md")).unwrap(),
            good,
            "nothing is written when one file is refused"
        );
    }
}

#[test]
fn the_help_names_every_view() {
    let o = doc_tables(&repo_root(), &["--help"]);
    let help = String::from_utf8_lossy(&o.stdout);
    let help = help.split_whitespace().collect::<Vec<_>>().join(" ");
    for v in terrabench_leaderboards::render::docs::View::ALL {
        assert!(
            help.contains(v.name()),
            "--help lacks view {}: {help}",
            v.name()
        );
    }
    for flag in ["--boards", "--check", "<!-- board-table: BOARD VIEW -->"] {
        assert!(help.contains(flag), "--help lacks {flag}: {help}");
    }
}
