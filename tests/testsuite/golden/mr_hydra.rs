//! Golden tests of MultiRocket-Hydra (`terrabench_models::{hydra, multirocket, mr_hydra}`)
//! against aeon 1.6's `MultiRocketHydraClassifier` parts.
//!
//! - Hydra: aeon's `HydraTransformer` needs torch, which CI does not install (several GB
//!   with its CUDA wheels); `tests/fixtures/hydra.json` holds aeon's drawn kernels and
//!   channels, its features and its `_SparseScaler`'s output on three small problems
//!   (univariate, 3 and 10 channels), made by `tests/python/make_hydra_fixtures.py`. The
//!   same kernels and channels must give the same features here, and the scaler fitted
//!   on aeon's features the same scaled rows.
//! - MultiRocket (numba, no torch): run live as MiniRocket's golden test does
//!   (`tests/python/ref_multirocket.py`): aeon fitted on one series, its two parameter
//!   sets handed in, the Rust bias fits and the four pooling operators compared.
//! - The ridge on features as they are (aeon's classifier scales the blocks itself):
//!   scikit-learn's `RidgeClassifierCV` without a `StandardScaler`, same α, leave-one-out
//!   errors, decisions and predictions.

use super::minirocket::{check_ridge, nested, ridge_cases, rows, series};
use super::{floats, usizes};
use serde_json::{json, Value};
use terrabench_e2e::{python_has, repo_root, run_python_json};
use terrabench_models::hydra::{self, SparseScaler};
use terrabench_models::minirocket::kernels::Parameters;
use terrabench_models::minirocket::transform::fit_biases_from;
use terrabench_models::multirocket::{self, difference};
use terrabench_models::FeatureMatrix;

/// (channels, timepoints, n_kernels, integer-valued) of each MultiRocket case.
const TRANSFORMS: [(usize, usize, usize, bool); 3] = [
    (3, 40, 1000, true),
    (1, 30, 500, true),
    (10, 85, 6250, false),
];

/// Rows of a JSON matrix, flattened.
fn flat(v: &Value) -> Vec<f64> {
    v.as_array().unwrap().iter().flat_map(floats).collect()
}

/// aeon's parameter set `theirs` for series of `c × t` with biases fitted here on `fit_x`
/// (compared with aeon's to `tolerance`), then aeon's biases put in.
fn parameters(theirs: &Value, c: usize, t: usize, fit_x: &[f32], tolerance: f32) -> Parameters {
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
    let biases: Vec<f32> = floats(&theirs["biases"])
        .iter()
        .map(|&b| b as f32)
        .collect();
    let err = p
        .biases
        .iter()
        .zip(&biases)
        .map(|(a, b)| (a - b).abs() / (1.0 + b.abs()))
        .fold(0.0, f32::max);
    assert!(err < tolerance, "{c} x {t}: biases differ by {err}");
    p.biases = biases;
    p
}

fn check_multirocket(case: usize, theirs: &Value, fit_x: &[f32], x: &[f32]) {
    let (c, t, _, integer) = TRANSFORMS[case];
    let tolerance = if integer { 1e-6 } else { 1e-5 };
    let base = parameters(&theirs["base"], c, t, fit_x, tolerance);
    let d = difference(fit_x, c, t);
    let diff = parameters(&theirs["diff"], c, t - 1, &d, tolerance);
    let p = multirocket::Parameters::from_aeon(base, diff).unwrap();
    let ours = p.transform(x).unwrap();
    let expected = flat(&theirs["features"]);
    assert_eq!(ours.len(), expected.len(), "case {case}: feature count");
    let differ = ours
        .iter()
        .zip(&expected)
        .filter(|(a, b)| (**a as f64 - **b).abs() > 1e-6 * (1.0 + b.abs()))
        .count();
    eprintln!(
        "MultiRocket case {case} ({c} x {t}): {differ} of {} features differ",
        ours.len()
    );
    if integer {
        assert_eq!(differ, 0, "case {case}: integer series must match");
    } else {
        // A count may move where an output lies within rounding of a bias (aeon's
        // fastmath re-associates the float32 sums): all four operators of that bias move.
        assert!(differ * 500 <= ours.len(), "case {case}: {differ} differ");
    }
}

#[test]
fn multirocket_and_unscaled_ridge_match_aeon_and_scikit_learn() {
    if !python_has(&["aeon", "sklearn", "numpy"]) {
        return;
    }
    let data: Vec<(Vec<f32>, Vec<f32>)> = TRANSFORMS
        .iter()
        .enumerate()
        .map(|(i, &(c, t, _, int))| {
            (
                series(1, c, t, int, 30 + i as u64),
                series(6, c, t, int, 40 + i as u64),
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
        "transforms": transforms,
        "ridge": ridge.iter().map(|(x, y, test)| json!({
            "x": rows(x), "y": y, "test_x": rows(test), "standardize": false
        })).collect::<Vec<_>>(),
    });
    let out = run_python_json("ref_multirocket.py", &payload);
    for (i, ((fit_x, x), theirs)) in data
        .iter()
        .zip(out["transforms"].as_array().unwrap())
        .enumerate()
    {
        check_multirocket(i, theirs, fit_x, x);
    }
    for (i, (case, theirs)) in ridge
        .iter()
        .zip(out["ridge"].as_array().unwrap())
        .enumerate()
    {
        check_ridge(i, case, theirs, false);
    }
}

/// One fixture case: the Hydra transform of aeon's kernels and channels, and the sparse
/// scaler on aeon's features, against aeon's.
fn check_hydra(i: usize, case: &Value) {
    let n = |k: &str| case[k].as_u64().unwrap() as usize;
    let (c, t) = (n("n_channels"), n("n_timepoints"));
    let weights = floats(&case["weights"]).iter().map(|&v| v as f32).collect();
    let p = hydra::Parameters::from_parts(
        t,
        c,
        n("n_kernels"),
        n("n_groups"),
        weights,
        n("channels_per_group"),
        usizes(&case["channels"]),
    )
    .unwrap();
    assert_eq!(
        p.dilations,
        usizes(&case["dilations"]),
        "case {i}: dilations"
    );
    let x: Vec<f32> = flat(&case["x"]).iter().map(|&v| v as f32).collect();
    let ours = p.transform(&x).unwrap();
    let theirs = flat(&case["features"]);
    assert_eq!(ours.len(), theirs.len(), "case {i}: feature count");
    // torch's conv1d sums the nine products in another order: soft counts agree to
    // float32 rounding; a competition whose two best outputs tie to rounding would move
    // one time point's count between kernels.
    let close = |a: f32, b: f64| (a as f64 - b).abs() <= 1e-4 * (1.0 + b.abs());
    let differ = ours
        .iter()
        .zip(&theirs)
        .filter(|(a, b)| !close(**a, **b))
        .count();
    eprintln!(
        "Hydra case {i} ({c} x {t}): {differ} of {} features differ",
        ours.len()
    );
    assert!(
        differ * 1000 <= ours.len(),
        "case {i}: {differ} features differ"
    );
    let rows = case["features"].as_array().unwrap().len();
    let f32s = theirs.iter().map(|&v| v as f32).collect();
    let features = FeatureMatrix::new(rows, p.n_features(), f32s).unwrap();
    let scaler = SparseScaler::fit(&features).unwrap();
    let mut scaled = vec![0.0f32; p.n_features()];
    let expected = case["scaled"].as_array().unwrap();
    // A column constant over the rows has σ = 0 and ε = 1e-8; torch's float32 mean of
    // it may be off by an ulp, which aeon's scaler turns into the same ±24 in every row
    // (0 here). The ridge centres such a column away, so only the others are compared.
    let constant: Vec<bool> = (0..p.n_features())
        .map(|j| features.iter_rows().all(|r| r[j] == features.get(0, j)))
        .collect();
    for (r, want) in features.iter_rows().zip(expected) {
        scaler.transform_row(r, &mut scaled);
        for ((a, b), &skip) in scaled.iter().zip(floats(want)).zip(&constant) {
            assert!(skip || close(*a, b), "case {i}: scaled {a} vs {b}");
        }
    }
}

#[test]
fn hydra_and_its_scaler_match_aeon_fixtures() {
    let path = repo_root().join("tests/fixtures/hydra.json");
    let text = std::fs::read_to_string(&path).unwrap();
    let fixtures: Value = serde_json::from_str(&text).unwrap();
    for (i, case) in fixtures["cases"].as_array().unwrap().iter().enumerate() {
        check_hydra(i, case);
    }
}
