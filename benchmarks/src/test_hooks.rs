//! Kill points: named places where an end-to-end test makes the process die as a crash
//! would (`process::abort`: no destructor runs, nothing is cleaned up), to check what a
//! killed command leaves behind and how the next one copes (`bench --resume`).
//!
//! They are compiled in only with the `test-hooks` cargo feature of this package, which
//! only the end-to-end test crate (`tests/Cargo.toml`) enables. Without it [`reached`] is
//! an empty inline function: neither the variable [`KILL_AT`] nor the abort is in the
//! binary (`cargo build --release -p terrabench`, `cargo install --path benchmarks`).
//!
//! `TERRABENCH_KILL_AT=POINT:N` aborts the process the N-th time it reaches POINT
//! (counted over the process), e.g. `unit-written:3` after a run's third unit file. A new
//! kill point is a [`KillPoint`] variant and a [`reached`] call at its place; the steps of
//! replacing an output (in the core crate, which cannot call this one) reach theirs
//! through the hook [`install`] sets.

#[cfg(feature = "test-hooks")]
use terrabench_core::output::ReplaceStep;

/// The environment variable that arms a kill point (`POINT:N`).
pub const KILL_AT: &str = "TERRABENCH_KILL_AT";

/// A named place where a test can kill the process.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum KillPoint {
    /// A unit file and its checksum sidecar are in a run's staging folder
    /// (`runner::resume::write_unit`).
    UnitWritten,
    /// A board write staged one new prediction file (`board::Step::FileWritten`).
    BoardFileWritten,
    /// A board write staged every new file; `board.json` is not replaced yet.
    BoardStaged,
    /// A board write replaced `board.json`; stale files are not removed yet.
    BoardSwapped,
    /// An output being replaced has its old copy renamed to its backup, the new copy not
    /// yet in place
    /// ([`terrabench_core::output::ReplaceStep::OldSetAside`]).
    OldSetAside,
    /// The new copy of a replaced output is in place, its backup not yet removed
    /// ([`terrabench_core::output::ReplaceStep::NewInPlace`]).
    NewInPlace,
}

impl KillPoint {
    /// Every kill point.
    pub const ALL: [KillPoint; 6] = [
        KillPoint::UnitWritten,
        KillPoint::BoardFileWritten,
        KillPoint::BoardStaged,
        KillPoint::BoardSwapped,
        KillPoint::OldSetAside,
        KillPoint::NewInPlace,
    ];

    /// The point's name in [`KILL_AT`].
    pub fn name(self) -> &'static str {
        match self {
            KillPoint::UnitWritten => "unit-written",
            KillPoint::BoardFileWritten => "board-file-written",
            KillPoint::BoardStaged => "board-staged",
            KillPoint::BoardSwapped => "board-swapped",
            KillPoint::OldSetAside => "old-set-aside",
            KillPoint::NewInPlace => "new-in-place",
        }
    }

    /// The kill point of a board write's step.
    pub fn of_board(step: terrabench_leaderboards::board::Step) -> KillPoint {
        use terrabench_leaderboards::board::Step;
        match step {
            Step::FileWritten => KillPoint::BoardFileWritten,
            Step::Staged => KillPoint::BoardStaged,
            Step::Swapped => KillPoint::BoardSwapped,
        }
    }

    /// The value of [`KILL_AT`] that kills the process the `n`-th time it reaches this
    /// point.
    pub fn at(self, n: usize) -> String {
        format!("{}:{n}", self.name())
    }
}

/// Connects the output module's replacement steps to their kill points; with the
/// `test-hooks` feature only (otherwise nothing is set).
pub fn install() {
    #[cfg(feature = "test-hooks")]
    terrabench_core::output::set_replace_hook(|step| {
        reached(match step {
            ReplaceStep::OldSetAside => KillPoint::OldSetAside,
            ReplaceStep::NewInPlace => KillPoint::NewInPlace,
        })
    });
}

/// The process reached `point`: with the `test-hooks` feature, it is aborted if
/// [`KILL_AT`] names this point and this is the time it names; otherwise nothing happens.
#[inline(always)]
pub fn reached(point: KillPoint) {
    #[cfg(feature = "test-hooks")]
    armed::reached(point);
    #[cfg(not(feature = "test-hooks"))]
    let _ = point;
}

/// The kill points' counting and abort, only in builds with the `test-hooks` feature.
#[cfg(feature = "test-hooks")]
mod armed {
    use std::sync::atomic::{AtomicUsize, Ordering};
    use std::sync::OnceLock;

    use super::{KillPoint, KILL_AT};

    /// The armed point and count, read from the environment once.
    static ARMED: OnceLock<Option<(KillPoint, usize)>> = OnceLock::new();
    /// How often the process reached the armed point.
    static REACHED: AtomicUsize = AtomicUsize::new(0);

    pub(super) fn reached(point: KillPoint) {
        let Some((armed, n)) = *ARMED.get_or_init(from_env) else {
            return;
        };
        if armed == point && REACHED.fetch_add(1, Ordering::SeqCst) + 1 == n {
            eprintln!("{KILL_AT}={}: aborting", point.at(n));
            std::process::abort();
        }
    }

    /// `POINT:N` from [`KILL_AT`]; a value that names no point or count ends the process
    /// with a message (a test that meant to kill it must not run on unkilled).
    fn from_env() -> Option<(KillPoint, usize)> {
        let value = std::env::var(KILL_AT).ok()?;
        let parsed = value.split_once(':').and_then(|(name, n)| {
            let point = KillPoint::ALL.into_iter().find(|p| p.name() == name)?;
            Some((point, n.parse::<usize>().ok().filter(|&n| n > 0)?))
        });
        if parsed.is_none() {
            let known: Vec<&str> = KillPoint::ALL.iter().map(|p| p.name()).collect();
            eprintln!(
                "error: {KILL_AT}={value:?}: expected POINT:N with N >= 1 and POINT one of {}",
                known.join(", ")
            );
            std::process::exit(2);
        }
        parsed
    }
}
