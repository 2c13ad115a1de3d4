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
use crate::entry_name::EntryName;
use crate::metrics::{Figures, Metric, ACCURACY, ALL};
use crate::scoring::mean_sd;

/// One seed's entry in a [`SeedGroup`].
#[derive(Debug, Clone, PartialEq)]
pub struct SeedFigure {
    /// The training seed, when the recipe records one.
    pub seed: Option<u64>,
    /// The entry's name.
    pub entry: String,
    /// Its pooled figures.
    pub figures: Figures<f64>,
}

impl SeedFigure {
    /// Its pooled accuracy.
    pub fn accuracy(&self) -> f64 {
        self.figures.required(ACCURACY)
    }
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
    /// Every metric's mean over the seeds, in [`ALL`] order; `None` when an entry
    /// predates the metric.
    pub means: Vec<(&'static Metric, Option<f64>)>,
}

/// The name of `e` without the `-s<seed>` the run matrix appends for its recipe's seed
/// (its window suffix kept), or its name when it carries none.
fn group_name(e: &BoardEntry) -> String {
    let seed = e.recipe.as_ref().and_then(|r| r.seed);
    EntryName::parse(&e.name, seed, Some(e.window_s))
        .without_seed()
        .to_string()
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
            figures: e.scores.pooled.figures.clone(),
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
                means: Vec::new(),
            }),
        }
    }
    for g in &mut groups {
        g.seeds
            .sort_by(|a, b| a.seed.cmp(&b.seed).then(a.entry.cmp(&b.entry)));
        let acc: Vec<f64> = g.seeds.iter().map(SeedFigure::accuracy).collect();
        // One seed: sd 0 (`mean_sd` divides by max(n − 1, 1)).
        (g.accuracy_mean, g.accuracy_sd) = mean_sd(&acc);
        g.means = ALL
            .iter()
            .map(|&m| {
                let values: Option<Vec<f64>> = g.seeds.iter().map(|s| s.figures.get(m)).collect();
                (m, values.map(|v| mean_sd(&v).0))
            })
            .collect();
    }
    groups.sort_by(|a, b| {
        ACCURACY
            .rank(a.accuracy_mean, b.accuracy_mean)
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
        e.scores.pooled.figures.set(ACCURACY, accuracy);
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
