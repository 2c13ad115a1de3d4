//! Entry names, built and parsed here only. A run matrix entry (model × seed × window
//! length) is named `BASE[-s<seed>][@<window>s]`: the model's name, the training seed when
//! the task trains the model with several seeds, and the window length when the task has
//! several. `results.json`, run directories and boards store the name as text; the parts
//! are recovered with the seed and window length the entry records ([`EntryName::parse`]).
//!
//! One rule says what a valid name is ([`EntryName::check`]): `bench` (task files),
//! `score` (`--name`) and `leaderboard submit` refuse the same names.

use std::fmt;

/// The parts of an entry name.
#[derive(Debug, Clone, PartialEq)]
pub struct EntryName {
    /// The model's name (the task's `name`, else the preset's).
    pub base: String,
    /// The training seed, when the name carries it (`-s<seed>`).
    pub seed: Option<u64>,
    /// The window length (s), when the name carries it (`@<window>s`, the length as an
    /// `f64` prints: `1.7`, `2`).
    pub window_s: Option<f64>,
}

impl fmt::Display for EntryName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.base)?;
        if let Some(s) = self.seed {
            write!(f, "-s{s}")?;
        }
        if let Some(w) = self.window_s {
            write!(f, "@{w}s")?;
        }
        Ok(())
    }
}

impl EntryName {
    /// The parts of `name`, given the seed and window length its entry records: a
    /// `@<window>s` suffix for `window_s`, then a `-s<seed>` suffix for `seed`, are split
    /// off where present. Anything else is part of the base: a `-s9` suffix on an entry
    /// whose seed is 4 belongs to its name, and a suffix is never split off when nothing
    /// would be left.
    pub fn parse(name: &str, seed: Option<u64>, window_s: Option<f64>) -> EntryName {
        let split = |stem: &str, suffix: Option<String>| {
            suffix
                .and_then(|s| stem.strip_suffix(&s).filter(|b| !b.is_empty()))
                .map(str::to_string)
        };
        let (stem, window_s) = match split(name, window_s.map(|w| format!("@{w}s"))) {
            Some(stem) => (stem, window_s),
            None => (name.to_string(), None),
        };
        match split(&stem, seed.map(|s| format!("-s{s}"))) {
            Some(base) => EntryName {
                base,
                seed,
                window_s,
            },
            None => EntryName {
                base: stem,
                seed: None,
                window_s,
            },
        }
    }

    /// The same name without its window suffix.
    pub fn without_window(&self) -> EntryName {
        EntryName {
            window_s: None,
            ..self.clone()
        }
    }

    /// The same name without its seed suffix: the model at that window length over its
    /// seeds.
    pub fn without_seed(&self) -> EntryName {
        EntryName {
            seed: None,
            ..self.clone()
        }
    }

    /// Refuses a `name` that cannot name an entry: it must be usable as one file name
    /// inside a run directory or board (letters, digits and `._-+@=`, not empty, not
    /// starting with a dot, at most 200 bytes: `terrabench_core::output::check_name`).
    /// `what` names the name in the message (`[[models]] entry name`, `--name`).
    pub fn check(what: &str, name: &str) -> crate::Result<()> {
        Ok(terrabench_core::output::check_name(what, name)?)
    }

    /// The file stem of a valid entry name's prediction file on a board: `@`, `+` and `=`
    /// become `_` (`svm-paper001@1.5s` → `svm-paper001_1.5s`).
    pub fn file_stem(name: &str) -> String {
        name.replace(['@', '+', '='], "_")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn name(base: &str, seed: Option<u64>, window_s: Option<f64>) -> EntryName {
        EntryName {
            base: base.into(),
            seed,
            window_s,
        }
    }

    #[test]
    fn display_and_parse_are_inverse() {
        for n in [
            name("cnn", None, None),
            name("cnn", Some(21), None),
            name("cnn-paper001", Some(21), Some(1.5)),
            name("svm-paper001", None, Some(2.0)),
        ] {
            let text = n.to_string();
            assert_eq!(EntryName::parse(&text, n.seed, n.window_s), n, "{text}");
        }
        assert_eq!(name("cnn", Some(2), Some(1.7)).to_string(), "cnn-s2@1.7s");
        assert_eq!(name("svm", None, Some(2.0)).to_string(), "svm@2s");
    }

    #[test]
    fn only_the_recorded_suffixes_are_split_off() {
        // A seed suffix that is not the recorded seed is part of the name.
        assert_eq!(
            EntryName::parse("odd-s9", Some(4), None),
            name("odd-s9", None, None)
        );
        // A name without the suffixes its entry records keeps them unset.
        assert_eq!(
            EntryName::parse("cnn", Some(21), Some(1.7)),
            name("cnn", None, None)
        );
        assert_eq!(
            EntryName::parse("cnn-s1@1.7s", Some(1), Some(1.7)).without_seed(),
            name("cnn", None, Some(1.7))
        );
        assert_eq!(
            EntryName::parse("cnn-s1@1.7s", Some(1), Some(1.7)).without_window(),
            name("cnn", Some(1), None)
        );
        // Nothing is left of a base that is all suffix.
        assert_eq!(
            EntryName::parse("-s3", Some(3), None),
            name("-s3", None, None)
        );
    }

    #[test]
    fn check_is_the_file_name_rule_and_stems_are_plain() {
        for bad in ["", "a b", "../x", ".hidden", "a/b"] {
            let e = EntryName::check("entry name", bad).unwrap_err().to_string();
            assert!(e.contains("cannot be a file name"), "{e}");
        }
        EntryName::check("entry name", "svm-paper001-s21@1.7s").unwrap();
        assert_eq!(
            EntryName::file_stem("svm-paper001@1.5s"),
            "svm-paper001_1.5s"
        );
        assert_eq!(EntryName::file_stem("rf+x=2"), "rf_x_2");
    }
}
