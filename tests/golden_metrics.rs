//! Golden test of the scorer (`terrabench_leaderboards::scoring::score`, paper 001 §IV:
//! accuracy, per-class precision / recall / specificity / F1, macro-F1, confusion matrix)
//! against scikit-learn on seeded random decisions: 5 classes, some windows declined, a
//! class never predicted, one case with a class absent from the truth. Every figure must
//! agree within 1e-12, counts exactly. `tests/python/ref_metrics.py` explains how a
//! declined window is given to scikit-learn.

use serde_json::{json, Value};
use terrabench_dataset::splits::rng::SplitRng;
use terrabench_e2e::{python_has, run_python};
use terrabench_leaderboards::scoring::{score, Metrics};

/// `n` windows of `k` classes (class `absent`, if any, never true); decisions right
/// about 60 % of the time, declined about 10 %, never the class `k - 1`.
fn case(seed: u64, n: usize, k: u16, absent: Option<u16>) -> (Vec<u16>, Vec<Option<u16>>) {
    let mut rng = SplitRng::new(seed);
    let truth: Vec<u16> = (0..n)
        .map(|_| loop {
            let t = rng.below(k as u64) as u16;
            if Some(t) != absent {
                break t;
            }
        })
        .collect();
    let pred = truth
        .iter()
        .map(|&t| match rng.below(10) {
            0 => None,
            1..=6 if t != k - 1 => Some(t),
            _ => Some(rng.below(k as u64 - 1) as u16),
        })
        .collect();
    (truth, pred)
}

fn close(what: &str, got: f64, want: &Value) {
    let want = want
        .as_f64()
        .unwrap_or_else(|| panic!("{what}: {want} is not a number"));
    assert!(
        (got - want).abs() <= 1e-12,
        "{what}: terrabench {got}, scikit-learn {want}"
    );
}

fn check(i: usize, m: &Metrics, r: &Value) {
    close(&format!("case {i} accuracy"), m.accuracy, &r["accuracy"]);
    close(&format!("case {i} macro-F1"), m.macro_f1, &r["macro_f1"]);
    for (c, cm) in m.per_class.iter().enumerate() {
        let at = |name: &str| format!("case {i} class {c} {name}");
        close(&at("precision"), cm.precision, &r["precision"][c]);
        close(&at("recall"), cm.recall, &r["recall"][c]);
        close(&at("f1"), cm.f1, &r["f1"][c]);
        close(&at("specificity"), cm.specificity, &r["specificity"][c]);
        assert_eq!(
            Some(cm.support as u64),
            r["support"][c].as_u64(),
            "{}",
            at("support")
        );
    }
    let confusion: Vec<Vec<usize>> = serde_json::from_value(r["confusion"].clone()).unwrap();
    assert_eq!(m.confusion, confusion, "case {i} confusion matrix");
}

#[test]
fn metrics_match_scikit_learn() {
    if !python_has(&["numpy", "sklearn"]) {
        return;
    }
    let k = 5u16;
    let classes: Vec<String> = (0..k).map(|c| format!("class-{c}")).collect();
    let cases = [
        case(1, 40, k, None),
        case(2, 257, k, None),
        case(3, 1000, k, None),
        case(4, 300, k, Some(2)),
        case(5, 7, k, None),
    ];
    let payload = json!({
        "cases": cases.iter().map(|(t, p)| json!({"k": k, "truth": t, "pred": p})).collect::<Vec<_>>(),
    });
    let dir = tempfile::tempdir().unwrap();
    let (inp, outp) = (dir.path().join("in.json"), dir.path().join("out.json"));
    std::fs::write(&inp, serde_json::to_vec(&payload).unwrap()).unwrap();
    run_python(
        "ref_metrics.py",
        &[inp.to_str().unwrap(), outp.to_str().unwrap()],
    );
    let reference: Value = serde_json::from_slice(&std::fs::read(&outp).unwrap()).unwrap();
    for (i, (truth, pred)) in cases.iter().enumerate() {
        let m = score(&classes, truth, pred);
        // The cases exercise what they should: declines, a never-predicted class.
        assert!(
            m.declined > 0 || truth.len() < 10,
            "case {i} has no declined window"
        );
        assert_eq!(m.per_class[k as usize - 1].precision, 0.0);
        assert_eq!(m.declined, pred.iter().filter(|p| p.is_none()).count());
        check(i, &m, &reference["cases"][i]);
    }
}
