//! Reproduction attempts and the level they give an entry. Every `leaderboard reproduce`
//! adds an [`Attempt`] to the entry's list (who, when, code version, CPU, verdict); none
//! is ever removed, so a failure on another CPU never erases a success. The entry's level
//! ([`super::Verification`]) is derived from the attempts signed by a listed key
//! ([`crate::signing::Keyring`]): the best verdict among them, the latest of that
//! verdict. [`check_levels`] refuses a board whose recorded levels are not what its
//! signed attempts give.

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::{BoardEntry, BoardFile, Reproduction, Verification};
use crate::error::{Error, Result};
use crate::signing::Keyring;

/// The largest probability difference (over every window and class) for which a re-run
/// with every decision equal counts as *reproduced within ε*.
pub const EPSILON: f64 = 1e-5;

/// One re-run of an entry's recipe and what it gave.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "verdict", rename_all = "kebab-case")]
pub enum Attempt {
    /// A byte-identical prediction file.
    Reproduced(Reproduction),
    /// Every decision equal and every probability within [`EPSILON`]
    /// ([`Reproduction::max_difference`] states the largest difference).
    ReproducedWithinEpsilon(Reproduction),
    /// Other decisions, or probabilities further apart than [`EPSILON`].
    NotReproduced(Reproduction),
}

impl Attempt {
    /// The verdict's name, as signed and shown (`reproduced`, ...).
    pub fn verdict(&self) -> &'static str {
        match self {
            Attempt::Reproduced(_) => "reproduced",
            Attempt::ReproducedWithinEpsilon(_) => "reproduced-within-epsilon",
            Attempt::NotReproduced(_) => "not-reproduced",
        }
    }

    /// The record of the attempt.
    pub fn record(&self) -> &Reproduction {
        match self {
            Attempt::Reproduced(r) | Attempt::ReproducedWithinEpsilon(r) => r,
            Attempt::NotReproduced(r) => r,
        }
    }

    /// The record of the attempt, to sign it.
    pub fn record_mut(&mut self) -> &mut Reproduction {
        match self {
            Attempt::Reproduced(r) | Attempt::ReproducedWithinEpsilon(r) => r,
            Attempt::NotReproduced(r) => r,
        }
    }

    /// The level this attempt gives when it is the best signed one.
    pub fn level(&self) -> Verification {
        match self.clone() {
            Attempt::Reproduced(r) => Verification::Reproduced(r),
            Attempt::ReproducedWithinEpsilon(r) => Verification::ReproducedWithinEpsilon(r),
            Attempt::NotReproduced(r) => Verification::NotReproduced(r),
        }
    }

    /// Rank of the verdict, best highest.
    fn rank(&self) -> u8 {
        match self {
            Attempt::Reproduced(_) => 3,
            Attempt::ReproducedWithinEpsilon(_) => 2,
            Attempt::NotReproduced(_) => 1,
        }
    }

    /// The attempt a single level record of an older board stands for (none for
    /// re-scored).
    fn from_level(level: &Verification) -> Option<Attempt> {
        match level.clone() {
            Verification::Rescored => None,
            Verification::Reproduced(r) => Some(Attempt::Reproduced(r)),
            Verification::ReproducedWithinEpsilon(r) => Some(Attempt::ReproducedWithinEpsilon(r)),
            Verification::NotReproduced(r) => Some(Attempt::NotReproduced(r)),
        }
    }
}

/// The message a signature on `attempt` of `entry` (on a board of `benchmark_id`) signs.
pub fn attempt_message(benchmark_id: &str, entry: &BoardEntry, attempt: &Attempt) -> Vec<u8> {
    let recipe = entry.recipe.as_ref().map_or_else(
        || "none".to_string(),
        |r| crate::sha256_hex(&serde_json::to_vec(r).expect("recipes serialize")),
    );
    reproduction_message(&SignedFacts {
        benchmark_id,
        entry: &entry.name,
        predictions_sha256: &entry.predictions_sha256,
        recipe_sha256: recipe,
        verdict: attempt.verdict(),
        max_difference: attempt.record().max_difference,
        record: attempt.record(),
    })
}

/// Why `attempt` does not count: unsigned, or its signature is by no listed key or does
/// not match; `None` when it counts.
pub fn why_not_counted(
    keys: &Keyring,
    benchmark_id: &str,
    entry: &BoardEntry,
    attempt: &Attempt,
) -> Option<String> {
    let Some(sig) = &attempt.record().signature else {
        return Some("unsigned".into());
    };
    keys.check(&attempt_message(benchmark_id, entry, attempt), sig)
        .err()
}

/// The level `entry`'s attempts give: the best verdict among those signed by a key of
/// `keys`, the latest of that verdict (`max_by_key` keeps the last of equal ones);
/// re-scored when none is.
pub fn derived_level(keys: &Keyring, benchmark_id: &str, entry: &BoardEntry) -> Verification {
    entry
        .attempts
        .iter()
        .filter(|a| why_not_counted(keys, benchmark_id, entry, a).is_none())
        .max_by_key(|a| a.rank())
        .map_or(Verification::Rescored, Attempt::level)
}

/// Refuses the board at `path` when an entry's level is not the one its signed attempts
/// give ([`derived_level`]), naming the entry and why; a level record from before
/// attempts were kept is named as such (`leaderboard rescore` keeps it as an unsigned
/// attempt).
pub fn check_levels(board: &BoardFile, keys: &Keyring, path: &Path) -> Result<()> {
    for e in &board.entries {
        let derived = derived_level(keys, &board.benchmark.id, e);
        if derived == e.verification {
            continue;
        }
        let why = if e.attempts.is_empty() {
            "it records no signed attempt (a level from before reproductions were signed: \
             `terrabench leaderboard rescore` keeps it as an unsigned attempt and the entry \
             re-scored)"
                .to_string()
        } else {
            let reasons: Vec<String> = e
                .attempts
                .iter()
                .enumerate()
                .filter_map(|(i, a)| {
                    why_not_counted(keys, &board.benchmark.id, e, a)
                        .map(|w| format!("attempt {} ({}): {w}", i + 1, a.verdict()))
                })
                .collect();
            format!(
                "its attempts signed by a key in {} give {}{}",
                keys.dir().display(),
                derived.name(),
                if reasons.is_empty() {
                    String::new()
                } else {
                    format!("; {}", reasons.join("; "))
                }
            )
        };
        return Err(Error::format(
            path,
            format!(
                "entry {:?} claims \"{}\", but {why}",
                e.name,
                e.verification.name()
            ),
        ));
    }
    Ok(())
}

/// Moves the single level record of every entry of an older board that has no attempts
/// into its list (as the unsigned attempt it is) and sets its level to what its signed
/// attempts give; returns the entries changed.
pub fn migrate_levels(board: &mut BoardFile, keys: &Keyring) -> Vec<String> {
    let id = board.benchmark.id.clone();
    let mut changed = Vec::new();
    for e in &mut board.entries {
        if !e.attempts.is_empty() {
            continue;
        }
        let Some(attempt) = Attempt::from_level(&e.verification) else {
            continue;
        };
        e.attempts.push(attempt);
        e.verification = derived_level(keys, &id, e);
        changed.push(e.name.clone());
    }
    changed
}

/// Adds `attempt` to entry `name` of `board` and sets the entry's level to what its
/// attempts now give.
pub fn add_attempt(
    board: &mut BoardFile,
    keys: &Keyring,
    name: &str,
    attempt: Attempt,
) -> Result<()> {
    let id = board.benchmark.id.clone();
    let entry = board
        .entries
        .iter_mut()
        .find(|e| e.name == name)
        .ok_or_else(|| Error::rejected(format!("the board has no entry {name:?}")))?;
    entry.attempts.push(attempt);
    entry.verification = derived_level(keys, &id, entry);
    Ok(())
}

/// The facts a reproduction signature covers.
#[derive(Debug, Clone, PartialEq)]
struct SignedFacts<'a> {
    /// The board's benchmark id.
    benchmark_id: &'a str,
    /// The entry's name.
    entry: &'a str,
    /// `sha256:` of the board's prediction file the re-run was compared with.
    predictions_sha256: &'a str,
    /// `sha256:` of the entry's recipe (its JSON).
    recipe_sha256: String,
    /// The verdict's name (`reproduced`, `reproduced-within-epsilon`, `not-reproduced`).
    verdict: &'a str,
    /// The largest probability difference, when the files differ.
    max_difference: Option<f64>,
    /// The reproduction record: who, when, code version, CPU.
    record: &'a Reproduction,
}

/// The text a reproduction signature signs: one `key: value` line per fact, in a fixed
/// order, so anyone can rebuild it from the board and check it with `minisign`.
fn reproduction_message(f: &SignedFacts) -> Vec<u8> {
    let diff = f
        .max_difference
        .map_or("none".to_string(), |d| format!("{d:e}"));
    format!(
        "terrabench reproduction 1\nbenchmark: {}\nentry: {}\npredictions: {}\nrecipe: {}\n\
         verdict: {}\nmax_difference: {diff}\ncode_version: {}\ncpu: {}\nby: {}\nat: {}\n",
        f.benchmark_id,
        f.entry,
        f.predictions_sha256,
        f.recipe_sha256,
        f.verdict,
        f.record.code_version,
        f.record.machine,
        f.record.by,
        f.record.at
    )
    .into_bytes()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::fixtures;

    fn record(by: &str) -> Reproduction {
        fixtures::reproduction(by)
    }

    /// `attempt` of entry 0 of `board`, signed with `secret`.
    fn signed(board: &BoardFile, secret: &Path, mut attempt: Attempt) -> Attempt {
        let msg = attempt_message(&board.benchmark.id, &board.entries[0], &attempt);
        attempt.record_mut().signature = Some(crate::signing::sign(secret, &msg, "t").unwrap());
        attempt
    }

    #[test]
    fn a_failure_never_erases_a_success_and_unsigned_attempts_do_not_count() {
        let dir = tempfile::tempdir().unwrap();
        let (secret, _) = crate::signing::keygen(dir.path(), "m").unwrap();
        let keys = Keyring::load(dir.path()).unwrap();
        let mut board = fixtures::single_window_no_latency();
        let name = board.entries[0].name.clone();
        let path = Path::new("board.json");
        // Unsigned: kept, no level.
        add_attempt(&mut board, &keys, &name, Attempt::Reproduced(record("a"))).unwrap();
        assert_eq!(board.entries[0].verification, Verification::Rescored);
        check_levels(&board, &keys, path).unwrap();
        // Signed success, then a signed failure on another CPU: still reproduced.
        let ok = signed(&board, &secret, Attempt::Reproduced(record("b")));
        add_attempt(&mut board, &keys, &name, ok.clone()).unwrap();
        let fail = signed(&board, &secret, Attempt::NotReproduced(record("c")));
        add_attempt(&mut board, &keys, &name, fail).unwrap();
        assert_eq!(board.entries[0].verification, ok.level());
        assert_eq!(board.entries[0].attempts.len(), 3);
        check_levels(&board, &keys, path).unwrap();
        // The signed record edited: it no longer counts, and the claim is refused.
        if let Attempt::Reproduced(r) = &mut board.entries[0].attempts[1] {
            r.machine = "other".into();
        }
        let e = check_levels(&board, &keys, path).unwrap_err().to_string();
        assert!(
            e.contains("claims \"reproduced\"") && e.contains("does not match"),
            "{e}"
        );
    }

    #[test]
    fn an_older_boards_level_is_kept_as_an_unsigned_attempt() {
        let keys = Keyring::default();
        let mut board = fixtures::single_window_no_latency();
        board.entries[0].verification = Verification::Reproduced(record("old"));
        let e = check_levels(&board, &keys, Path::new("b.json"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("leaderboard rescore"), "{e}");
        let name = board.entries[0].name.clone();
        assert_eq!(migrate_levels(&mut board, &keys), [name]);
        assert_eq!(board.entries[0].verification, Verification::Rescored);
        assert_eq!(
            board.entries[0].attempts,
            [Attempt::Reproduced(record("old"))]
        );
        check_levels(&board, &keys, Path::new("b.json")).unwrap();
    }
}
