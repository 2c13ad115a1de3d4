//! One engine: `bench DATASET --split S --model M` is an ad-hoc task run by the task
//! runner, so it scores exactly what the same task file scores, and it audits first: a
//! split that leaks is refused by both forms instead of printing a leaked accuracy.

use std::path::Path;

use serde_json::Value;
use terrabench_e2e::path_str as s;
use terrabench_e2e::{
    flag_bench, leaking_split, results, strs, terrabench, terrabench_ok, tiny_partition,
    write_task, SVM_ONLY,
};

/// The flag form's ad-hoc task written as a task file.
fn task_file(dir: &Path, ds: &Path, split: &Path) -> std::path::PathBuf {
    write_task(dir, &s(ds), &s(split), "balancing = \"none\"\n", SVM_ONLY)
}

/// The flag form of that task, then `extra`.
fn flags(ds: &Path, split: &Path, extra: &[&str]) -> Vec<String> {
    let mut all = vec!["--stride-s", "0.5", "--balancing", "none"];
    all.extend_from_slice(extra);
    flag_bench(ds, split, "svm-paper001", &all)
}

#[test]
fn flag_form_and_task_form_give_the_same_scores() {
    let tmp = tempfile::tempdir().unwrap();
    let (ds, split) = tiny_partition(tmp.path(), "0.2");
    let task = task_file(tmp.path(), &ds, &split);
    let (flag_run, task_run) = (tmp.path().join("flag"), tmp.path().join("task"));
    let printed = terrabench_ok(&strs(&flags(
        &ds,
        &split,
        &["--out", &s(&flag_run), "--json"],
    )));
    terrabench_ok(&["bench", &s(&task), "--out", &s(&task_run)]);
    let (a, b) = (results(&flag_run), results(&task_run));
    assert_eq!(a["benchmark"]["id"], b["benchmark"]["id"], "same benchmark");
    let (ea, eb) = (&a["entries"][0], &b["entries"][0]);
    assert_eq!(ea["scores"], eb["scores"], "byte-identical scores");
    assert_eq!(ea["predictions_sha256"], eb["predictions_sha256"]);
    // The flag form's --json is that results.json, with the pooled accuracy findable.
    let json: Value = serde_json::from_str(&printed).unwrap();
    assert_eq!(json["entries"][0]["scores"], ea["scores"]);
    assert!(ea["scores"]["pooled"]["accuracy"].as_f64().unwrap() > 0.3);
    assert!(ea["scores"]["ci"]["accuracy"]["lo"].is_number());
    // Without --out the flag form prints the same figures and leaves no run behind.
    let text = terrabench_ok(&strs(&flags(&ds, &split, &[])));
    let acc = format!(
        "{:.2}%",
        100.0 * ea["scores"]["pooled"]["accuracy"].as_f64().unwrap()
    );
    assert!(text.contains(&acc), "{acc} not in\n{text}");
    assert!(text.contains("95% CI (recording)"), "{text}");
    assert!(!text.contains("results.json in"), "{text}");
}

#[test]
fn both_forms_refuse_a_leaking_split() {
    let tmp = tempfile::tempdir().unwrap();
    let (ds, split) = tiny_partition(tmp.path(), "0.2");
    let leaky = tmp.path().join("leaky.json");
    leaking_split(&split, &leaky);
    let task = task_file(tmp.path(), &ds, &leaky);
    let flag = terrabench(&strs(&flags(&ds, &leaky, &[])));
    let run = tmp.path().join("run");
    let task_form = terrabench(&["bench", &s(&task), "--out", &s(&run)]);
    for r in [&flag, &task_form] {
        assert_ne!(r.code, Some(0), "a leaking split was scored: {}", r.stdout);
        assert!(
            !r.stdout.contains('%'),
            "no accuracy may be printed: {}",
            r.stdout
        );
        let err = r.stderr.trim_end();
        assert!(
            err.contains("shares samples with training window")
                || err.contains("split file is not intact")
                || err.contains("overlap"),
            "{err}"
        );
    }
    assert!(!run.exists());
}
