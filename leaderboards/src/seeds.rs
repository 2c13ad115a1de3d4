//! Training seeds as distributions. A neural network's figure depends on its training
//! seed, so one seed's accuracy is one draw: a task that lists `seeds = [...]` for a model
//! gives one entry per seed (`NAME-s<seed>`, [`seed_groups`] undoes the naming through the
//! seed each entry's recipe records), and the board summarises each model as the mean ±
//! sample standard deviation of its seeds' pooled accuracies, with every seed's figure,
//! ranked by the mean. A model run with one seed stays a group of one, labelled as such.
//!
//! Pure function of the board's entries (each re-scored at submission), so the summary
//! cannot disagree with the entries it is made of.

use crate::board::BoardEntry;
use crate::scoring::mean_sd;

/// One seed's entry in a [`SeedGroup`].
#[derive(Debug, Clone, PartialEq)]
pub struct SeedFigure {
    /// The training seed, when the recipe records one.
    pub seed: Option<u64>,
    /// The entry's name.
    pub entry: String,
    /// Its pooled accuracy.
    pub accuracy: f64,
    /// Its pooled macro-F1.
    pub macro_f1: f64,
}

/// A model at one window length over its training seeds.
#[derive(Debug, Clone, PartialEq)]
pub struct SeedGroup {
    /// The entries' name without the seed suffix.
    pub name: String,
    /// Model preset or external model name.
    pub model: String,
    /// Window length (s).
    pub window_s: f64,
    /// Every seed's figures, in seed order.
    pub seeds: Vec<SeedFigure>,
    /// Mean pooled accuracy over the seeds.
    pub accuracy_mean: f64,
    /// Sample standard deviation of the seeds' accuracies (0 for one seed).
    pub accuracy_sd: f64,
    /// Mean macro-F1 over the seeds.
    pub macro_f1_mean: f64,
}

/// The name of `e` without the `-s<seed>` the run matrix appends for its recipe's seed
/// (before any `@<MW>s` window suffix), or its name when it carries none.
fn group_name(e: &BoardEntry) -> String {
    let Some(seed) = e.recipe.as_ref().and_then(|r| r.seed) else {
        return e.name.clone();
    };
    let (stem, window) = match e.name.rfind('@') {
        Some(at) => e.name.split_at(at),
        None => (e.name.as_str(), ""),
    };
    match stem.strip_suffix(&format!("-s{seed}")) {
        Some(base) if !base.is_empty() => format!("{base}{window}"),
        _ => e.name.clone(),
    }
}

/// The board's entries grouped by model over their training seeds, best mean accuracy
/// first (ties by name).
pub fn seed_groups(entries: &[BoardEntry]) -> Vec<SeedGroup> {
    let mut groups: Vec<SeedGroup> = Vec::new();
    for e in entries {
        let name = group_name(e);
        let figure = SeedFigure {
            seed: e.recipe.as_ref().and_then(|r| r.seed),
            entry: e.name.clone(),
            accuracy: e.scores.pooled.accuracy,
            macro_f1: e.scores.pooled.macro_f1,
        };
        match groups
            .iter_mut()
            .find(|g| g.name == name && g.model == e.model && g.window_s == e.window_s)
        {
            Some(g) => g.seeds.push(figure),
            None => groups.push(SeedGroup {
                name,
                model: e.model.clone(),
                window_s: e.window_s,
                seeds: vec![figure],
                accuracy_mean: 0.0,
                accuracy_sd: 0.0,
                macro_f1_mean: 0.0,
            }),
        }
    }
    for g in &mut groups {
        g.seeds
            .sort_by(|a, b| a.seed.cmp(&b.seed).then(a.entry.cmp(&b.entry)));
        let acc: Vec<f64> = g.seeds.iter().map(|s| s.accuracy).collect();
        // One seed: sd 0 (`mean_sd` divides by max(n − 1, 1)).
        (g.accuracy_mean, g.accuracy_sd) = mean_sd(&acc);
        g.macro_f1_mean = mean_sd(&g.seeds.iter().map(|s| s.macro_f1).collect::<Vec<_>>()).0;
    }
    groups.sort_by(|a, b| {
        b.accuracy_mean
            .total_cmp(&a.accuracy_mean)
            .then_with(|| a.name.cmp(&b.name))
    });
    groups
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::fixtures;

    fn entry(name: &str, seed: Option<u64>, accuracy: f64) -> BoardEntry {
        let mut e = fixtures::entry(&fixtures::classes(), name, "cnn", 1.7, accuracy, None, 0);
        e.scores.pooled.accuracy = accuracy;
        e.recipe = Some(crate::results::Recipe {
            preset: "cnn".into(),
            max_epochs: None,
            learning_rate: None,
            seed,
            config_sha256: "sha256:00".into(),
        });
        e
    }

    #[test]
    fn groups_seeds_ranks_by_mean_and_keeps_single_seeds() {
        let entries = vec![
            entry("cnn-s1", Some(1), 0.96),
            entry("svm", None, 0.90),
            entry("cnn-s2", Some(2), 0.80),
            entry("cnn-s3", Some(3), 0.85),
            // A seed suffix that is not its recipe's seed is part of the name.
            entry("odd-s9", Some(4), 0.70),
        ];
        let g = seed_groups(&entries);
        let names: Vec<&str> = g.iter().map(|g| g.name.as_str()).collect();
        assert_eq!(
            names,
            ["svm", "cnn", "odd-s9"],
            "ranked by the mean, not the best seed"
        );
        let cnn = &g[1];
        assert_eq!(
            cnn.seeds.iter().map(|s| s.seed).collect::<Vec<_>>(),
            [Some(1), Some(2), Some(3)]
        );
        assert!((cnn.accuracy_mean - 0.87).abs() < 1e-12);
        let sd = ((0.09f64.powi(2) + 0.07f64.powi(2) + 0.02f64.powi(2)) / 2.0).sqrt();
        assert!((cnn.accuracy_sd - sd).abs() < 1e-12);
        assert_eq!(g[0].seeds.len(), 1);
        assert_eq!(g[0].accuracy_sd, 0.0);
    }

    #[test]
    fn window_suffix_stays_after_the_seed_is_removed() {
        let entries = vec![
            entry("cnn-s1@1.7s", Some(1), 0.9),
            entry("cnn-s2@1.7s", Some(2), 0.8),
        ];
        let g = seed_groups(&entries);
        assert_eq!(g.len(), 1);
        assert_eq!(g[0].name, "cnn@1.7s");
    }
}
