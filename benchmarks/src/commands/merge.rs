//! `terrabench merge RUN_DIR... --out DIR`: joins the shards of one run.

use std::io::Write;

use anyhow::Result;

use crate::cli::MergeArgs;

/// Runs `merge`.
pub fn run(args: &MergeArgs, out: &mut dyn Write) -> Result<()> {
    let results = crate::runner::merge::merge(&args.runs, &args.out, args.force.is_set())?;
    super::bench::print_results(out, &results, Some(&args.out))
}
