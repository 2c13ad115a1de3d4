//! The views on boards built by hand, and the rewriting of marked blocks.

use super::*;
use crate::board::{BoardEntry, BOARD_JSON};
use crate::metrics::ACCURACY;
use crate::render::fixtures;
use crate::results::Recipe;

/// An entry of `model` at `window_s` with pooled accuracy `acc`, trained at `seed`.
fn seeded(name: &str, model: &str, window_s: f64, seed: Option<u64>, acc: f64) -> BoardEntry {
    let mut e = fixtures::entry(&fixtures::classes(), name, model, window_s, acc, None, 0);
    e.scores.pooled.figures.set(ACCURACY, acc);
    e.recipe = Some(Recipe {
        preset: model.into(),
        max_epochs: None,
        learning_rate: None,
        seed,
        config_sha256: "sha256:00".into(),
    });
    e
}

/// A board of `cnn` at seeds 21–23, `cnn-paper001` at 21 and 22, and `svm` without a seed.
fn seeds_board() -> BoardFile {
    let cl = fixtures::classes();
    let refs: Vec<&str> = cl.iter().map(String::as_str).collect();
    fixtures::board(
        &refs,
        &[1.7],
        vec![
            seeded("cnn-s21", "cnn", 1.7, Some(21), 0.90),
            seeded("cnn-s22", "cnn", 1.7, Some(22), 0.95),
            seeded("cnn-s23", "cnn", 1.7, Some(23), 0.91),
            seeded("cnn-paper001-s21", "cnn-paper001", 1.7, Some(21), 0.80),
            seeded("cnn-paper001-s22", "cnn-paper001", 1.7, Some(22), 0.84),
            seeded("svm", "svm", 1.7, None, 0.85),
        ],
    )
}

/// The lines of a Markdown table, without its header and alignment rows.
fn body(md: &str) -> Vec<&str> {
    md.lines().skip(2).collect()
}

#[test]
fn presets_are_the_seed_21_or_unseeded_entries_with_every_carried_figure() {
    let md = View::Presets.markdown(&seeds_board());
    let head = md.lines().next().unwrap();
    assert_eq!(
        head,
        "| entry | verified | accuracy % [95 % CI] | macro-F1 [95 % CI] | balanced accuracy % \
         [95 % CI] | per fold % (mean ± std) | latency p50, ms (claimed / re-measured) | \
         model size | training (claimed) |"
    );
    let rows = body(&md);
    let names: Vec<&str> = rows
        .iter()
        .map(|r| r.split(" | ").next().unwrap())
        .collect();
    assert_eq!(names, ["| `cnn-s21`", "| `svm`", "| `cnn-paper001-s21`"]);
    assert!(
        rows[0].starts_with("| `cnn-s21` | re-scored | 90.00 ["),
        "{}",
        rows[0]
    );
    assert!(
        rows[0].contains(" | — / — | "),
        "no latency claimed or re-measured"
    );
    // A board that predates a metric shows no column for it.
    let mut old = seeds_board();
    for e in &mut old.entries {
        let mut v = serde_json::to_value(&e.scores.pooled).unwrap();
        v.as_object_mut().unwrap().remove("balanced_accuracy");
        e.scores.pooled = serde_json::from_value(v).unwrap();
    }
    assert!(!View::Presets.markdown(&old).contains("balanced"));
}

#[test]
fn per_class_heads_each_class_as_it_is_named() {
    let md = View::PerClass.markdown(&seeds_board());
    assert_eq!(
        md.lines().next().unwrap(),
        "| entry | CONCRETE | DIRT_ROAD | PLOUGHED & wet | <UNPLOUGHED> |"
    );
    assert_eq!(body(&md).len(), 3);
    assert_eq!(body(&md)[0].matches(" | ").count(), 4);
}

#[test]
fn seeds_show_each_seeded_model_ranked_by_its_mean() {
    let md = View::Seeds.markdown(&seeds_board());
    assert_eq!(
        md,
        "| model | seed 21 | seed 22 | seed 23 | mean ± sd |\n|---|---:|---:|---:|---:|\n\
         | `cnn` | 90.00 | 95.00 | 91.00 | 92.00 ± 2.65 |\n\
         | `cnn-paper001` | 80.00 | 84.00 | — | 82.00 ± 2.83 |\n"
    );
    let cnn = View::SeedsCnn.markdown(&seeds_board());
    assert_eq!(
        body(&cnn),
        ["| `cnn` | 90.00 | 95.00 | 91.00 | 92.00 ± 2.65 |"]
    );
}

#[test]
fn comparisons_show_every_pair_with_the_holm_adjusted_p() {
    let board = seeds_board();
    let md = View::Comparisons.markdown(&board);
    assert_eq!(body(&md).len(), board.comparisons.len());
    assert!(md.starts_with(
        "| reference a | b | seeds a / b | accuracy a / b % (seed mean) | difference, points \
         [95 % CI] | only a / only b correct | clustered McNemar p, Holm-adjusted |\n"
    ));
    // Five comparisons of raw p 0.0121: Holm multiplies the smallest by five.
    let holm = board.comparisons[0].p_holm.unwrap();
    assert!((holm - 5.0 * 0.0121).abs() < 1e-12);
    let p = crate::render::p_value(holm);
    assert!(
        body(&md)[0].ends_with(&format!("| 31 / 12 | {p} |")),
        "{md}"
    );
}

#[test]
fn by_window_has_a_column_per_length_and_the_first_models_lead() {
    let cl = fixtures::classes();
    let refs: Vec<&str> = cl.iter().map(String::as_str).collect();
    let mut entries = Vec::new();
    for (w, base) in [(0.5, 0.70), (2.0, 0.90)] {
        for (seed, d) in [(21, 0.0), (22, 0.02)] {
            let name = format!("cnn-s{seed}@{w}s");
            entries.push(seeded(&name, "cnn", w, Some(seed), base + d));
        }
        entries.push(seeded(&format!("svm@{w}s"), "svm", w, None, base - 0.1));
    }
    let md = View::ByWindow.markdown(&fixtures::board(&refs, &[0.5, 2.0], entries));
    assert_eq!(
        md,
        "|  | MW 0.5 s | MW 2 s |\n|---|---:|---:|\n\
         | `cnn`, seed 21 | 70.00 | 90.00 |\n\
         | `cnn`, seeds 21, 22, mean ± sd | 71.00 ± 1.41 | 91.00 ± 1.41 |\n\
         | `svm` | 60.00 | 80.00 |\n\
         | `cnn` (seed 21) − `svm`, points | 10.0 | 10.0 |\n"
    );
}

#[test]
fn variants_list_every_entrys_variants() {
    let mut board = seeds_board();
    assert_eq!(body(&View::Variants.markdown(&board)).len(), 0);
    let pooled = board.entries[0].scores.pooled.clone();
    board.entries[0].variants = vec![crate::results::VariantScores {
        name: "product a+b".into(),
        pooled,
        fold_accuracy: vec![0.9],
    }];
    let md = View::Variants.markdown(&board);
    assert!(md.starts_with("| entry | variant | accuracy % | macro-F1 | balanced accuracy % |\n"));
    assert!(
        body(&md)[0].starts_with("| `cnn-s22` | product a+b | 95.00 | "),
        "{md}"
    );
}

/// A folder of boards holding `seeds_board()` as `b`.
fn boards_dir() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir(dir.path().join("b")).unwrap();
    seeds_board()
        .write(&dir.path().join("b").join(BOARD_JSON))
        .unwrap();
    dir
}

#[test]
fn refresh_rewrites_the_blocks_and_nothing_else() {
    let dir = boards_dir();
    let mut boards = Boards::new(dir.path(), Keyring::default());
    let seeds = View::Seeds.markdown(&seeds_board());
    let doc = format!(
        "# Title\n\nProse naming `<!-- board-table: b seeds -->` inline.\n\n\
         <!-- board-table: b seeds -->\n| old |\n|---|\n| 1 |\n<!-- board-table: end -->\n\n\
         <!-- board-table: b seeds -->\n{seeds}<!-- board-table: end -->\ntail"
    );
    let r = refresh(Path::new("d.md"), &doc, &mut boards).unwrap();
    assert_eq!(r.blocks.len(), 2);
    let stale: Vec<&Block> = r.stale().collect();
    assert_eq!(stale.len(), 1);
    assert_eq!(
        (stale[0].line, stale[0].label()),
        (5, "b seeds".to_string())
    );
    let d = stale[0].difference.as_ref().unwrap();
    assert_eq!((d.line, d.doc.as_str()), (6, "| old |"));
    assert_eq!(d.board, seeds.lines().next().unwrap());
    let expected = doc.replacen("| old |\n|---|\n| 1 |\n", &seeds, 1);
    assert_eq!(r.text, expected);
    let again = refresh(Path::new("d.md"), &r.text, &mut boards).unwrap();
    assert_eq!((again.stale().count(), again.text), (0, expected));
}

#[test]
fn a_bad_marker_is_refused_naming_the_file_and_line() {
    let dir = boards_dir();
    let mut boards = Boards::new(dir.path(), Keyring::default());
    let cases = [
        (
            "<!-- board-table: b nonsense -->\n",
            "line 1: unknown view `nonsense`",
        ),
        (
            "x\n<!-- board-table: nowhere seeds -->\n<!-- board-table: end -->\n",
            "line 2: board `nowhere`",
        ),
        (
            "<!-- board-table: ../b seeds -->\n<!-- board-table: end -->\n",
            "cannot be a file name",
        ),
        (
            "<!-- board-table: b seeds -->\n| x |\n",
            "line 1: the block `b seeds` has no",
        ),
        (
            "\n<!-- board-table: end -->\n",
            "line 2: `<!-- board-table: end -->` closes no block",
        ),
        (
            "<!-- board-table: b seeds -->\n<!-- board-table: b presets -->\n",
            "line 2: a block opens inside the block of line 1",
        ),
        ("<!-- board-table: b -->\n", "line 1: a marker is"),
        (
            "<!-- board-table: b seeds\n",
            "line 1: a <!-- board-table: marker must end",
        ),
    ];
    for (doc, says) in cases {
        let e = refresh(Path::new("docs/x.md"), doc, &mut boards)
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("docs/x.md: ") && e.contains(says),
            "{doc:?}: {e}"
        );
    }
}

#[test]
fn files_are_found_sorted_and_written_only_when_stale() {
    let boards_dir = boards_dir();
    let docs = tempfile::tempdir().unwrap();
    std::fs::create_dir(docs.path().join("sub")).unwrap();
    let stale = "<!-- board-table: b seeds -->\n<!-- board-table: end -->\n";
    std::fs::write(docs.path().join("sub/a.md"), stale).unwrap();
    std::fs::write(docs.path().join("b.md"), "no blocks\n").unwrap();
    std::fs::write(docs.path().join("c.txt"), stale).unwrap();
    let paths = [docs.path().to_path_buf()];
    let mut boards = Boards::new(boards_dir.path(), Keyring::default());
    let files = refresh_files(&paths, &mut boards).unwrap();
    let names: Vec<PathBuf> = files.iter().map(|f| f.path.clone()).collect();
    assert_eq!(
        names,
        [docs.path().join("b.md"), docs.path().join("sub/a.md")]
    );
    assert_eq!(write(&files).unwrap(), 1);
    let again = refresh_files(&paths, &mut boards).unwrap();
    assert_eq!(again.iter().map(|f| f.stale().count()).sum::<usize>(), 0);
    assert_eq!(write(&again).unwrap(), 0);
}

#[test]
fn a_level_no_listed_key_signed_is_refused() {
    let dir = boards_dir();
    let mut board = seeds_board();
    board.entries[0].verification =
        crate::board::Verification::Reproduced(fixtures::reproduction("forger"));
    board.content_sha256 = board.compute_hash();
    board.write(&dir.path().join("b").join(BOARD_JSON)).unwrap();
    let mut boards = Boards::new(dir.path(), Keyring::default());
    let doc = "<!-- board-table: b seeds -->\n<!-- board-table: end -->\n";
    let e = refresh(Path::new("d.md"), doc, &mut boards)
        .unwrap_err()
        .to_string();
    assert!(e.contains("claims \"reproduced\""), "{e}");
}
