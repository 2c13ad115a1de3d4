//! `terrabench slurm submit TASK --out RUN_DIR --shards N`: writes the array and merge
//! scripts into `RUN_DIR.slurm/` and submits them.

use std::io::Write;
use std::path::Path;

use anyhow::{bail, Context, Result};

use super::script::{array_list, Layout, Resources, Scripts};
use super::{now, sbatch, Submission, Submitted, SUBMISSION_SCHEMA};
use crate::cli::SlurmSubmitArgs;
use crate::task::Task;

/// Runs `slurm submit`.
pub fn run(args: &SlurmSubmitArgs, out: &mut dyn Write) -> Result<()> {
    let layout = Layout::new(&args.out)?;
    let task =
        Task::open(&args.task).with_context(|| format!("opening task {}", args.task.display()))?;
    let task_path = task.path.clone().expect("an opened task file has a path");
    let units = task.file.entries().len() * task.split.folds.len();
    refuse_bad_request(args, &layout, &task, units)?;
    let terrabench = std::env::current_exe()
        .and_then(std::fs::canonicalize)
        .context("finding the terrabench binary the jobs should run")?;
    let resources = resources(args);
    write_scripts(args, &layout, &task, &terrabench, &resources)?;
    let mut record = Submission {
        schema: SUBMISSION_SCHEMA.into(),
        task_path,
        benchmark_id: task.benchmark.id.clone(),
        run_dir: layout.run_dir.clone(),
        shards: args.shards,
        units,
        terrabench,
        resources,
        jobs: Vec::new(),
    };
    record.write(&layout)?;
    print_plan(out, args, &layout, &task, units)?;
    if args.dry_run {
        writeln!(
            out,
            "dry run: nothing submitted; submit with `terrabench slurm resubmit {}`",
            layout.run_dir.display()
        )?;
        return Ok(());
    }
    let indices: Vec<usize> = (0..args.shards).collect();
    let job = submit_jobs(&layout, &indices, &[])?;
    record.jobs.push(job.clone());
    record.write(&layout)?;
    print_submitted(out, &layout, &job)
}

/// The `sbatch` resources the flags ask for.
fn resources(args: &SlurmSubmitArgs) -> Resources {
    Resources {
        partition: args.partition.clone(),
        time: args.time.clone(),
        cpus_per_task: args.cpus_per_task,
        mem: args.mem.clone(),
        account: args.account.clone(),
        sbatch_args: args.sbatch_args.clone(),
    }
}

/// Refuses, before anything is written, a submission that could not run: no shard or
/// more shards than units (or than [`super::MAX_SHARDS`]), no core, a value or path the
/// job scripts cannot carry (a control character; white space in a path), an output that
/// the shards or the merge would refuse, or an earlier submission without `--force`.
fn refuse_bad_request(
    args: &SlurmSubmitArgs,
    layout: &Layout,
    task: &Task,
    units: usize,
) -> Result<()> {
    let task_path = task
        .path
        .as_deref()
        .expect("an opened task file has a path");
    if args.shards == 0 {
        bail!("--shards 0: a run needs at least one shard");
    }
    if args.shards > units {
        bail!(
            "--shards {}: task {} has only {units} units (entries × folds), so some shards \
             would be empty; use at most {units}",
            args.shards,
            task_path.display()
        );
    }
    if args.cpus_per_task == 0 {
        bail!("--cpus-per-task 0: each array task needs at least one core");
    }
    let workdir = std::env::current_dir().context("reading the current directory")?;
    let terrabench = std::env::current_exe().context("finding the terrabench binary")?;
    for (what, p) in [
        ("--out", &layout.run_dir),
        ("the working directory", &workdir),
        ("the task file", &task_path.to_path_buf()),
        ("the terrabench binary", &terrabench),
    ] {
        super::script::check_value(what, &p.to_string_lossy())?;
    }
    resources(args).check()?;
    if args.shards > super::MAX_SHARDS {
        bail!(
            "--shards {}: at most {} shards (array tasks) per submission",
            args.shards,
            super::MAX_SHARDS
        );
    }
    for p in [&layout.run_dir, &layout.root, task_path, &workdir] {
        if p.to_string_lossy().chars().any(char::is_whitespace) {
            bail!(
                "{}: a path with white space cannot be given to `#SBATCH --output` or \
                 `--chdir`; choose another folder",
                p.display()
            );
        }
    }
    if args
        .out
        .file_name()
        .and_then(|n| n.to_str())
        .is_some_and(|n| n.ends_with(".slurm"))
    {
        bail!(
            "--out {}: name the run directory, not its .slurm folder",
            args.out.display()
        );
    }
    // What the shards and the merge would refuse at run time, refused now.
    for p in [&layout.run_dir, &layout.root] {
        terrabench_core::output::refuse_inputs(p, &task.inputs())
            .with_context(|| format!("--out {}", args.out.display()))?;
    }
    refuse_earlier(args, layout)
}

/// Refuses an existing run directory or an earlier submission without `--force`, and
/// with it an earlier submission whose jobs are still queued.
fn refuse_earlier(args: &SlurmSubmitArgs, layout: &Layout) -> Result<()> {
    let force = args.force.is_set();
    if layout.run_dir.exists() && !force {
        bail!(
            "{}: the run directory exists; the merge job would refuse to replace it \
             (--force lets it replace an earlier terrabench run)",
            layout.run_dir.display()
        );
    }
    if layout.record().exists() && !force {
        bail!(
            "{}: this run was already submitted; follow it with `terrabench slurm status {}`, \
             resubmit failed shards with `terrabench slurm resubmit {}`, or start over with \
             --force",
            layout.record().display(),
            layout.run_dir.display(),
            layout.run_dir.display()
        );
    }
    if layout.record().exists() {
        refuse_queued(layout)?;
    }
    Ok(())
}

/// Prepares `RUN_DIR.slurm/` and writes the array and merge scripts into it.
fn write_scripts(
    args: &SlurmSubmitArgs,
    layout: &Layout,
    task: &Task,
    terrabench: &Path,
    resources: &Resources,
) -> Result<()> {
    let workdir = std::env::current_dir().context("reading the current directory")?;
    let scripts = Scripts {
        layout,
        terrabench,
        task: task
            .path
            .as_deref()
            .expect("an opened task file has a path"),
        name: &task.file.name,
        shards: args.shards,
        resources,
        workdir: &workdir,
        force: args.force.is_set(),
    };
    prepare_folder(layout, args.force.is_set())?;
    write_script(&layout.array_script(), &scripts.array())?;
    write_script(&layout.merge_script(), &scripts.merge())
}

/// The units per shard and the scripts written.
fn print_plan(
    out: &mut dyn Write,
    args: &SlurmSubmitArgs,
    layout: &Layout,
    task: &Task,
    units: usize,
) -> Result<()> {
    let per = |i: usize| units / args.shards + usize::from(i < units % args.shards);
    writeln!(
        out,
        "task {} ({}): {units} units in {} shards ({}–{} units each), {} each",
        task.file.name,
        task.benchmark.id,
        args.shards,
        per(args.shards - 1),
        per(0),
        crate::commands::count(args.cpus_per_task, "core")
    )?;
    writeln!(out, "scripts: {}", layout.array_script().display())?;
    writeln!(out, "         {}", layout.merge_script().display())?;
    Ok(())
}

/// Refuses to start over while jobs of the earlier submission are pending or running:
/// they would write into the folders `--force` clears.
fn refuse_queued(layout: &Layout) -> Result<()> {
    let Ok(old) = Submission::read(layout) else {
        return Ok(());
    };
    let ids: Vec<String> = old
        .jobs
        .iter()
        .flat_map(|j| j.array_job.iter().cloned().chain([j.merge_job.clone()]))
        .collect();
    let queued: Vec<String> = super::queue::states(&ids)
        .into_iter()
        .filter(|(_, s)| s.is_pending() || s.is_running())
        .map(|(id, _)| id)
        .collect();
    if !queued.is_empty() {
        bail!(
            "{}: jobs {} of the earlier submission are still queued; cancel them \
             (scancel) before submitting again with --force",
            layout.record().display(),
            queued.join(", ")
        );
    }
    Ok(())
}

/// Creates `RUN_DIR.slurm/` with its `shards/`, `status/` and `logs/` folders; with
/// `force`, what an earlier submission left there is removed first.
fn prepare_folder(layout: &Layout, force: bool) -> Result<()> {
    if force {
        for sub in ["shards", "status", "logs"] {
            let p = layout.root.join(sub);
            if p.exists() {
                std::fs::remove_dir_all(&p).with_context(|| {
                    format!("removing {} of the earlier submission", p.display())
                })?;
            }
        }
    }
    for sub in ["shards", "status", "logs"] {
        let p = layout.root.join(sub);
        std::fs::create_dir_all(&p).with_context(|| format!("creating {}", p.display()))?;
    }
    Ok(())
}

/// Writes an executable script.
fn write_script(path: &Path, text: &str) -> Result<()> {
    std::fs::write(path, text).with_context(|| format!("writing {}", path.display()))?;
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(path, std::fs::Permissions::from_mode(0o755))
            .with_context(|| format!("making {} executable", path.display()))?;
    }
    Ok(())
}

/// `sbatch` of the array job over `indices` (none: only the merge) and of the merge job
/// depending on it and on `also_after` (array tasks of earlier submissions still queued).
pub(crate) fn submit_jobs(
    layout: &Layout,
    indices: &[usize],
    also_after: &[String],
) -> Result<Submitted> {
    let array_job = if indices.is_empty() {
        None
    } else {
        let arg = format!("--array={}", array_list(indices));
        Some(sbatch(&[arg], &layout.array_script())?)
    };
    let after: Vec<String> = array_job
        .iter()
        .cloned()
        .chain(also_after.iter().cloned())
        .collect();
    let dep: Vec<String> = if after.is_empty() {
        Vec::new()
    } else {
        vec![format!("--dependency=afterok:{}", after.join(":"))]
    };
    let merge_job = sbatch(&dep, &layout.merge_script()).with_context(|| match &array_job {
        Some(a) => format!("the array job {a} is submitted, but its merge job is not"),
        None => "submitting the merge job".into(),
    })?;
    Ok(Submitted {
        array_job,
        indices: indices.to_vec(),
        merge_job,
        submitted_at: now(),
    })
}

/// The job ids and how to follow them.
pub(crate) fn print_submitted(out: &mut dyn Write, layout: &Layout, job: &Submitted) -> Result<()> {
    match &job.array_job {
        Some(a) => writeln!(
            out,
            "submitted array job {a} (shards {}), merge job {} (after the array succeeds)",
            array_list(&job.indices),
            job.merge_job
        )?,
        None => writeln!(out, "submitted merge job {}", job.merge_job)?,
    }
    let ids: Vec<&str> = job
        .array_job
        .iter()
        .map(String::as_str)
        .chain([job.merge_job.as_str()])
        .collect();
    writeln!(
        out,
        "follow: terrabench slurm status {}",
        layout.run_dir.display()
    )?;
    writeln!(out, "        squeue -j {}", ids.join(","))?;
    writeln!(
        out,
        "        sacct -j {} --format=JobID,State,Elapsed   (where accounting is set up)",
        ids.join(",")
    )?;
    writeln!(out, "logs:   {}", layout.root.join("logs").display())?;
    writeln!(
        out,
        "run:    {} (written by the merge job)",
        layout.run_dir.display()
    )?;
    Ok(())
}
