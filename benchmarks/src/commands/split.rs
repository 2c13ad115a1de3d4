//! `terrabench split`: writes a fixed split file for a dataset.

use std::collections::BTreeMap;
use std::io::Write;

use anyhow::Result;
use serde::Serialize;
use terrabench_core::output::{Output, OutputKind};
use terrabench_dataset::splits::{make_split, Protocol, SplitFile, SplitParams, Underpopulated};
use terrabench_dataset::{duplicates, Dataset};

use crate::cli::{ProtocolArg, SplitArgs};

/// Per-fold sizes in the summary.
#[derive(Debug, Serialize)]
struct FoldSummary {
    index: usize,
    train: usize,
    validation: usize,
    test: usize,
    test_per_class: BTreeMap<String, usize>,
}

/// What `split --json` prints.
#[derive(Debug, Serialize)]
struct Summary<'a> {
    out: String,
    protocol: &'a str,
    folds: usize,
    seed: u64,
    split_hash: &'a str,
    dataset_content_hash: &'a str,
    #[serde(skip_serializing_if = "Option::is_none")]
    partitions_per_class: Option<&'a BTreeMap<String, usize>>,
    segments_per_class: &'a BTreeMap<String, usize>,
    recordings_per_class: &'a BTreeMap<String, usize>,
    underpopulated_classes: &'a [Underpopulated],
    fold_sizes: Vec<FoldSummary>,
}

/// Runs `split`.
pub fn run(args: &SplitArgs, out: &mut dyn Write) -> Result<()> {
    let output = Output::begin(
        &args.out,
        OutputKind::Split,
        &[&args.dataset],
        args.force.is_set(),
    )?;
    // Never a split of a dataset that fails its checks: `Dataset::verify` checks every
    // shard's checksum and index, then each recording's stamps one recording at a time.
    let manifest = Dataset::verify(&args.dataset)?;
    let protocol = match args.protocol {
        ProtocolArg::Partition => Protocol::Partition {
            partition_s: args.partition_s,
        },
        ProtocolArg::Grouped => Protocol::Grouped,
    };
    let params = SplitParams {
        protocol,
        folds: args.folds,
        seed: args.seed,
        validation_fraction: args.validation_fraction,
    };
    // The audit's duplicate detector, one recording at a time: recordings that share raw
    // samples are kept on one side of every fold.
    let scan = duplicates::scan_stored(&args.dataset, &manifest)?;
    let split = make_split(&manifest, &params, &scan.pairs)?;
    warn_underpopulated(&split);
    warn_shared(&split);
    split.write(output.stage())?;
    output.publish()?;
    let summary = summarize(args, &split);
    if args.json.is_set() {
        return super::print_json(out, &summary);
    }
    print_text(out, &summary)
}

fn warn_shared(split: &SplitFile) {
    for g in &split.shared_content {
        eprintln!(
            "warning: recordings {} share {} raw samples: kept on one side of every fold \
             (listed in the split file as shared_content); if one is a copy, drop it with \
             `terrabench convert --exclude-recording ID` and split again",
            g.recordings.join(", "),
            g.shared_samples
        );
    }
}

fn warn_underpopulated(split: &SplitFile) {
    for u in &split.underpopulated_classes {
        let unit = if split.params.protocol == Protocol::Grouped {
            "recording"
        } else {
            "partition"
        };
        let note = if u.groups == 1 {
            "; the fold that tests it has none of it in training"
        } else {
            ""
        };
        eprintln!(
            "warning: class {} has only {} for {} folds: {} never test it{note}",
            u.class,
            super::count(u.groups, unit),
            u.folds,
            super::count(u.folds - u.groups, "fold"),
        );
    }
}

fn summarize<'a>(args: &SplitArgs, split: &'a SplitFile) -> Summary<'a> {
    let fold_sizes = split
        .folds
        .iter()
        .map(|f| {
            let mut test_per_class = BTreeMap::new();
            for s in &f.test {
                *test_per_class.entry(s.class.clone()).or_default() += 1;
            }
            FoldSummary {
                index: f.index,
                train: f.train.len(),
                validation: f.validation.len(),
                test: f.test.len(),
                test_per_class,
            }
        })
        .collect();
    Summary {
        out: args.out.display().to_string(),
        protocol: split.params.protocol.name(),
        folds: split.params.folds,
        seed: split.params.seed,
        split_hash: &split.split_hash,
        dataset_content_hash: &split.dataset.content_hash,
        partitions_per_class: matches!(split.params.protocol, Protocol::Partition { .. })
            .then_some(&split.segments_per_class),
        segments_per_class: &split.segments_per_class,
        recordings_per_class: &split.recordings_per_class,
        underpopulated_classes: &split.underpopulated_classes,
        fold_sizes,
    }
}

fn print_text(out: &mut dyn Write, summary: &Summary) -> Result<()> {
    let unit = if summary.partitions_per_class.is_some() {
        "partitions"
    } else {
        "segments"
    };
    writeln!(
        out,
        "{} split, {} folds, seed {} -> {}",
        summary.protocol, summary.folds, summary.seed, summary.out
    )?;
    writeln!(out, "  {unit} per class:")?;
    for (class, n) in summary.segments_per_class {
        writeln!(
            out,
            "    {class:<16} {n:>4}  ({})",
            super::count(summary.recordings_per_class[class], "recording")
        )?;
    }
    writeln!(out, "  fold  train  validation  test   ({unit})")?;
    for f in &summary.fold_sizes {
        writeln!(
            out,
            "  {:>4}  {:>5}  {:>10}  {:>4}",
            f.index, f.train, f.validation, f.test
        )?;
    }
    writeln!(out, "  split hash {}", summary.split_hash)?;
    Ok(())
}
