//! Golden test of `terrabench_models::minirocket` against aeon 1.6's `MiniRocket` and
//! scikit-learn's `StandardScaler` + `RidgeClassifierCV` (`tests/python/ref_minirocket.py`).
//!
//! The deterministic parts are compared directly: the 84 kernels, the dilations and
//! features per dilation for several (series length, features, dilations), the bias
//! quantiles. aeon's random draws (numpy's channel combinations) are not reproduced;
//! instead aeon is fitted on **one** series (its bias fit then draws that series for
//! every kernel), its fitted channel combinations are handed to
//! [`Parameters::from_parts`], and the Rust bias fit on the same series and the Rust
//! transform of further series are compared with aeon's. On integer-valued series every
//! `float32` sum is exact, so the features must be equal bit for bit (the biases, a
//! quantile's interpolation rounded under numba's fastmath, to an ulp); on real
//! values aeon's `fastmath` may re-associate the sums, so a PPV may differ by a count
//! where an output lies within rounding of a bias (bounded below). The ridge must choose
//! the same α, give the same leave-one-out errors per α and the same decisions.

use super::{floats, usizes};
use serde_json::{json, Value};
use terrabench_e2e::{python_has, run_python_json};
use terrabench_models::minirocket::kernels::{fit_dilations, quantiles, Parameters, INDICES};
use terrabench_models::minirocket::ridge::{default_alphas, RidgeClassifier};
use terrabench_models::minirocket::transform::{fit_biases_from, transform};
use terrabench_models::rng::SplitMix64;
use terrabench_models::standardize::Standardizer;
use terrabench_models::FeatureMatrix;

/// `n` series of `c × t` (channel-major), integer-valued in -9..=9 or real-valued.
pub(super) fn series(n: usize, c: usize, t: usize, integer: bool, seed: u64) -> Vec<f32> {
    let mut rng = SplitMix64::new(seed);
    (0..n * c * t)
        .map(|_| {
            let u = rng.next_f64();
            if integer {
                (u * 19.0).floor() as f32 - 9.0
            } else {
                (u * 4.0 - 2.0) as f32
            }
        })
        .collect()
}

/// Series as nested `[n][c][t]` JSON.
pub(super) fn nested(x: &[f32], c: usize, t: usize) -> Value {
    let v: Vec<Vec<Vec<f64>>> = x
        .chunks(c * t)
        .map(|s| {
            s.chunks(t)
                .map(|ch| ch.iter().map(|&v| v as f64).collect())
                .collect()
        })
        .collect();
    json!(v)
}

/// (channels, timepoints, features requested, integer-valued) of each transform case.
const TRANSFORMS: [(usize, usize, usize, bool); 4] = [
    (3, 40, 1000, true),
    (1, 30, 500, true),
    (6, 85, 10_000, false),
    (10, 85, 2000, true),
];
const DILATIONS: [(usize, usize, usize); 6] = [
    (9, 10_000, 32),
    (85, 10_000, 32),
    (100, 1000, 32),
    (512, 10_000, 32),
    (37, 84, 32),
    (1000, 20_000, 16),
];

fn ridge_case(n: usize, p: usize, k: usize, seed: u64) -> (FeatureMatrix, Vec<u16>, FeatureMatrix) {
    let mut rng = SplitMix64::new(seed);
    let y: Vec<u16> = (0..n).map(|i| (i % k) as u16).collect();
    let mut row = |c: u16| -> Vec<f32> {
        (0..p)
            .map(|j| {
                (rng.next_f64() * 2.0 - 1.0 + if j % k == c as usize { 0.4 } else { 0.0 }) as f32
            })
            .collect()
    };
    let x: Vec<f32> = y.iter().flat_map(|&c| row(c)).collect();
    let test: Vec<f32> = (0..20).flat_map(|i| row((i % k) as u16)).collect();
    (
        FeatureMatrix::new(n, p, x).unwrap(),
        y,
        FeatureMatrix::new(20, p, test).unwrap(),
    )
}

/// Ridge problems: more features than rows (scikit-learn's "gram" mode), fewer (its
/// "cov" mode: the same LOO, another factorisation), two classes (one target column).
pub(super) fn ridge_cases() -> Vec<(FeatureMatrix, Vec<u16>, FeatureMatrix)> {
    vec![
        ridge_case(60, 300, 3, 1),
        ridge_case(90, 12, 4, 2),
        ridge_case(50, 80, 2, 3),
    ]
}

pub(super) fn rows(x: &FeatureMatrix) -> Value {
    json!(x
        .iter_rows()
        .map(|r| r.iter().map(|&v| v as f64).collect::<Vec<_>>())
        .collect::<Vec<_>>())
}

fn check_transform(case: usize, theirs: &Value, fit_x: &[f32], x: &[f32]) {
    let (c, t, _, integer) = TRANSFORMS[case];
    let biases: Vec<f32> = floats(&theirs["biases"])
        .iter()
        .map(|&b| b as f32)
        .collect();
    let mut p = Parameters::from_parts(
        t,
        c,
        usizes(&theirs["dilations"]),
        usizes(&theirs["features_per_dilation"]),
        usizes(&theirs["channels_per_combination"]),
        usizes(&theirs["channel_indices"]),
        Vec::new(),
    )
    .unwrap();
    let examples = vec![0; p.n_combinations()];
    fit_biases_from(&mut p, fit_x, &examples).unwrap();
    let bias_err = p
        .biases
        .iter()
        .zip(&biases)
        .map(|(a, b)| ((a - b).abs() / (1.0 + b.abs())) as f64)
        .fold(0.0, f64::max);
    // The interpolation between two outputs is rounded once more or less under numba's
    // fastmath (a fused multiply-add): an ulp of float32 on integer series; on real ones
    // the outputs themselves may be summed in another order.
    let tolerance = if integer { 1e-6 } else { 1e-5 };
    assert!(
        bias_err < tolerance,
        "case {case}: biases differ by {bias_err}"
    );
    p.biases = biases;
    let ours = transform(&p, x).unwrap();
    let expected: Vec<f64> = theirs["features"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(floats)
        .collect();
    assert_eq!(ours.len(), expected.len(), "case {case}: feature count");
    let differ = ours
        .iter()
        .zip(&expected)
        .filter(|(a, b)| **a as f64 != **b)
        .count();
    // One count of the shortest PPV range (all but 4d samples at each end).
    let max_d = *p.dilations.last().unwrap();
    let one_count = 1.0 / (t - 8 * max_d) as f64 + 1e-7;
    let worst = ours
        .iter()
        .zip(&expected)
        .map(|(a, b)| (*a as f64 - b).abs())
        .fold(0.0, f64::max);
    eprintln!(
        "case {case} ({c} x {t}, {} features): biases max rel. diff {bias_err:.2e}; \
         {differ} of {} features differ, by at most {worst:.4}",
        p.n_features(),
        ours.len()
    );
    if integer {
        assert_eq!(differ, 0, "case {case}: integer series must match exactly");
    } else {
        assert!(
            worst <= one_count,
            "case {case}: a feature differs by {worst}"
        );
        assert!(
            differ * 1000 <= ours.len(),
            "case {case}: {differ} features differ"
        );
    }
}

/// The kernel indices, the dilations of every `DILATIONS` case and the quantiles against
/// aeon's (`out`).
fn check_kernels_dilations_and_quantiles(out: &Value) {
    let indices: Vec<Vec<usize>> = out["indices"]
        .as_array()
        .unwrap()
        .iter()
        .map(usizes)
        .collect();
    assert_eq!(
        indices,
        INDICES.iter().map(|k| k.to_vec()).collect::<Vec<_>>()
    );
    for (&(t, n, m), theirs) in DILATIONS.iter().zip(out["dilations"].as_array().unwrap()) {
        let (d, f) = fit_dilations(t, n, m).unwrap();
        assert_eq!(d, usizes(&theirs["dilations"]), "dilations ({t}, {n}, {m})");
        assert_eq!(
            f,
            usizes(&theirs["features_per_dilation"]),
            "features ({t}, {n}, {m})"
        );
    }
    let q: Vec<f32> = floats(&out["quantiles"])
        .iter()
        .map(|&v| v as f32)
        .collect();
    assert_eq!(quantiles(9996), q);
}

/// Ridge case `i` (`x`, `y`, test rows `test`): α, leave-one-out errors, decisions and
/// predictions against scikit-learn's `RidgeClassifierCV` (`theirs`), after its
/// `StandardScaler` (`standardize`) or on `x` as it is.
pub(super) fn check_ridge(
    i: usize,
    (x, y, test): &(FeatureMatrix, Vec<u16>, FeatureMatrix),
    theirs: &Value,
    standardize: bool,
) {
    let n_classes = *y.iter().max().unwrap() as usize + 1;
    let model = if standardize {
        RidgeClassifier::fit(x, y, n_classes, &default_alphas()).unwrap()
    } else {
        let keep = Standardizer::fit(x, false).unwrap();
        RidgeClassifier::fit_with(x, y, n_classes, &default_alphas(), keep).unwrap()
    };
    let alpha = theirs["alpha"].as_f64().unwrap();
    assert!(
        (model.alpha - alpha).abs() <= 1e-12 * alpha,
        "ridge {i}: α {} vs {alpha}",
        model.alpha
    );
    for (a, b) in model.loo_mse.iter().zip(floats(&theirs["loo_mse"])) {
        assert!(
            (a - b).abs() <= 1e-8 * (1.0 + b),
            "ridge {i}: LOO MSE {a} vs {b}"
        );
    }
    let decision = model.decision(test).unwrap();
    let expected: Vec<f64> = theirs["decision"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(floats)
        .collect();
    for (a, b) in decision.iter().zip(&expected) {
        assert!(
            (a - b).abs() <= 1e-7 * (1.0 + b.abs()),
            "ridge {i}: decision {a} vs {b}"
        );
    }
    let predicted: Vec<u16> = model
        .scores(test)
        .unwrap()
        .argmax_rows()
        .iter()
        .map(|p| p.unwrap())
        .collect();
    let theirs_pred: Vec<u16> = usizes(&theirs["predicted"])
        .iter()
        .map(|&p| p as u16)
        .collect();
    assert_eq!(predicted, theirs_pred, "ridge {i}: predictions");
    eprintln!(
        "ridge {i} ({} x {}): α = {alpha} (both), {} predictions equal",
        x.rows(),
        x.cols(),
        predicted.len()
    );
}

#[test]
fn minirocket_and_ridge_match_aeon_and_scikit_learn() {
    if !python_has(&["aeon", "sklearn", "numpy"]) {
        return;
    }
    let data: Vec<(Vec<f32>, Vec<f32>)> = TRANSFORMS
        .iter()
        .enumerate()
        .map(|(i, &(c, t, _, int))| {
            (
                series(1, c, t, int, 10 + i as u64),
                series(8, c, t, int, 20 + i as u64),
            )
        })
        .collect();
    let transforms: Vec<Value> = TRANSFORMS
        .iter()
        .zip(&data)
        .map(|(&(c, t, k, _), (fit_x, x))| {
            json!({"fit_x": nested(fit_x, c, t), "x": nested(x, c, t), "n_kernels": k, "seed": 7})
        })
        .collect();
    let ridge = ridge_cases();
    let payload = json!({
        "dilations": DILATIONS.iter().map(|&(t, n, m)| json!([t, n, m])).collect::<Vec<_>>(),
        "quantiles": 9996,
        "transforms": transforms,
        "ridge": ridge.iter().map(|(x, y, test)| json!({"x": rows(x), "y": y, "test_x": rows(test)})).collect::<Vec<_>>(),
    });
    let out = run_python_json("ref_minirocket.py", &payload);

    check_kernels_dilations_and_quantiles(&out);

    for (i, ((fit_x, x), theirs)) in data
        .iter()
        .zip(out["transforms"].as_array().unwrap())
        .enumerate()
    {
        check_transform(i, theirs, fit_x, x);
    }

    for (i, (case, theirs)) in ridge
        .iter()
        .zip(out["ridge"].as_array().unwrap())
        .enumerate()
    {
        check_ridge(i, case, theirs, true);
    }
}
