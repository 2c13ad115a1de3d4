//! Golden tests of the mixture models on fixed parameters: Gaussian-mixture per-sample
//! log-likelihoods against scikit-learn `GaussianMixture.score_samples`, Gaussian-HMM
//! sequence log-likelihood against hmmlearn `GaussianHMM.score` (1e-6 relative).

use serde_json::{json, Value};
use terrabench_e2e::{python_has, run_python};
use terrabench_models::mixture::{GaussianHmm, Gmm};
use terrabench_models::rng::SplitMix64;

fn normal(rng: &mut SplitMix64) -> f64 {
    let u = rng.next_f64().max(1e-300);
    (-2.0 * u.ln()).sqrt() * (2.0 * std::f64::consts::PI * rng.next_f64()).cos()
}

#[test]
fn log_likelihoods_match_sklearn_and_hmmlearn() {
    if !python_has(&["numpy", "sklearn", "hmmlearn"]) {
        return;
    }
    let (k, d, n) = (3usize, 3usize, 240usize);
    let mut rng = SplitMix64::new(42);
    let means: Vec<Vec<f64>> = (0..k)
        .map(|_| (0..d).map(|_| 3.0 * normal(&mut rng)).collect())
        .collect();
    // SPD covariances A Aᵀ + 0.2 I with correlated entries.
    let covs: Vec<Vec<f64>> = (0..k)
        .map(|_| {
            let a: Vec<f64> = (0..d * d).map(|_| normal(&mut rng)).collect();
            let mut c = vec![0.0; d * d];
            for i in 0..d {
                for j in 0..d {
                    c[i * d + j] = (0..d).map(|t| a[i * d + t] * a[j * d + t]).sum::<f64>()
                        + if i == j { 0.2 } else { 0.0 };
                }
            }
            c
        })
        .collect();
    let weights = vec![0.2, 0.5, 0.3];
    let start = vec![0.5, 0.3, 0.2];
    let trans = vec![0.8, 0.15, 0.05, 0.1, 0.7, 0.2, 0.25, 0.05, 0.7];
    let x: Vec<f64> = (0..n)
        .flat_map(|i| {
            let m = &means[(i / 30) % k];
            m.iter()
                .map(|v| v + 1.5 * normal(&mut rng))
                .collect::<Vec<_>>()
        })
        .collect();
    let lengths = vec![100usize, 90, 50];

    let gmm = Gmm::from_params(weights.clone(), means.clone(), covs.clone()).unwrap();
    let hmm = GaussianHmm::from_params(start.clone(), trans.clone(), means.clone(), covs.clone())
        .unwrap();
    let ours_gmm = gmm.score_samples(&x).unwrap();
    let ours_hmm = hmm.score(&x, &lengths).unwrap();

    let dir = tempfile::tempdir().unwrap();
    let (inp, outp) = (dir.path().join("in.json"), dir.path().join("out.json"));
    let to_mat = |v: &[f64], c: usize| v.chunks(c).map(|r| r.to_vec()).collect::<Vec<_>>();
    let payload = json!({
        "x": to_mat(&x, d), "lengths": lengths, "weights": weights, "means": means,
        "covs": covs.iter().map(|c| to_mat(c, d)).collect::<Vec<_>>(),
        "start": start, "trans": to_mat(&trans, k),
    });
    std::fs::write(&inp, serde_json::to_vec(&payload).unwrap()).unwrap();
    run_python(
        "ref_mixture.py",
        &[inp.to_str().unwrap(), outp.to_str().unwrap()],
    );
    let r: Value = serde_json::from_slice(&std::fs::read(&outp).unwrap()).unwrap();
    let want: Vec<f64> = r["gmm_score_samples"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert_eq!(want.len(), n);
    for (i, (a, b)) in ours_gmm.iter().zip(&want).enumerate() {
        assert!(
            (a - b).abs() <= 1e-6 * b.abs().max(1.0),
            "GMM row {i}: rust {a} vs sklearn {b}"
        );
    }
    let want_hmm = r["hmm_score"].as_f64().unwrap();
    assert!(
        (ours_hmm - want_hmm).abs() <= 1e-6 * want_hmm.abs(),
        "HMM: rust {ours_hmm} vs hmmlearn {want_hmm}"
    );
}
