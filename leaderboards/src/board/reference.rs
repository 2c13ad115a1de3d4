//! The reference of a board's comparisons at one window length, chosen without looking at
//! the test side: the baseline the board declares, else the model with the best mean
//! validation accuracy over its seeds when every entry reports one, else none. Choosing
//! the model that is best on test and then testing it against the others on the same test
//! windows would select on the data the test reads (the "winner's curse"), and its
//! p-values would not mean what they say.
//!
//! [`choose_reference`] reads the entries' names, models, seeds and validation figures,
//! never a test figure, so no edit of a test figure can move the reference.

use serde::{Deserialize, Serialize};

use super::BoardEntry;
use crate::entry_name::EntryName;
use crate::seeds::SeedGroup;

/// How the reference at one window length was chosen, or why there is none.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "by", rename_all = "kebab-case")]
pub enum Reference {
    /// The board's declared baseline.
    Baseline {
        /// Window length (s).
        window_s: f64,
        /// The model (its name without the seed suffix).
        model: String,
    },
    /// The best mean validation accuracy over its seeds (every entry reports one).
    Validation {
        /// Window length (s).
        window_s: f64,
        /// The model.
        model: String,
        /// Its seeds' mean validation accuracy, as the runs reported it.
        validation_accuracy: f64,
    },
    /// Fewer than two models at this window length: nothing to compare.
    FewerThanTwoModels {
        /// Window length (s).
        window_s: f64,
    },
    /// The declared baseline has no entry at this window length.
    BaselineAbsent {
        /// Window length (s).
        window_s: f64,
        /// The declared baseline.
        baseline: String,
    },
    /// No baseline declared, and these entries report no validation accuracy.
    NoValidation {
        /// Window length (s).
        window_s: f64,
        /// The entries without a validation figure.
        lacking: Vec<String>,
    },
}

impl Reference {
    /// The window length it is about.
    pub fn window_s(&self) -> f64 {
        match self {
            Reference::Baseline { window_s, .. }
            | Reference::Validation { window_s, .. }
            | Reference::FewerThanTwoModels { window_s }
            | Reference::BaselineAbsent { window_s, .. }
            | Reference::NoValidation { window_s, .. } => *window_s,
        }
    }

    /// The reference model, when there is one.
    pub fn model(&self) -> Option<&str> {
        match self {
            Reference::Baseline { model, .. } | Reference::Validation { model, .. } => Some(model),
            Reference::FewerThanTwoModels { .. }
            | Reference::BaselineAbsent { .. }
            | Reference::NoValidation { .. } => None,
        }
    }

    /// One sentence saying how the reference was chosen or why there is none, with
    /// `pct` writing a fraction as a percentage (the renderings' own format).
    pub fn sentence(&self, pct: impl Fn(f64) -> String) -> String {
        let at = format!("At {} s", self.window_s());
        match self {
            Reference::Baseline { model, .. } => {
                format!("{at}, the reference is `{model}`, the baseline the board declares.")
            }
            Reference::Validation {
                model,
                validation_accuracy,
                ..
            } => format!(
                "{at}, the reference is `{model}`: no baseline is declared, and it has the best \
                 mean validation accuracy over its seeds ({} %, as the runs reported it).",
                pct(*validation_accuracy)
            ),
            Reference::FewerThanTwoModels { .. } => {
                format!("{at}, no comparison: the board has fewer than two models there.")
            }
            Reference::BaselineAbsent { baseline, .. } => format!(
                "{at}, no comparison: the declared baseline `{baseline}` has no entry there."
            ),
            Reference::NoValidation { lacking, .. } => format!(
                "{at}, no comparison: the board declares no baseline, and {} entr{} report no \
                 validation accuracy (first: `{}`), so no reference can be chosen without the \
                 test figures.",
                lacking.len(),
                if lacking.len() == 1 {
                    "y does"
                } else {
                    "ies do"
                },
                lacking.first().map_or("", String::as_str)
            ),
        }
    }
}

/// Whether `group` is the model `baseline` names: its name, or its name without the
/// window suffix (a baseline named once covers every window length).
pub(super) fn is_baseline(group: &SeedGroup, baseline: &str) -> bool {
    let bare = EntryName::parse(&group.name, None, Some(group.window_s)).without_window();
    group.name == baseline || bare.to_string() == baseline
}

/// The reference at window length `window_s` among `groups` (the models there, made of
/// `entries`): the declared `baseline`, else the best mean validation accuracy over a
/// model's seeds (ties by name) when every entry reports one, else none with the reason.
/// Reads no test figure.
pub fn choose_reference(
    window_s: f64,
    baseline: Option<&str>,
    groups: &[SeedGroup],
    entries: &[&BoardEntry],
) -> Reference {
    if groups.len() < 2 {
        return Reference::FewerThanTwoModels { window_s };
    }
    if let Some(baseline) = baseline {
        return match groups.iter().find(|g| is_baseline(g, baseline)) {
            Some(g) => Reference::Baseline {
                window_s,
                model: g.name.clone(),
            },
            None => Reference::BaselineAbsent {
                window_s,
                baseline: baseline.to_string(),
            },
        };
    }
    let lacking: Vec<String> = entries
        .iter()
        .filter(|e| e.validation_accuracy.is_none())
        .map(|e| e.name.clone())
        .collect();
    if !lacking.is_empty() {
        return Reference::NoValidation { window_s, lacking };
    }
    let validation = |g: &SeedGroup| {
        let v: Vec<f64> = g
            .seeds
            .iter()
            .filter_map(|s| entries.iter().find(|e| e.name == s.entry))
            .filter_map(|e| e.validation_accuracy)
            .collect();
        v.iter().sum::<f64>() / v.len().max(1) as f64
    };
    let best = groups
        .iter()
        .map(|g| (g, validation(g)))
        .min_by(|(a, va), (b, vb)| vb.total_cmp(va).then_with(|| a.name.cmp(&b.name)))
        .expect("two groups or more");
    Reference::Validation {
        window_s,
        model: best.0.name.clone(),
        validation_accuracy: best.1,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics::ACCURACY;
    use crate::render::fixtures;
    use crate::seeds::seed_groups;

    fn entry(
        name: &str,
        model: &str,
        seed: Option<u64>,
        test: f64,
        val: Option<f64>,
    ) -> BoardEntry {
        let mut e = fixtures::entry(&fixtures::classes(), name, model, 1.7, test, None, 0);
        e.scores.pooled.figures.set(ACCURACY, test);
        e.validation_accuracy = val;
        e.recipe = Some(crate::results::Recipe {
            preset: model.into(),
            max_epochs: None,
            learning_rate: None,
            seed,
            config_sha256: "sha256:00".into(),
        });
        e
    }

    fn choose(baseline: Option<&str>, entries: &[BoardEntry]) -> Reference {
        let refs: Vec<&BoardEntry> = entries.iter().collect();
        choose_reference(1.7, baseline, &seed_groups(entries), &refs)
    }

    fn board() -> Vec<BoardEntry> {
        vec![
            entry("cnn-s1", "cnn", Some(1), 0.95, Some(0.80)),
            entry("cnn-s2", "cnn", Some(2), 0.70, Some(0.78)),
            entry("lstm-s1", "lstm", Some(1), 0.90, Some(0.85)),
            entry("lstm-s2", "lstm", Some(2), 0.88, Some(0.70)),
            entry("svm", "svm", None, 0.60, Some(0.81)),
        ]
    }

    #[test]
    fn the_declared_baseline_comes_first() {
        let r = choose(Some("svm"), &board());
        assert_eq!(r.model(), Some("svm"));
        assert!(matches!(r, Reference::Baseline { .. }));
        let r = choose(Some("knn"), &board());
        assert!(matches!(r, Reference::BaselineAbsent { .. }), "{r:?}");
        assert!(r.sentence(|x| x.to_string()).contains("`knn` has no entry"));
    }

    #[test]
    fn else_the_best_mean_validation_accuracy_over_seeds() {
        // Means: cnn 0.79, lstm 0.775, svm 0.81: svm, though last on test.
        let r = choose(None, &board());
        assert_eq!(r.model(), Some("svm"));
        match r {
            Reference::Validation {
                validation_accuracy,
                ..
            } => assert!((validation_accuracy - 0.81).abs() < 1e-12),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn a_forged_test_figure_cannot_move_the_reference() {
        let honest = choose(None, &board());
        let mut forged = board();
        for e in &mut forged {
            let boosted = if e.model == "lstm" { 0.999 } else { 0.1 };
            e.scores.pooled.figures.set(ACCURACY, boosted);
        }
        assert_eq!(choose(None, &forged), honest);
        assert_eq!(choose(Some("cnn"), &forged), choose(Some("cnn"), &board()));
    }

    #[test]
    fn no_reference_without_baseline_or_every_validation_figure() {
        let mut entries = board();
        entries[4].validation_accuracy = None;
        let r = choose(None, &entries);
        assert_eq!(
            r,
            Reference::NoValidation {
                window_s: 1.7,
                lacking: vec!["svm".into()]
            }
        );
        assert!(r.sentence(|x| x.to_string()).contains("1 entry does"));
        let one = vec![entry("svm", "svm", None, 0.6, None)];
        assert_eq!(
            choose(Some("svm"), &one),
            Reference::FewerThanTwoModels { window_s: 1.7 }
        );
    }

    #[test]
    fn a_baseline_named_once_covers_every_window_length() {
        let mut e = entry("svm@1.7s", "svm", None, 0.6, None);
        e.name = "svm@1.7s".into();
        let groups = seed_groups(&[e.clone(), entry("cnn@1.7s", "cnn", None, 0.9, None)]);
        let refs = [&e];
        let r = choose_reference(1.7, Some("svm"), &groups, &refs);
        assert_eq!(r.model(), Some("svm@1.7s"));
    }
}
