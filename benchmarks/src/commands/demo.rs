//! `terrabench demo [--out DIR]`: the README's main job on the embedded default, no
//! download needed: synthesize the default multimodal recordings, convert them into a
//! dataset, write the grouped split, write the task (`benchmarks/tasks/synth-default.toml`
//! with its paths pointed into DIR), audit it, benchmark every model of the task, submit
//! the run to a board (re-scored) and render it.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};

use crate::cli::DemoArgs;
use crate::task::TaskFile;

/// The shipped synthetic task; the demo writes it into its folder with local paths.
pub const SYNTH_TASK: &str = include_str!("../../tasks/synth-default.toml");

fn step(out: &mut dyn Write, what: &str, args: &[&str]) -> Result<()> {
    writeln!(out, "== {what}: terrabench {}", args.join(" "))?;
    let mut full = vec!["terrabench"];
    full.extend_from_slice(args);
    crate::run_args(full, out).with_context(|| format!("demo step {what:?}"))
}

/// Runs `demo`.
pub fn run(args: &DemoArgs, out: &mut dyn Write) -> Result<()> {
    let started = Instant::now();
    let dir = &args.out;
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let p = |name: &str| -> PathBuf { dir.join(name) };
    let s = |path: &Path| path.display().to_string();
    let (bags, ds, split, task_path, run_dir, board) = (
        p("recordings"),
        p("dataset"),
        p("split.json"),
        p("task.toml"),
        p("run"),
        p("board"),
    );
    step(
        out,
        "synthesize",
        &[
            "synth",
            "--out",
            &s(&bags),
            "--preset",
            &args.preset,
            "--seed",
            "7",
            "--force",
        ],
    )?;
    let labels = bags.join("labels.csv");
    let (ds_s, split_s) = (s(&ds), s(&split));
    step(
        out,
        "convert",
        &[
            "convert",
            &s(&bags),
            "--format",
            "mcap",
            "--labels",
            &s(&labels),
            "--out",
            &s(&ds),
            "--name",
            "synth-default",
            "--force",
        ],
    )?;
    let mut task: TaskFile =
        toml::from_str(SYNTH_TASK).context("the embedded synth-default task")?;
    task.dataset.path = "dataset".into();
    task.split.path = "split.json".into();
    // The `tiny` preset (3 classes, a few recordings; for tests) has too few recordings
    // for a grouped split: it is cut into 2 s partitions and windows of 1 s instead, and
    // learned fusion (whose inner folds need every class twice over) is left out.
    let split_args: &[&str] = if args.preset == "tiny" {
        task.name = format!("{} (tiny preset)", task.name);
        task.models.retain(|m| m.preset != "fusion-learned");
        task.windows.length_s = vec![1.0];
        task.windows.stride_s = 0.5;
        &[
            "--protocol",
            "partition",
            "--partition-s",
            "2",
            "--folds",
            "2",
            "--validation-fraction",
            "0.2",
        ]
    } else {
        &["--protocol", "grouped", "--folds", "4"]
    };
    let mut split_cmd = vec!["split", &*ds_s];
    split_cmd.extend_from_slice(split_args);
    split_cmd.extend(["--seed", "21", "--out", &*split_s, "--force"]);
    step(out, "split", &split_cmd)?;
    std::fs::write(&task_path, toml::to_string(&task)?)
        .with_context(|| format!("writing {}", task_path.display()))?;
    step(out, "audit", &["audit", &s(&task_path)])?;
    let epochs = args.max_epochs.map(|e| e.to_string());
    let mut bench = vec!["bench", task_path.to_str().expect("utf-8 path"), "--out"];
    let run_s = s(&run_dir);
    bench.extend([run_s.as_str(), "--force"]);
    if let Some(e) = &epochs {
        bench.extend(["--max-epochs", e.as_str()]);
    }
    step(out, "benchmark", &bench)?;
    if board.exists() {
        std::fs::remove_dir_all(&board)
            .with_context(|| format!("replacing {}", board.display()))?;
    }
    step(
        out,
        "leaderboard",
        &["leaderboard", "submit", &run_s, "--board", &s(&board)],
    )?;
    writeln!(
        out,
        "demo finished in {:.0} s. Board: {} (and README.md there); run: {}",
        started.elapsed().as_secs_f64(),
        board.join("index.html").display(),
        run_dir.display()
    )?;
    Ok(())
}
