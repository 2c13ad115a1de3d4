//! `terrabench demo [--out DIR]`: the README's main job on the embedded default, no
//! download needed: synthesize the default multimodal recordings, convert them into a
//! dataset, write the grouped split, write the task (`benchmarks/tasks/synth-default.toml`
//! with its paths pointed into DIR), audit it, benchmark every model of the task, submit
//! the run to a board (re-scored) and render it.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};

use terrabench_models::presets::Preset;

use crate::cli::DemoArgs;
use crate::task::{DatasetSection, TaskFile};

/// The shipped synthetic task; the demo writes it into its folder with local paths.
pub const SYNTH_TASK: &str = include_str!("../../tasks/synth-default.toml");

fn step(out: &mut dyn Write, what: &str, args: &[&str]) -> Result<()> {
    writeln!(out, "== {what}: terrabench {}", args.join(" "))?;
    let mut full = vec!["terrabench"];
    full.extend_from_slice(args);
    super::run_args(full, out).with_context(|| format!("demo step {what:?}"))
}

/// Marks `dir` as a demo folder (`demo.json`), creating it; refuses a non-empty folder
/// that is not one, since the demo replaces what it finds in its own folder.
fn claim_folder(dir: &Path, preset: &str) -> Result<()> {
    let marker = dir.join(DEMO_MARKER);
    let occupied = std::fs::read_dir(dir).is_ok_and(|mut d| d.next().is_some());
    if occupied && !marker.is_file() {
        anyhow::bail!(
            "{}: not a demo folder (no {DEMO_MARKER}) and not empty; the demo writes and \
             replaces recordings, dataset, split, task, run and board there: choose another --out",
            dir.display()
        );
    }
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let json = serde_json::json!({ "generator": "terrabench demo", "preset": preset });
    terrabench_core::output::write_json_atomic(&marker, &json)?;
    Ok(())
}

/// Marker of a folder `demo` writes.
const DEMO_MARKER: &str = "demo.json";

/// The demo's files inside its folder.
struct Paths {
    bags: String,
    ds: String,
    split: String,
    task: String,
    run: String,
    board: PathBuf,
}

impl Paths {
    fn new(dir: &Path) -> Paths {
        let p = |name: &str| dir.join(name).display().to_string();
        Paths {
            bags: p("recordings"),
            ds: p("dataset"),
            split: p("split.json"),
            task: p("task.toml"),
            run: p("run"),
            board: dir.join("board"),
        }
    }
}

/// Runs `demo`.
pub fn run(args: &DemoArgs, out: &mut dyn Write) -> Result<()> {
    let started = Instant::now();
    claim_folder(&args.out, &args.preset)?;
    let p = Paths::new(&args.out);
    let seed = ["--preset", &args.preset, "--seed", "7", "--force"];
    step(
        out,
        "synthesize",
        &[&["synth", "--out", &p.bags][..], &seed].concat(),
    )?;
    let labels = format!("{}/labels.csv", p.bags);
    step(
        out,
        "convert",
        &[
            "convert",
            &p.bags,
            "--format",
            "mcap",
            "--labels",
            &labels,
            "--out",
            &p.ds,
            "--name",
            "synth-default",
            "--force",
        ],
    )?;
    let (task, split_args) = demo_task(&args.preset)?;
    let mut split_cmd = vec!["split", &*p.ds];
    split_cmd.extend_from_slice(split_args);
    split_cmd.extend(["--seed", "21", "--out", &*p.split, "--force"]);
    step(out, "split", &split_cmd)?;
    let task_toml = toml::to_string(&task)?;
    terrabench_core::output::write_file_atomic(Path::new(&p.task), task_toml.as_bytes())?;
    step(out, "audit", &["audit", &p.task])?;
    let epochs = args.max_epochs.map(|e| e.to_string());
    let mut bench = vec!["bench", &*p.task, "--out", &*p.run, "--force"];
    if let Some(e) = &epochs {
        bench.extend(["--max-epochs", e.as_str()]);
    }
    step(out, "benchmark", &bench)?;
    let board = p.board.display().to_string();
    step(
        out,
        "board",
        &["leaderboard", "init", &board, "--task", &p.task, "--force"],
    )?;
    step(
        out,
        "leaderboard",
        &["leaderboard", "submit", &p.run, "--board", &board],
    )?;
    writeln!(
        out,
        "demo finished in {:.0} s. Board: {} (and README.md there); run: {}",
        started.elapsed().as_secs_f64(),
        p.board.join("index.html").display(),
        p.run
    )?;
    Ok(())
}

/// The shipped synthetic task pointed at the demo folder's dataset and split, and the
/// `split` arguments it needs. The `tiny` preset (3 classes, a few recordings; for tests)
/// has too few recordings for a grouped split: it is cut into 2 s partitions and windows
/// of 1 s instead, and learned fusion (whose inner folds need every class twice over) is
/// left out.
fn demo_task(preset: &str) -> Result<(TaskFile, &'static [&'static str])> {
    let mut task: TaskFile =
        toml::from_str(SYNTH_TASK).context("the embedded synth-default task")?;
    task.dataset = DatasetSection::Path {
        path: "dataset".into(),
        make: None,
    };
    task.split.path = "split.json".into();
    if preset != "tiny" {
        return Ok((task, &["--protocol", "grouped", "--folds", "4"]));
    }
    task.name = format!("{} (tiny preset)", task.name);
    task.models
        .retain(|m| m.preset.preset() != Some(Preset::FusionLearned));
    task.windows.length_s = vec![1.0];
    task.windows.stride_s = 0.5;
    Ok((
        task,
        &[
            "--protocol",
            "partition",
            "--partition-s",
            "2",
            "--folds",
            "2",
            "--validation-fraction",
            "0.2",
        ],
    ))
}
