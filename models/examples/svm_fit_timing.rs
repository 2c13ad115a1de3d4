//! Side-by-side SVM fit timing against scikit-learn: `benchmarks/scripts/svm_vs_sklearn.sh`
//! runs this and the Python side in one go (`docs/performance.md`, "SVM fit time against
//! scikit-learn", records the figures and the command).
//!
//! Builds a seeded, Vulpi-sized problem (5 folds; per fold about 4 classes × 540
//! training windows × 40 features, the paper-001 moment vectors of 10 channels, and 135
//! test windows per class), fits `SvmConfig::paper001_global()` (svm-paper001 with scikit-learn's global γ) on every fold, prints
//! fit/predict times, accuracy and the per-window latency (moments of a 1.7-s window +
//! classification, single row), and writes the same matrices to `OUT/folds.json` for
//! `tests/python/svm_fit_timing.py`, which fits scikit-learn's `SVC` with the same
//! settings and prints the time ratio.
//!
//! `cargo run --release -p terrabench-models --example svm_fit_timing -- OUT_DIR`

use std::time::Instant;
use terrabench_models::features::moments::moments_into;
use terrabench_models::presets::{Overrides, Preset};
use terrabench_models::rng::SplitMix64;
use terrabench_models::svm::{Svm, SvmConfig};
use terrabench_models::{Classifier, FeatureMatrix};

fn normal(rng: &mut SplitMix64) -> f64 {
    let u = rng.next_f64().max(1e-300);
    (-2.0 * u.ln()).sqrt() * (2.0 * std::f64::consts::PI * rng.next_f64()).cos()
}

/// Seeded raw windows (10 channels: 6 at 50 Hz × 85 samples, 4 at 15 Hz × 25) whose
/// class changes the channels' spread, skew and offset a little, so the moment features
/// overlap as on real terrain data.
fn window(class: usize, rng: &mut SplitMix64, buf: &mut [Vec<f32>]) {
    for (c, ch) in buf.iter_mut().enumerate() {
        let scale = 1.0 + 0.02 * ((class * 7 + c * 3) % 5) as f64;
        let off = 0.02 * ((class + c) % 4) as f64;
        let skew = 0.04 * ((class * 5 + c) % 3) as f64;
        for v in ch.iter_mut() {
            let z = normal(rng);
            *v = (off + scale * (z + skew * (z * z - 1.0)) + 0.3 * normal(rng)) as f32;
        }
    }
}

/// Classes of the problem.
const K: usize = 4;
/// Windows per class.
const PER_CLASS: usize = 675;
/// Folds (every `FOLDS`-th window is tested).
const FOLDS: usize = 5;

/// Seeded moment rows (40 features) and labels of `K × PER_CLASS` windows, with the time
/// their synthesis and moments took (s).
fn moment_rows(rng: &mut SplitMix64, buf: &mut [Vec<f32>]) -> (Vec<Vec<f32>>, Vec<u16>, f64) {
    let (mut rows, mut y) = (Vec::new(), Vec::new());
    let t_feat = Instant::now();
    for i in 0..K * PER_CLASS {
        let class = i % K;
        window(class, rng, buf);
        let refs: Vec<&[f32]> = buf.iter().map(|c| c.as_slice()).collect();
        let mut f = vec![0.0f32; 40];
        moments_into(&refs, &mut f).expect("moments");
        rows.push(f);
        y.push(class as u16);
    }
    (rows, y, t_feat.elapsed().as_secs_f64())
}

/// Training and test indices of fold `f` (every `FOLDS`-th row is tested).
fn fold_indices(n: usize, f: usize) -> (Vec<usize>, Vec<usize>) {
    let tr = (0..n).filter(|i| i % FOLDS != f).collect();
    let te = (0..n).filter(|i| i % FOLDS == f).collect();
    (tr, te)
}

/// The feature matrix of `rows[idx]`.
fn matrix(rows: &[Vec<f32>], idx: &[usize]) -> FeatureMatrix {
    FeatureMatrix::from_rows(&idx.iter().map(|&i| rows[i].clone()).collect::<Vec<_>>()).unwrap()
}

/// Share of `te` whose prediction is its label.
fn accuracy(te: &[usize], pred: &[Option<u16>], y: &[u16]) -> f64 {
    te.iter()
        .zip(pred)
        .filter(|(&i, p)| **p == Some(y[i]))
        .count() as f64
        / te.len() as f64
}

/// What the folds gave: the matrices for Python, fit times, accuracies, fold 0's model.
struct Folds {
    json: Vec<serde_json::Value>,
    fit_s: Vec<f64>,
    accuracy: Vec<f64>,
    model0: Svm,
}

/// Fits and scores every fold, printing one line each.
fn fit_folds(rows: &[Vec<f32>], y: &[u16]) -> Folds {
    let n = rows.len();
    let (mut json, mut fit_times, mut accs, mut model0) =
        (Vec::new(), Vec::new(), Vec::new(), None);
    for f in 0..FOLDS {
        let (tr, te) = fold_indices(n, f);
        let (xtr, xte) = (matrix(rows, &tr), matrix(rows, &te));
        let ytr: Vec<u16> = tr.iter().map(|&i| y[i]).collect();
        // The scikit-learn-equivalent form (global standardization and gamma = 1/(d Var)),
        // so both sides fit exactly the same problem.
        let mut svm = Svm::new(SvmConfig::paper001_global());
        let t0 = Instant::now();
        let rep = svm.fit(&xtr, &ytr, K, None).expect("fit");
        let fit_s = t0.elapsed().as_secs_f64();
        let t1 = Instant::now();
        let pred = svm.predict(&xte).expect("predict");
        let pred_s = t1.elapsed().as_secs_f64();
        let acc = accuracy(&te, &pred, y);
        println!(
            "fold {f}: train {} test {} | fit {:.1} ms ({} SMO iterations, {} SV) | predict {:.1} ms | accuracy {:.2} %",
            tr.len(),
            te.len(),
            fit_s * 1e3,
            rep.iterations,
            svm.n_support(),
            pred_s * 1e3,
            acc * 100.0
        );
        fit_times.push(fit_s);
        accs.push(acc);
        let as64 = |idx: &[usize]| {
            idx.iter()
                .map(|&i| rows[i].iter().map(|&v| v as f64).collect::<Vec<_>>())
                .collect::<Vec<_>>()
        };
        json.push(serde_json::json!({
            "train_x": as64(&tr), "train_y": ytr, "test_x": as64(&te),
            "test_y": te.iter().map(|&i| y[i]).collect::<Vec<_>>(),
        }));
        if f == 0 {
            model0 = Some(svm);
        }
    }
    Folds {
        json,
        fit_s: fit_times,
        accuracy: accs,
        model0: model0.expect("fold 0"),
    }
}

/// Per-window latency: moments of one raw window + classification of one row.
fn print_latency(svm: &Svm, rng: &mut SplitMix64, buf: &mut [Vec<f32>]) {
    let mut lat = Vec::with_capacity(2000);
    let mut feat = vec![0.0f32; 40];
    for i in 0..2000 {
        window(i % K, rng, buf);
        let t = Instant::now();
        let refs: Vec<&[f32]> = buf.iter().map(|c| c.as_slice()).collect();
        moments_into(&refs, &mut feat).expect("moments");
        let x = FeatureMatrix::new(1, 40, feat.clone()).expect("row");
        let p = svm.predict(&x).expect("predict");
        lat.push(t.elapsed().as_secs_f64() * 1e3);
        std::hint::black_box(p);
    }
    lat.sort_by(f64::total_cmp);
    println!(
        "latency per window (features + classification, 1 row): p50 {:.4} ms, p90 {:.4} ms, p99 {:.4} ms; model {} bytes",
        lat[lat.len() / 2],
        lat[lat.len() * 9 / 10],
        lat[lat.len() * 99 / 100],
        svm.size_bytes()
    );
}

/// The PNN on the same fold-0 features, for scale (not compared to Python).
fn print_pnn_fold0(rows: &[Vec<f32>], y: &[u16]) {
    let (tr, te) = fold_indices(rows.len(), 0);
    let (xtr, xte) = (matrix(rows, &tr), matrix(rows, &te));
    let ytr: Vec<u16> = tr.iter().map(|&i| y[i]).collect();
    // Groups of 34 consecutive windows of one class stand in for 5-s partitions.
    let groups: Vec<u32> = tr
        .iter()
        .map(|&i| (i / (K * 34)) as u32 * K as u32 + (i % K) as u32)
        .collect();
    let name = "pnn-paper003";
    let mut m = Preset::PnnPaper003
        .build(&[], &Overrides::default())
        .expect("preset");
    let t0 = Instant::now();
    m.fit_grouped(&xtr, &ytr, &groups, K, None).expect("fit");
    let fit_s = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    let pred = m.predict(&xte).expect("predict");
    let pred_s = t1.elapsed().as_secs_f64();
    let acc = accuracy(&te, &pred, y);
    let declined = pred.iter().filter(|p| p.is_none()).count();
    println!(
        "{name} (fold 0, 40 moment features): fit {:.1} ms, predict {} rows {:.1} ms, accuracy {:.2} % ({declined} declined)",
        fit_s * 1e3,
        te.len(),
        pred_s * 1e3,
        acc * 100.0
    );
}

fn main() {
    let out_dir = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "target/svm_fit_timing".into());
    std::fs::create_dir_all(&out_dir).expect("create output folder");
    let mut rng = SplitMix64::new(21);
    let mut buf: Vec<Vec<f32>> = (0..10)
        .map(|c| vec![0.0; if c < 6 { 85 } else { 25 }])
        .collect();
    let (rows, y, feat_s) = moment_rows(&mut rng, &mut buf);
    let t_all = Instant::now();
    let folds = fit_folds(&rows, &y);
    let total = t_all.elapsed().as_secs_f64();
    println!(
        "rust svm-paper001: window synthesis + moments {:.1} ms for {} windows; 5-fold fit+predict {:.3} s; fit sum {:.3} s; mean accuracy {:.2} %",
        feat_s * 1e3,
        rows.len(),
        total,
        folds.fit_s.iter().sum::<f64>(),
        100.0 * folds.accuracy.iter().sum::<f64>() / folds.accuracy.len() as f64
    );
    print_latency(&folds.model0, &mut rng, &mut buf);
    print_pnn_fold0(&rows, &y);

    let path = std::path::Path::new(&out_dir).join("folds.json");
    let doc = serde_json::json!({"folds": folds.json, "rust_fit_s": folds.fit_s, "rust_accuracy": folds.accuracy, "rust_total_s": total});
    std::fs::write(&path, serde_json::to_vec(&doc).unwrap()).expect("write folds.json");
    println!(
        "wrote {}; now run: python3 tests/python/svm_fit_timing.py {}",
        path.display(),
        path.display()
    );
}
