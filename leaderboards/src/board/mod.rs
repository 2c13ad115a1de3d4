//! A leaderboard: a folder with `board.json` (the benchmark and the task it is bound to,
//! the verified entries with the metrics recomputed at submission and their verification
//! level, the paired comparisons, the history of every change and a content hash), the
//! accepted prediction files under `predictions/`, and the rendered `README.md` and
//! `index.html`.
//!
//! - [`submit`]: an entry is accepted only when its benchmark id matches the board's, its
//!   prediction file hashes to what `results.json` says, every test window is present
//!   exactly once with valid probabilities, and the metrics `results.json` claims equal the
//!   re-scored ones;
//! - [`verify`]: every stored prediction file re-scored, every hash and every level
//!   checked (a level above re-scored needs an [`Attempt`] signed by a listed key);
//! - [`Verification`]: re-scored, reproduced, reproduced within ε or not reproduced
//!   (`docs/trust.md`).
//!
//! Every write starts from a board that passes [`verify`] and is all or nothing
//! ([`commit`]): new prediction files never overwrite a stored one, and the one rename of
//! `board.json` switches from the old board to the new.

mod attempts;
mod commit;
mod comparisons;
mod reference;
mod submit;
mod verify;

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::compare::Comparison;
use crate::error::{Error, Result};
use crate::metrics::ACCURACY;
use crate::results::{BenchmarkInfo, Latency, Provenance, Recipe, Scores, VariantScores};
use crate::truth::Truth;

pub use attempts::{
    add_attempt, attempt_message, check_levels, derived_level, migrate_levels, why_not_counted,
    Attempt, EPSILON,
};
pub use commit::{stale_files, Against, Step, Writer};
pub use reference::{choose_reference, Reference};
pub use submit::{init, submit, SubmitReport};
pub use verify::{record_reproduction, rescore, set_baseline, verify, VerifyReport};

/// File name of the board's JSON.
pub const BOARD_JSON: &str = "board.json";

/// Folder (inside the board folder) of the accepted prediction files.
pub const PREDICTIONS_DIR: &str = "predictions";

/// File name of a run's results.
pub const RESULTS_JSON: &str = "results.json";

/// Value of [`BoardFile::schema`].
pub const BOARD_SCHEMA: &str = "terrabench-board";

/// Newest `board.json` schema version this build writes and reads.
pub const BOARD_SCHEMA_VERSION: u32 = 2;

/// One accepted entry.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BoardEntry {
    /// Entry name, unique on the board (a submission of the same name is refused unless
    /// it asks to replace the entry).
    pub name: String,
    /// Model preset or external model name.
    pub model: String,
    /// Window length (s).
    pub window_s: f64,
    /// Accepted prediction file, relative to the board folder.
    pub predictions: String,
    /// `sha256:` of that file.
    pub predictions_sha256: String,
    /// Metrics recomputed by the board from the prediction file.
    pub scores: Scores,
    /// Fusion ablation as the run reported it (not re-scored: the parts' predictions are
    /// not in the prediction file).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub variants: Vec<VariantScores>,
    /// Latency claimed by the run (fold 0's model), when any.
    #[serde(default)]
    pub latency: Option<Latency>,
    /// Model size claimed by the run, when any.
    #[serde(default)]
    pub model_size_bytes: Option<usize>,
    /// Total fit time over folds claimed by the run (s).
    #[serde(default)]
    pub training_s: Option<f64>,
    /// Mean over folds of the accuracy on each fold's validation partitions, as the run
    /// reported it (a claim, not re-scored: the validation windows' predictions are not
    /// in the prediction file); present when every fold reported one. What the board's
    /// reference may be chosen by ([`Reference`]), never a test figure.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub validation_accuracy: Option<f64>,
    /// Provenance of the run the entry came from.
    pub provenance: Provenance,
    /// How a built-in preset made the predictions, when it did (`leaderboard reproduce`
    /// re-runs it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub recipe: Option<Recipe>,
    /// How far the entry is verified: the level its signed [`BoardEntry::attempts`] give
    /// ([`derived_level`]), with that attempt's record.
    #[serde(default)]
    pub verification: Verification,
    /// Every reproduction attempt, oldest first: none is removed while the entry stands
    /// (a replaced entry starts with none: the attempts were of the old file).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub attempts: Vec<Attempt>,
}

/// A whole `board.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BoardFile {
    /// Always [`BOARD_SCHEMA`].
    pub schema: String,
    /// [`BOARD_SCHEMA_VERSION`] when written by this build.
    pub schema_version: u32,
    /// The benchmark every entry was scored on.
    pub benchmark: BenchmarkInfo,
    /// Entries, best pooled accuracy first (ties by name).
    pub entries: Vec<BoardEntry>,
    /// Paired comparisons: at each window length, the reference model against every
    /// other model, each over its seeds, p-values Holm-adjusted over all of them.
    pub comparisons: Vec<Comparison>,
    /// The model the board declares as its baseline (`leaderboard init --baseline`,
    /// `leaderboard baseline`): the reference of its comparisons wherever it has entries.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub baseline: Option<String>,
    /// How each window length's reference was chosen, or why there is none; absent on a
    /// board whose comparisons predate this (best single entry against every other, no
    /// adjustment: `leaderboard rescore` re-derives them).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub references: Option<Vec<Reference>>,
    /// The task the board is bound to (`leaderboard init`): every truth comes from it.
    #[serde(default)]
    pub task: Option<BoardTask>,
    /// Every change to the board, oldest first.
    #[serde(default)]
    pub history: Vec<BoardEvent>,
    /// `sha256:` of this file's content with this field empty, so a hand edit of any figure
    /// is detected ([`BoardFile::check_integrity`]).
    #[serde(default)]
    pub content_sha256: String,
}

impl BoardFile {
    /// An empty board for `benchmark`, bound to `task`.
    pub fn new(benchmark: BenchmarkInfo, task: BoardTask) -> BoardFile {
        BoardFile {
            schema: BOARD_SCHEMA.into(),
            schema_version: BOARD_SCHEMA_VERSION,
            benchmark,
            entries: Vec::new(),
            comparisons: Vec::new(),
            baseline: None,
            references: Some(Vec::new()),
            task: Some(task),
            history: Vec::new(),
            content_sha256: String::new(),
        }
    }

    /// Reads and checks `path`: refuses another schema, a newer version, bad JSON.
    pub fn read(path: &Path) -> Result<BoardFile> {
        crate::read_versioned(path, BOARD_SCHEMA, BOARD_SCHEMA_VERSION)
    }

    /// Reads `dir/board.json` and checks its integrity ([`BoardFile::check_integrity`]).
    pub fn open(dir: &Path) -> Result<BoardFile> {
        let path = dir.join(BOARD_JSON);
        if !path.is_file() {
            return Err(Error::rejected(format!(
                "{} is not a leaderboard (no {BOARD_JSON}): create one with `terrabench \
                 leaderboard init {} --task TASK`",
                dir.display(),
                dir.display()
            )));
        }
        let board = BoardFile::read(&path)?;
        board.check_integrity(&path)?;
        Ok(board)
    }

    /// The hash [`BoardFile::content_sha256`] must hold.
    pub fn compute_hash(&self) -> String {
        let mut blank = self.clone();
        blank.content_sha256.clear();
        crate::sha256_hex(&serde_json::to_vec(&blank).expect("boards serialize"))
    }

    /// Refuses a board whose content does not hash to its recorded hash: a hand edit, or
    /// a board written before the hash existed (schema version 1; re-publish it).
    pub fn check_integrity(&self, path: &Path) -> Result<()> {
        if self.content_sha256.is_empty() {
            return Err(Error::format(
                path,
                "no content hash (a board written before schema version 2): re-publish it \
                 with `leaderboard init --force` and `leaderboard submit`",
            ));
        }
        // The message never gives the hash the content has: it would make an edit pass.
        if self.content_sha256 != self.compute_hash() {
            return Err(Error::format(
                path,
                "content does not match its hash (edited by hand, or written by another \
                 tool): restore the board from version control; boards change only through \
                 `terrabench leaderboard`",
            ));
        }
        Ok(())
    }

    /// Sets the content hash and writes `path` atomically (pretty JSON, trailing newline).
    pub fn write(&mut self, path: &Path) -> Result<()> {
        self.content_sha256 = self.compute_hash();
        crate::write_json(path, self)
    }

    /// Appends `event` to the history.
    pub fn record(&mut self, action: &str, entries: Vec<String>, actor: &Actor) {
        self.history.push(BoardEvent {
            at: actor.at.clone(),
            by: actor.by.clone(),
            code_version: actor.code_version.clone(),
            action: action.into(),
            entries,
        });
    }
}

/// The task a board is bound to: the truth of every submission and reproduction is
/// derived from it, never from a submission.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BoardTask {
    /// The task file, relative to the board folder (or absolute).
    pub path: String,
    /// `sha256:` of the task file's text when the board was created.
    pub sha256: String,
}

/// Who changes a board, when, with which code: stamped on every history event and
/// reproduction.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Actor {
    /// UTC time, RFC 3339.
    pub at: String,
    /// `user@host`.
    pub by: String,
    /// Code version (git commit, `-dirty` when the tree had changes).
    pub code_version: String,
}

/// One change to a board.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BoardEvent {
    /// UTC time, RFC 3339.
    pub at: String,
    /// `user@host`.
    pub by: String,
    /// Code version that made the change.
    pub code_version: String,
    /// `init`, `submit`, `replace`, `reproduce` or `rescore`.
    pub action: String,
    /// The entries concerned.
    pub entries: Vec<String>,
}

/// How far an entry is verified (`docs/trust.md`).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(tag = "level", rename_all = "kebab-case")]
pub enum Verification {
    /// Its prediction file was re-scored against the truth at submission; latency, size,
    /// training time and variants are the submitter's claims.
    #[default]
    Rescored,
    /// `leaderboard reproduce` re-ran its recipe and got a byte-identical prediction file.
    Reproduced(Reproduction),
    /// A re-run gave every decision equal and every probability within [`EPSILON`].
    ReproducedWithinEpsilon(Reproduction),
    /// `leaderboard reproduce` re-ran its recipe and got other predictions.
    NotReproduced(Reproduction),
}

impl Verification {
    /// The level's name as the boards show it.
    pub fn name(&self) -> &'static str {
        match self {
            Verification::Rescored => "re-scored",
            Verification::Reproduced(_) => "reproduced",
            Verification::ReproducedWithinEpsilon(_) => "reproduced within ε",
            Verification::NotReproduced(_) => "not reproduced",
        }
    }

    /// The attempt's record behind a level above re-scored.
    pub fn record(&self) -> Option<&Reproduction> {
        match self {
            Verification::Rescored => None,
            Verification::Reproduced(r) | Verification::ReproducedWithinEpsilon(r) => Some(r),
            Verification::NotReproduced(r) => Some(r),
        }
    }
}

/// One reproduction of an entry.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Reproduction {
    /// UTC time, RFC 3339.
    pub at: String,
    /// `user@host`.
    pub by: String,
    /// Code version that re-ran it.
    pub code_version: String,
    /// CPU of the reproducing machine.
    pub machine: String,
    /// Latency re-measured on that machine (fold 0's model), beside the claimed one.
    #[serde(default)]
    pub latency: Option<Latency>,
    /// The first window whose prediction differs (not reproduced only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub first_difference: Option<String>,
    /// The largest difference of any probability between the stored and the re-run file,
    /// when they differ.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_difference: Option<f64>,
    /// The signature of the attempt ([`attempt_message`]), when it was signed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub signature: Option<crate::signing::Signature>,
}

/// The bytes of the file `path` and their `sha256:` hash.
pub(crate) fn read_hashed(path: &Path) -> Result<(Vec<u8>, String)> {
    let bytes = std::fs::read(path).map_err(|source| Error::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let sha = crate::sha256_hex(&bytes);
    Ok((bytes, sha))
}

/// A figure where a claim and a re-scoring differ: its path, the claimed and the
/// recomputed value.
pub(crate) type Difference = (String, String, String);

/// The scores the prediction file `path` gives against `truth`, and the first figure
/// where `claimed` differs from them ([`first_difference`]; a macro-F1 interval that
/// [`Scores::predates_fixed_labels`] is not compared). The claimed figures went
/// through JSON text and back, which is exact with serde_json's `float_roundtrip` feature
/// (workspace Cargo.toml).
pub(crate) fn rescore_file(
    truth: &Truth,
    path: &Path,
    claimed: &Scores,
) -> Result<(Scores, Option<Difference>)> {
    let set = crate::predictions::read(path)?;
    let eval = crate::evaluate::evaluate(truth, &set, &path.display().to_string())?;
    let mut claimed_json = serde_json::to_value(claimed).expect("scores serialize");
    let recomputed = serde_json::to_value(&eval.scores).expect("scores serialize");
    if claimed.predates_fixed_labels() {
        // Made before macro-F1's resamples had a fixed label set: that interval is
        // re-derived, never compared (every other figure still is).
        for key in ["macro_f1_labels", crate::metrics::MACRO_F1.id] {
            claimed_json["ci"][key] = recomputed["ci"][key].clone();
        }
    }
    let difference = first_difference(&claimed_json, &recomputed, "");
    Ok((eval.scores, difference))
}

/// Sorts `entries` best first by pooled accuracy (the ranking figure, in its direction),
/// ties by name: the order of a board's entries.
pub fn rank(entries: &mut [BoardEntry]) {
    entries.sort_by(|a, b| {
        ACCURACY
            .rank(a.scores.pooled.accuracy(), b.scores.pooled.accuracy())
            .then_with(|| a.name.cmp(&b.name))
    });
}

/// Path of the first figure where `claimed` and `recomputed` differ (`pooled.accuracy`,
/// `folds[2].per_class[0].recall`, ...), with both values. A figure of a metric that is not
/// required ([`crate::metrics::Metric::required`]) and that `claimed` lacks is no
/// difference: the claim predates the metric (`docs/results-format.md`, "Figures and
/// schema").
pub(crate) fn first_difference(
    claimed: &serde_json::Value,
    recomputed: &serde_json::Value,
    at: &str,
) -> Option<Difference> {
    use serde_json::Value;
    let join = |key: &str| {
        if at.is_empty() {
            key.to_string()
        } else {
            format!("{at}.{key}")
        }
    };
    match (claimed, recomputed) {
        (Value::Object(a), Value::Object(b)) => {
            for (k, vb) in b {
                match a.get(k) {
                    Some(va) => {
                        if let Some(d) = first_difference(va, vb, &join(k)) {
                            return Some(d);
                        }
                    }
                    None if crate::metrics::find(k).is_some_and(|m| !m.required) => {}
                    None => return Some((join(k), "nothing".into(), vb.to_string())),
                }
            }
            a.iter()
                .find(|(k, _)| !b.contains_key(*k))
                .map(|(k, va)| (join(k), va.to_string(), "nothing".into()))
        }
        (Value::Array(a), Value::Array(b)) if a.len() == b.len() => a
            .iter()
            .zip(b)
            .enumerate()
            .find_map(|(i, (va, vb))| first_difference(va, vb, &format!("{at}[{i}]"))),
        (Value::Array(a), Value::Array(b)) => Some((
            at.to_string(),
            format!("{} items", a.len()),
            format!("{} items", b.len()),
        )),
        (a, b) if a == b => None,
        (a, b) => Some((at.to_string(), a.to_string(), b.to_string())),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_difference_names_the_figure() {
        let a = serde_json::json!({"pooled": {"accuracy": 0.9, "f": [1, 2]}, "x": 1});
        let b = serde_json::json!({"pooled": {"accuracy": 0.8, "f": [1, 2]}, "x": 1});
        let d = first_difference(&a, &b, "").unwrap();
        assert_eq!(d, ("pooled.accuracy".into(), "0.9".into(), "0.8".into()));
        let c = serde_json::json!({"pooled": {"accuracy": 0.9, "f": [1, 3]}, "x": 1});
        assert_eq!(first_difference(&a, &c, "").unwrap().0, "pooled.f[1]");
        assert!(first_difference(&a, &a, "").is_none());
        // A required figure or an unknown key that the claim lacks is a difference.
        let old = serde_json::json!({"accuracy": 0.9, "macro_f1": 0.8});
        let mut new = old.clone();
        new["not_a_metric"] = serde_json::json!(0.7);
        assert_eq!(first_difference(&old, &new, "").unwrap().0, "not_a_metric");
        let lacking = serde_json::json!({"macro_f1": 0.8});
        assert_eq!(first_difference(&lacking, &old, "").unwrap().0, "accuracy");
        // A figure of a later, not required metric that the claim lacks is none.
        let mut later = old.clone();
        later["balanced_accuracy"] = serde_json::json!(0.7);
        assert!(first_difference(&old, &later, "").is_none());
    }

    #[test]
    fn board_file_version_checks() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join(BOARD_JSON);
        std::fs::write(
            &path,
            r#"{"schema": "terrabench-board", "schema_version": 9}"#,
        )
        .unwrap();
        assert!(matches!(
            BoardFile::read(&path),
            Err(Error::NewerSchema {
                found: 9,
                supported: BOARD_SCHEMA_VERSION,
                ..
            })
        ));
        std::fs::write(&path, r#"{"schema": "other", "schema_version": 1}"#).unwrap();
        let e = BoardFile::read(&path).unwrap_err().to_string();
        assert!(e.contains("not a terrabench-board file"), "{e}");
        std::fs::write(&path, "{").unwrap();
        assert!(BoardFile::read(&path)
            .unwrap_err()
            .to_string()
            .contains("not JSON"));
    }
}
