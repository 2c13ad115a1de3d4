//! The two batch scripts of a Slurm run: the array job (one task per shard) and the merge
//! job. Every path in them is absolute, so they run from any working directory on any node
//! that sees the same file system.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

/// Where a Slurm run keeps its files, all under `RUN_DIR.slurm/`: the run directory
/// itself is written only by the merge job (`merge` refuses a target that contains its
/// inputs, so the shards cannot live inside it).
#[derive(Debug, Clone, PartialEq)]
pub struct Layout {
    /// The run directory the merge job writes (absolute).
    pub run_dir: PathBuf,
    /// `RUN_DIR.slurm/`.
    pub root: PathBuf,
}

impl Layout {
    /// The layout of the run directory `run_dir` (made absolute against the current
    /// directory); `run_dir` may also name the `.slurm` folder itself.
    pub fn new(run_dir: &Path) -> anyhow::Result<Layout> {
        let abs = std::path::absolute(run_dir)
            .map_err(|e| anyhow::anyhow!("{}: cannot make it absolute: {e}", run_dir.display()))?;
        let name = abs
            .file_name()
            .and_then(|n| n.to_str())
            .ok_or_else(|| anyhow::anyhow!("{}: a run directory needs a name", abs.display()))?
            .to_string();
        let (run_dir, root) = match name.strip_suffix(".slurm") {
            Some(base) if !base.is_empty() => (abs.with_file_name(base), abs.clone()),
            _ => (abs.clone(), abs.with_file_name(format!("{name}.slurm"))),
        };
        Ok(Layout { run_dir, root })
    }

    /// The array job script.
    pub fn array_script(&self) -> PathBuf {
        self.root.join("array.sh")
    }

    /// The merge job script.
    pub fn merge_script(&self) -> PathBuf {
        self.root.join("merge.sh")
    }

    /// The record of what was submitted ([`super::Submission`]).
    pub fn record(&self) -> PathBuf {
        self.root.join("submission.json")
    }

    /// Run directory of shard `i` (`bench --shard i/N --out` of array task `i`).
    pub fn shard_dir(&self, i: usize) -> PathBuf {
        self.root.join("shards").join(i.to_string())
    }

    /// Exit status file array task `i` writes (`running JOB`, then `exit CODE JOB`).
    pub fn status_file(&self, i: usize) -> PathBuf {
        self.root.join("status").join(format!("shard-{i}"))
    }

    /// Slurm's output file of array task `i`.
    pub fn shard_log(&self, i: usize) -> PathBuf {
        self.root.join("logs").join(format!("shard-{i}.out"))
    }

    /// Slurm's output file of the merge job.
    pub fn merge_log(&self) -> PathBuf {
        self.root.join("logs").join("merge.out")
    }
}

/// `sbatch` resources, the same for the array tasks and the merge job.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Resources {
    /// `--partition`, `None` = the cluster's default.
    pub partition: Option<String>,
    /// `--time`.
    pub time: String,
    /// `--cpus-per-task`, also the shard's `RAYON_NUM_THREADS`.
    pub cpus_per_task: usize,
    /// `--mem`.
    pub mem: String,
    /// `--account`, `None` = the user's default.
    pub account: Option<String>,
    /// Extra options, one `#SBATCH` line each.
    pub sbatch_args: Vec<String>,
}

/// Everything the scripts are made of.
#[derive(Debug, Clone)]
pub struct Scripts<'a> {
    /// Files of the run.
    pub layout: &'a Layout,
    /// Absolute path of the `terrabench` binary the jobs run.
    pub terrabench: &'a Path,
    /// Absolute path of the task file.
    pub task: &'a Path,
    /// Task name (job names).
    pub name: &'a str,
    /// Number of shards.
    pub shards: usize,
    /// Resources of each job.
    pub resources: &'a Resources,
    /// Working directory of the jobs (`--chdir`): where `submit` ran.
    pub workdir: &'a Path,
    /// Let the merge replace an existing run directory.
    pub force: bool,
}

impl Resources {
    /// Refuses a value with a control character (a newline would end its `#SBATCH` line
    /// and start a command of the script), naming the flag.
    pub fn check(&self) -> anyhow::Result<()> {
        let values = [
            ("--partition", self.partition.as_deref()),
            ("--time", Some(self.time.as_str())),
            ("--mem", Some(self.mem.as_str())),
            ("--account", self.account.as_deref()),
        ];
        for (flag, value) in values {
            if let Some(v) = value {
                check_value(flag, v)?;
            }
        }
        for v in &self.sbatch_args {
            check_value("--sbatch-arg", v)?;
        }
        Ok(())
    }
}

/// Refuses `value` (of `what`: a flag, or a path's role) if it holds a control character
/// (C0, DEL or C1: newline, carriage return, escape, ...), which no Slurm option or path
/// of a job needs and which quoting cannot make safe in a `#SBATCH` line.
pub fn check_value(what: &str, value: &str) -> anyhow::Result<()> {
    match value.chars().find(|c| c.is_control()) {
        None => Ok(()),
        Some(c) => anyhow::bail!(
            "{what} {value:?}: holds the control character {c:?}, which a job script cannot \
             carry"
        ),
    }
}

/// `s` quoted for bash (and for a `#SBATCH` line, which sbatch splits with the same
/// quotes): unchanged when it is plain, else in single quotes. The one quoting of every
/// value and path the scripts interpolate.
pub fn quote(s: &str) -> String {
    let plain = !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_./=:,+@%".contains(c));
    if plain {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', r"'\''"))
    }
}

/// A path quoted for bash.
fn qp(p: &Path) -> String {
    quote(&p.to_string_lossy())
}

/// A job name Slurm shows in `squeue`: `terrabench-<id>` with only safe characters.
fn job_name(prefix: &str, id: &str) -> String {
    let id: String = id
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '-'
            }
        })
        .take(40)
        .collect();
    format!("{prefix}-{id}")
}

impl Scripts<'_> {
    /// The `#SBATCH` lines shared by both jobs.
    fn header(&self, name: &str, output: &Path) -> String {
        let r = self.resources;
        let mut h = String::from("#!/bin/bash\n");
        let mut line = |opt: String| {
            h.push_str("#SBATCH ");
            h.push_str(&opt);
            h.push('\n');
        };
        line(format!("--job-name={}", quote(name)));
        line(format!("--output={}", qp(output)));
        line(format!("--chdir={}", qp(self.workdir)));
        line("--nodes=1".into());
        line("--ntasks=1".into());
        line(format!("--cpus-per-task={}", r.cpus_per_task));
        line(format!("--mem={}", quote(&r.mem)));
        line(format!("--time={}", quote(&r.time)));
        if let Some(p) = &r.partition {
            line(format!("--partition={}", quote(p)));
        }
        if let Some(a) = &r.account {
            line(format!("--account={}", quote(a)));
        }
        for extra in &r.sbatch_args {
            line(quote(extra));
        }
        h
    }

    /// The array job: task `$SLURM_ARRAY_TASK_ID` runs that shard and records its exit
    /// status. `--array` is given on the `sbatch` command line, so the same script serves
    /// the first submission (`0-(N-1)`) and a resubmission of failed indices; `N` is fixed
    /// in the script, never read from `SLURM_ARRAY_TASK_COUNT`, which a resubmission of
    /// one index would make 1.
    pub fn array(&self) -> String {
        let l = self.layout;
        let log = l.root.join("logs").join("shard-%a.out");
        let mut s = self.header(&job_name("terrabench", self.name), &log);
        s.push_str(&format!(
            "# terrabench slurm: shard $SLURM_ARRAY_TASK_ID of {n} of task {task}.\n\
             # Submitted by `terrabench slurm submit` as: sbatch --array=0-{last} {me}\n\
             set -uo pipefail\n\
             I=${{SLURM_ARRAY_TASK_ID:?run this script with sbatch --array}}\n\
             N={n}\n\
             STATUS={status}/shard-$I\n\
             mkdir -p {status}\n\
             echo \"running ${{SLURM_ARRAY_JOB_ID:-local}}_$I\" > \"$STATUS\"\n\
             export RAYON_NUM_THREADS=${{SLURM_CPUS_PER_TASK:-{cpus}}}\n\
             {budget}\
             {tb} bench {task} --shard \"$I/$N\" --out {shards}/\"$I\" --resume\n\
             code=$?\n\
             echo \"exit $code ${{SLURM_ARRAY_JOB_ID:-local}}_$I\" > \"$STATUS\"\n\
             exit $code\n",
            n = self.shards,
            last = self.shards - 1,
            task = qp(self.task),
            me = qp(&l.array_script()),
            status = qp(&l.root.join("status")),
            cpus = self.resources.cpus_per_task,
            budget = memory_budget(&self.resources.mem).map_or(String::new(), |b| format!(
                "export TERRABENCH_MAX_MEMORY=${{TERRABENCH_MAX_MEMORY:-{}}}\n",
                quote(&b)
            )),
            tb = qp(self.terrabench),
            shards = qp(&l.root.join("shards")),
        ));
        s
    }

    /// The merge job: `terrabench merge` of every shard directory into the run directory.
    pub fn merge(&self) -> String {
        let l = self.layout;
        let mut s = self.header(&job_name("terrabench-merge", self.name), &l.merge_log());
        s.push_str(&format!(
            "# terrabench slurm: merges the {n} shards of task {task} into the run directory.\n\
             # Submitted with --dependency=afterok on the array job.\n\
             set -euo pipefail\n\
             export RAYON_NUM_THREADS=${{SLURM_CPUS_PER_TASK:-{cpus}}}\n\
             {tb} merge \\\n",
            n = self.shards,
            task = qp(self.task),
            cpus = self.resources.cpus_per_task,
            tb = qp(self.terrabench),
        ));
        for i in 0..self.shards {
            s.push_str(&format!("    {} \\\n", qp(&l.shard_dir(i))));
        }
        s.push_str(&format!(
            "    --out {}{}\n",
            qp(&l.run_dir),
            if self.force { " --force" } else { "" }
        ));
        s
    }
}

/// The memory budget (`TERRABENCH_MAX_MEMORY`) of an array task given Slurm's `--mem`, so
/// the task plans within what Slurm would kill it for exceeding: the same size (Slurm's
/// `K`/`M`/`G`/`T` are powers of 1024, as the budget's are; a bare number is MB in Slurm),
/// `None` for `--mem=0` (the whole node) or a value the budget cannot read.
pub fn memory_budget(mem: &str) -> Option<String> {
    let mem = mem.trim();
    let with_unit = match mem.chars().last()? {
        c if c.is_ascii_digit() => format!("{mem}M"),
        _ => mem.to_string(),
    };
    terrabench_core::budget::parse_size(&with_unit)
        .ok()
        .map(|_| with_unit)
}

/// Indices as Slurm's `--array` list: ascending runs joined, `0-2,5,7-8`.
pub fn array_list(indices: &[usize]) -> String {
    let mut sorted = indices.to_vec();
    sorted.sort_unstable();
    sorted.dedup();
    let mut parts = Vec::new();
    let mut i = 0;
    while i < sorted.len() {
        let start = sorted[i];
        let mut end = start;
        while i + 1 < sorted.len() && sorted[i + 1] == end + 1 {
            i += 1;
            end = sorted[i];
        }
        parts.push(if start == end {
            start.to_string()
        } else {
            format!("{start}-{end}")
        });
        i += 1;
    }
    parts.join(",")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn resources() -> Resources {
        Resources {
            partition: Some("short".into()),
            time: "00:30:00".into(),
            cpus_per_task: 3,
            mem: "2G".into(),
            account: None,
            sbatch_args: vec!["--qos=low".into()],
        }
    }

    #[test]
    fn layout_is_a_sibling_of_the_run_directory() {
        let l = Layout::new(Path::new("/data/runs/vulpi")).unwrap();
        assert_eq!(l.run_dir, Path::new("/data/runs/vulpi"));
        assert_eq!(l.root, Path::new("/data/runs/vulpi.slurm"));
        assert_eq!(Layout::new(Path::new("/data/runs/vulpi.slurm")).unwrap(), l);
        assert_eq!(l.shard_dir(2), Path::new("/data/runs/vulpi.slurm/shards/2"));
    }

    #[test]
    fn array_script_runs_its_shard_with_the_task_threads_and_records_its_exit() {
        let l = Layout::new(Path::new("/r/run one")).unwrap();
        let r = resources();
        let s = Scripts {
            layout: &l,
            terrabench: Path::new("/opt/tb/terrabench"),
            task: Path::new("/t/task.toml"),
            name: "vulpi/partition@1",
            shards: 3,
            resources: &r,
            workdir: Path::new("/w"),
            force: false,
        };
        let a = s.array();
        assert!(a.starts_with("#!/bin/bash\n#SBATCH --job-name=terrabench-vulpi-partition-1\n"));
        for line in [
            "#SBATCH --output='/r/run one.slurm/logs/shard-%a.out'",
            "#SBATCH --chdir=/w",
            "#SBATCH --cpus-per-task=3",
            "#SBATCH --mem=2G",
            "#SBATCH --time=00:30:00",
            "#SBATCH --partition=short",
            "#SBATCH --qos=low",
            "N=3",
            "export RAYON_NUM_THREADS=${SLURM_CPUS_PER_TASK:-3}",
            "export TERRABENCH_MAX_MEMORY=${TERRABENCH_MAX_MEMORY:-2G}",
            "/opt/tb/terrabench bench /t/task.toml --shard \"$I/$N\" --out '/r/run one.slurm/shards'/\"$I\" --resume",
            "echo \"exit $code ${SLURM_ARRAY_JOB_ID:-local}_$I\" > \"$STATUS\"",
        ] {
            assert!(a.lines().any(|l| l == line), "{line:?} missing from\n{a}");
        }
        assert!(!a.contains("--account"), "{a}");
        assert!(!a.contains("SLURM_ARRAY_TASK_COUNT"), "{a}");
        let m = s.merge();
        assert!(
            m.contains("#SBATCH --output='/r/run one.slurm/logs/merge.out'\n"),
            "{m}"
        );
        assert!(m.contains(
            "/opt/tb/terrabench merge \\\n    '/r/run one.slurm/shards/0' \\\n    '/r/run one.slurm/shards/1' \\\n    '/r/run one.slurm/shards/2' \\\n    --out '/r/run one'\n"
        ), "{m}");
        let forced = Scripts { force: true, ..s }.merge();
        assert!(forced.ends_with("--out '/r/run one' --force\n"), "{forced}");
    }

    /// Writes `text` as an executable file at `path`.
    fn executable(path: &Path, text: &str) {
        use std::os::unix::fs::PermissionsExt;
        std::fs::write(path, text).unwrap();
        std::fs::set_permissions(path, std::fs::Permissions::from_mode(0o755)).unwrap();
    }

    /// Runs `script` with bash (`bash -n` first), `env` set; returns what the fake
    /// `terrabench` it calls recorded: one argument a line.
    fn run_script(script: &Path, record: &Path, env: &[(&str, &str)]) -> Vec<String> {
        let syntax = std::process::Command::new("bash")
            .arg("-n")
            .arg(script)
            .status()
            .unwrap();
        assert!(syntax.success(), "bash -n {}", script.display());
        let status = std::process::Command::new("bash")
            .arg(script)
            .envs(env.iter().copied())
            .status()
            .unwrap();
        assert!(status.success(), "{}", script.display());
        std::fs::read_to_string(record)
            .unwrap()
            .lines()
            .map(String::from)
            .collect()
    }

    #[test]
    fn paths_with_quotes_and_spaces_reach_the_commands_intact() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("it's a \"dir\" $(touch pwned)");
        std::fs::create_dir(&dir).unwrap();
        let record = tmp.path().join("args");
        let tb = dir.join("terra bench's");
        executable(
            &tb,
            &format!(
                "#!/bin/sh\nprintf '%s\\n' \"$@\" > {}\n",
                quote(&record.to_string_lossy())
            ),
        );
        let l = Layout::new(&dir.join("run; rm -rf x")).unwrap();
        std::fs::create_dir_all(&l.root).unwrap();
        let task = dir.join("ta'sk `id`.toml");
        let r = resources();
        let s = Scripts {
            layout: &l,
            terrabench: &tb,
            task: &task,
            name: "n",
            shards: 2,
            resources: &r,
            workdir: &dir,
            force: true,
        };
        for (path, text) in [(l.array_script(), s.array()), (l.merge_script(), s.merge())] {
            std::fs::write(&path, text).unwrap();
        }
        let p = |p: &Path| p.to_string_lossy().into_owned();
        let got = run_script(&l.array_script(), &record, &[("SLURM_ARRAY_TASK_ID", "1")]);
        let want = [
            "bench",
            &p(&task),
            "--shard",
            "1/2",
            "--out",
            &p(&l.shard_dir(1)),
            "--resume",
        ];
        assert_eq!(got, want);
        assert!(l.root.join("status/shard-1").is_file());
        let got = run_script(&l.merge_script(), &record, &[]);
        let (s0, s1, out) = (p(&l.shard_dir(0)), p(&l.shard_dir(1)), p(&l.run_dir));
        assert_eq!(got, ["merge", &s0, &s1, "--out", &out, "--force"]);
        assert!(!dir.join("pwned").exists() && !tmp.path().join("pwned").exists());
    }

    #[test]
    fn values_with_control_characters_are_refused() {
        for (field, bad) in [
            ("--partition", "short\ntouch /tmp/x"),
            ("--time", "1:00\r"),
            ("--mem", "4G\u{1b}[2J"),
            ("--account", "a\u{85}b"),
            ("--sbatch-arg", "--qos=low\ntouch /tmp/x"),
        ] {
            let mut r = resources();
            match field {
                "--partition" => r.partition = Some(bad.into()),
                "--time" => r.time = bad.into(),
                "--mem" => r.mem = bad.into(),
                "--account" => r.account = Some(bad.into()),
                _ => r.sbatch_args = vec![bad.into()],
            }
            let e = r.check().unwrap_err().to_string();
            assert!(
                e.starts_with(field) && e.contains("control character"),
                "{e}"
            );
        }
        resources().check().unwrap();
    }

    #[test]
    fn an_array_task_s_memory_budget_is_its_slurm_memory() {
        assert_eq!(memory_budget("2G").as_deref(), Some("2G"));
        assert_eq!(memory_budget("1500").as_deref(), Some("1500M"));
        assert_eq!(memory_budget("512M").as_deref(), Some("512M"));
        assert_eq!(memory_budget("0"), None);
        assert_eq!(memory_budget("lots"), None);
    }

    #[test]
    fn array_lists_and_quoting() {
        assert_eq!(array_list(&[5, 0, 1, 2, 7, 8]), "0-2,5,7-8");
        assert_eq!(array_list(&[1]), "1");
        assert_eq!(quote("/a/b-c_d.toml"), "/a/b-c_d.toml");
        assert_eq!(quote("it's"), r"'it'\''s'");
        assert_eq!(quote(""), "''");
    }
}
