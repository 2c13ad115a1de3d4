//! Golden test of the SVM against scikit-learn `SVC` (LIBSVM) on identical feature
//! matrices exported from Rust: a seeded, overlapping 4-class problem, 5 folds, three
//! kernel settings (paper 001's inhomogeneous polynomial of order 4 with C = 100, an RBF,
//! a linear one), one-vs-one. Accuracy must agree within 0.5 point on every fold.

use super::usizes;
use serde_json::{json, Value};
use terrabench_e2e::{python_has, run_python};
use terrabench_models::rng::SplitMix64;
use terrabench_models::svm::{GammaSpec, KernelKind, Multiclass, Svm, SvmConfig};
use terrabench_models::{Classifier, FeatureMatrix};

fn normal(rng: &mut SplitMix64) -> f64 {
    let u = rng.next_f64().max(1e-300);
    (-2.0 * u.ln()).sqrt() * (2.0 * std::f64::consts::PI * rng.next_f64()).cos()
}

/// `k` overlapping classes in `d` dimensions with a quadratic twist (so kernels matter).
fn dataset(k: usize, d: usize, per: usize, seed: u64) -> (Vec<Vec<f32>>, Vec<u16>) {
    let mut rng = SplitMix64::new(seed);
    let centres: Vec<Vec<f64>> = (0..k)
        .map(|_| (0..d).map(|_| 0.9 * normal(&mut rng)).collect())
        .collect();
    let mut rows = Vec::new();
    let mut y = Vec::new();
    for i in 0..k * per {
        let c = i % k;
        let mut r: Vec<f64> = centres[c].iter().map(|m| m + normal(&mut rng)).collect();
        r[0] += 0.4 * r[1] * r[1] * if c.is_multiple_of(2) { 1.0 } else { -1.0 };
        rows.push(r.iter().map(|&v| v as f32).collect());
        y.push(c as u16);
    }
    (rows, y)
}

/// One compared SVM: (kernel, C, gamma, degree, coef0, scikit-learn's kernel name).
type Model = (KernelKind, f64, f64, u32, f64, &'static str);

/// scikit-learn's predictions, `pred[model][fold]`, of every model on every fold.
fn sklearn(
    rows: &[Vec<f32>],
    y: &[u16],
    folds: &[(Vec<usize>, Vec<usize>)],
    models: &[Model],
) -> Value {
    let take = |idx: &[usize]| {
        idx.iter()
            .map(|&i| rows[i].iter().map(|&v| v as f64).collect::<Vec<_>>())
            .collect::<Vec<_>>()
    };
    let payload = json!({
        "folds": folds.iter().map(|(tr, te)| json!({
            "train_x": take(tr), "train_y": tr.iter().map(|&i| y[i]).collect::<Vec<_>>(), "test_x": take(te),
        })).collect::<Vec<_>>(),
        "models": models.iter().map(|m| json!({"kernel": m.5, "C": m.1, "gamma": m.2, "degree": m.3, "coef0": m.4})).collect::<Vec<_>>(),
    });
    let dir = tempfile::tempdir().unwrap();
    let (inp, outp) = (dir.path().join("in.json"), dir.path().join("out.json"));
    std::fs::write(&inp, serde_json::to_vec(&payload).unwrap()).unwrap();
    run_python(
        "ref_svm.py",
        &[inp.to_str().unwrap(), outp.to_str().unwrap()],
    );
    serde_json::from_slice(&std::fs::read(&outp).unwrap()).unwrap()
}

/// Fits `model` on fold `(tr, te)` and checks its test accuracy is within 0.5 points of
/// scikit-learn's predictions `theirs`.
fn check_fold(
    rows: &[Vec<f32>],
    y: &[u16],
    k: usize,
    (tr, te): &(Vec<usize>, Vec<usize>),
    model: &Model,
    theirs: &Value,
    fi: usize,
) {
    let &(kernel, c, g, _, coef0, name) = model;
    let mat = |idx: &[usize]| {
        FeatureMatrix::from_rows(&idx.iter().map(|&i| rows[i].clone()).collect::<Vec<_>>()).unwrap()
    };
    let cfg = SvmConfig {
        kernel,
        c,
        gamma: GammaSpec::Value(g),
        coef0,
        multiclass: Multiclass::OneVsOne,
        standardize: false,
        ..SvmConfig::default()
    };
    let mut svm = Svm::new(cfg);
    let ty: Vec<u16> = tr.iter().map(|&i| y[i]).collect();
    svm.fit(&mat(tr), &ty, k, None).unwrap();
    let ours = svm.predict(&mat(te)).unwrap();
    let theirs: Vec<u16> = usizes(theirs).into_iter().map(|v| v as u16).collect();
    let acc = |p: &dyn Fn(usize) -> Option<u16>| {
        te.iter()
            .enumerate()
            .filter(|(j, &i)| p(*j) == Some(y[i]))
            .count() as f64
            / te.len() as f64
    };
    let (a_ours, a_sk) = (acc(&|j| ours[j]), acc(&|j| Some(theirs[j])));
    let agree = ours
        .iter()
        .zip(&theirs)
        .filter(|(a, b)| **a == Some(**b))
        .count();
    eprintln!(
        "{name} fold {fi}: rust {:.2} % sklearn {:.2} % ({agree}/{} identical predictions)",
        100.0 * a_ours,
        100.0 * a_sk,
        te.len()
    );
    assert!(
        (a_ours - a_sk).abs() * 100.0 <= 0.5,
        "{name} fold {fi}: rust {a_ours} vs sklearn {a_sk}"
    );
}

#[test]
fn svm_accuracy_matches_sklearn_svc_on_every_fold() {
    if !python_has(&["numpy", "sklearn"]) {
        return;
    }
    let (k, d) = (4, 10);
    let (rows, y) = dataset(k, d, 150, 7);
    let n = rows.len();
    let folds: Vec<(Vec<usize>, Vec<usize>)> = (0..5)
        .map(|f| {
            (
                (0..n).filter(|i| i % 5 != f).collect(),
                (0..n).filter(|i| i % 5 == f).collect(),
            )
        })
        .collect();
    let gamma = 1.0 / d as f64;
    let models: [Model; 3] = [
        (
            KernelKind::Polynomial { degree: 4 },
            100.0,
            gamma,
            4,
            1.0,
            "poly",
        ),
        (KernelKind::Rbf, 10.0, 0.2, 3, 0.0, "rbf"),
        (KernelKind::Linear, 1.0, gamma, 3, 0.0, "linear"),
    ];
    let r = sklearn(&rows, &y, &folds, &models);
    for (mi, model) in models.iter().enumerate() {
        for (fi, fold) in folds.iter().enumerate() {
            check_fold(&rows, &y, k, fold, model, &r["pred"][mi][fi], fi);
        }
    }
}
