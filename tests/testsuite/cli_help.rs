//! The CLI's help is the first thing a new user reads: every subcommand must be listed
//! and explain itself.

use std::process::Command;

fn help(args: &[&str]) -> String {
    let out = Command::new(terrabench_e2e::terrabench_bin())
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

#[test]
fn top_level_help_lists_every_subcommand_with_an_example() {
    let text = help(&["--help"]);
    for cmd in ["convert", "inspect", "split"] {
        assert!(text.contains(cmd), "--help does not mention {cmd}:\n{text}");
    }
    assert!(
        text.contains("terrabench fetch vulpi --out out/vulpi"),
        "{text}"
    );
}

#[test]
fn subcommand_help_documents_required_flags() {
    let convert = help(&["convert", "--help"]);
    for flag in [
        "--format",
        "--out",
        "--force",
        "--skip-incomplete",
        "csv-runs",
    ] {
        assert!(convert.contains(flag), "convert --help lacks {flag}");
    }
    let split = help(&["split", "--help"]);
    for flag in [
        "--protocol",
        "--partition-s",
        "--folds",
        "--seed",
        "--validation-fraction",
        "grouped",
    ] {
        assert!(split.contains(flag), "split --help lacks {flag}");
    }
    let slurm = help(&["slurm", "submit", "--help"]);
    for flag in [
        "--shards",
        "--partition",
        "--time",
        "--cpus-per-task",
        "--mem",
        "--account",
        "--sbatch-arg",
        "--dry-run",
        "RAYON_NUM_THREADS",
    ] {
        assert!(slurm.contains(flag), "slurm submit --help lacks {flag}");
    }
    let slurm = help(&["slurm", "--help"]);
    for action in ["submit", "status", "resubmit"] {
        assert!(slurm.contains(action), "slurm --help lacks {action}");
    }
}

/// The README's preset table as `Preset::ALL` renders it.
fn preset_table() -> String {
    use terrabench_models::presets::Preset;
    let mut t = String::from("| preset | fitted on | features | what it is |\n|---|---|---|---|\n");
    for p in Preset::ALL {
        t.push_str(&format!(
            "| `{}` | {} | {} | {} |\n",
            p.name(),
            p.training().summary(),
            p.features(),
            p.description()
        ));
    }
    t
}

#[test]
fn bench_help_and_the_readme_list_exactly_the_presets() {
    use terrabench_models::presets::Preset;
    let text = help(&["bench", "--help"]);
    // clap wraps long descriptions: compare with white space folded.
    let fold = |t: &str| t.split_whitespace().collect::<Vec<_>>().join(" ");
    let folded = fold(&text);
    for p in Preset::ALL {
        let entry = fold(&format!("{}: {}", p.name(), p.description()));
        assert!(
            folded.contains(&entry),
            "bench --help lacks {entry:?}:\n{text}"
        );
    }
    // The `--model` list holds exactly the presets, in order.
    let section = &text[text
        .find("--model <PRESET>")
        .expect("--model is documented")..];
    let end = section[1..]
        .find("\n      -")
        .map_or(section.len(), |e| e + 1);
    let listed: Vec<&str> = section[..end]
        .lines()
        .filter_map(|l| l.trim().strip_prefix("- "))
        .filter_map(|l| l.split_once(':').map(|(n, _)| n.trim()))
        .collect();
    assert_eq!(
        listed,
        Preset::ALL.map(Preset::name),
        "a preset that does not exist is listed, or one is missing"
    );
    let readme =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../README.md")).unwrap();
    let table = preset_table();
    assert!(
        readme.contains(&format!(
            "<!-- presets: generated from Preset::ALL -->\n{table}<!-- presets: end -->"
        )),
        "README.md's preset table is not Preset::ALL; paste this between the markers:\n{table}"
    );
}

#[test]
fn top_level_help_shows_one_example_per_line() {
    let text = help(&["--help"]);
    let examples: Vec<&str> = text
        .lines()
        .filter(|l| l.trim_start().starts_with("terrabench "))
        .collect();
    assert!(examples.len() >= 4, "{text}");
    for l in examples {
        assert_eq!(
            l.matches("terrabench ").count(),
            1,
            "two commands on one line: {l}"
        );
    }
}

#[test]
fn shared_flags_say_what_they_replace_and_print_in_each_subcommand() {
    let fold = |t: &str| t.split_whitespace().collect::<Vec<_>>().join(" ");
    for (cmd, says) in [
        (&["convert"][..], "--force Replace an existing dataset"),
        (&["split"], "--force Replace an existing split file"),
        (
            &["synth"],
            "--force Replace an existing folder of synthetic recordings",
        ),
        (
            &["bench"],
            "--force Replace an existing RUN_DIR and --save-models DIR",
        ),
        (&["merge"], "--force Replace an existing RUN_DIR"),
        (&["score"], "--force Replace an existing RUN_DIR"),
        (&["export"], "--force Replace an existing export folder"),
        (
            &["leaderboard", "init"],
            "--force Replace an existing board",
        ),
        (
            &["slurm", "submit"],
            "--force Replace an earlier submission's scripts",
        ),
        (&["bench"], "--json Print results.json"),
        (
            &["split"],
            "--json Print a JSON summary (including partitions_per_class)",
        ),
        (&["audit"], "--json Print the report as JSON"),
        (&["slurm", "status"], "--json Print a JSON report"),
        (
            &["leaderboard", "verify"],
            "--task <TASK> Task file the truth is derived from",
        ),
    ] {
        let text = help(&[cmd, &["--help"]].concat());
        assert!(
            fold(&text).contains(says),
            "{cmd:?} --help lacks {says:?}:\n{text}"
        );
    }
}

#[test]
fn bench_flag_rules_are_one_line_usage_errors_with_the_forms_as_a_tip() {
    for (args, expect) in [
        (
            &["bench", "t.toml", "--resume"][..],
            "the following required arguments were not provided: --out <RUN_DIR>",
        ),
        (
            &["bench", "t.toml", "--out", "o", "--resume", "--force"],
            "the argument '--resume' cannot be used with '--force'",
        ),
        (
            &[
                "bench",
                "ds",
                "--split",
                "s",
                "--model",
                "fmm-paper000",
                "--orderings",
                "3",
                "--out",
                "o",
            ],
            "the argument '--orderings <N>' cannot be used with '--out <RUN_DIR>'",
        ),
    ] {
        let r = terrabench_e2e::terrabench(args);
        let err = r.stderr.trim_end();
        assert_eq!(r.code, Some(2), "{args:?}: {err}");
        assert_eq!(err.lines().count(), 1, "not one line: {err}");
        assert!(
            err.starts_with("error: ") && err.contains(expect),
            "{args:?}: {err}"
        );
        assert!(
            err.contains("; tip: bench has two forms"),
            "{args:?}: {err}"
        );
    }
    // What depends on the first argument's value is refused by the command, as clearly.
    let r = terrabench_e2e::terrabench(&["bench", "t.toml", "--out", "o", "--window-s", "2"]);
    assert_eq!(r.code, Some(1));
    assert!(
        r.stderr.contains("t.toml is a task file") && r.stderr.contains("drop --window-s"),
        "{}",
        r.stderr
    );
}
