//! `terrabench inspect`: a dataset's classes, sensors, recordings and gaps.

use std::io::Write;

use anyhow::Result;
use terrabench_dataset::inspect::{inspect, Gaps, Inspection, GAP_FACTOR};

use crate::cli::InspectArgs;

/// Runs `inspect`.
pub fn run(args: &InspectArgs, out: &mut dyn Write) -> Result<()> {
    // One recording at a time: the dataset is never held.
    let report = inspect(&args.dataset)?;
    if args.json.is_set() {
        return super::print_json(out, &report);
    }
    writeln!(
        out,
        "dataset {} {}  {}",
        report.name, report.version, report.content_hash
    )?;
    writeln!(out, "\nclasses ({}):", report.classes.len())?;
    for c in &report.classes {
        writeln!(
            out,
            "  {:<16} {:>14} {:>9.1} s",
            c.class,
            super::count(c.recordings, "recording"),
            c.duration_s
        )?;
    }
    print_sensors(out, &report)?;
    writeln!(out, "\nrecordings ({}):", report.recordings.len())?;
    for r in &report.recordings {
        let samples: Vec<String> = r.samples.iter().map(|(k, n)| format!("{k} {n}")).collect();
        let gaps: Vec<String> = r
            .gaps
            .iter()
            .filter(|(_, g)| g.count > 0)
            .map(|(k, g)| format!("{k}: {}", gaps_text(g)))
            .collect();
        writeln!(
            out,
            "  {:<20} {:<14} {:>8.2} s  {}{}",
            r.id,
            r.classes.join("+"),
            r.duration_s,
            samples.join(", "),
            if gaps.is_empty() {
                String::new()
            } else {
                format!("  [{}]", gaps.join("; "))
            }
        )?;
    }
    if !report.skipped.is_empty() {
        writeln!(out, "\nskipped at import ({}):", report.skipped.len())?;
        for s in &report.skipped {
            writeln!(out, "  {}: {}", s.path, s.reason)?;
        }
    }
    print_shared(out, &report)?;
    writeln!(
        out,
        "\n(a gap is an interval longer than {GAP_FACTOR}x the nominal period)"
    )?;
    Ok(())
}

/// The pairs of recordings that share raw samples, and what to do about them.
fn print_shared(out: &mut dyn Write, report: &Inspection) -> Result<()> {
    if report.shared_content.is_empty() {
        return Ok(());
    }
    writeln!(
        out,
        "\nrecordings that share raw samples ({}):",
        report.shared_content.len()
    )?;
    for s in &report.shared_content {
        writeln!(out, "  {s}")?;
    }
    writeln!(
        out,
        "  (split keeps each such group on one side of every fold; drop a copy with \
         `convert --exclude-recording ID`)"
    )?;
    Ok(())
}

/// The sensors block: rates, samples, gaps, channels, lists and images.
fn print_sensors(out: &mut dyn Write, report: &Inspection) -> Result<()> {
    writeln!(out, "\nsensors ({}):", report.sensors.len())?;
    for s in &report.sensors {
        let channels: Vec<String> = s
            .channels
            .iter()
            .map(|c| format!("{} [{}]", c.name, c.unit))
            .collect();
        writeln!(
            out,
            "  {:<6} {:>8.3} Hz nominal, {:>8.3} Hz measured, {:>8} samples, {}",
            s.kind.name(),
            s.nominal_rate_hz,
            s.measured_rate_hz,
            s.samples,
            gaps_text(&s.gaps)
        )?;
        if !channels.is_empty() {
            writeln!(out, "         channels: {}", channels.join(", "))?;
        }
        for l in &s.lists {
            let range = s
                .wavelength_range_nm
                .map_or(String::new(), |(a, b)| format!(", {a}–{b} nm"));
            writeln!(
                out,
                "         list {}: {} values [{}]{range}",
                l.name, l.width, l.unit
            )?;
        }
        if s.images {
            writeln!(out, "         encoded images (data, width, height, format)")?;
        }
    }
    Ok(())
}

fn gaps_text(g: &Gaps) -> String {
    if g.count == 0 {
        "no gaps".into()
    } else {
        format!(
            "{} gaps ({:.3} s missing, longest interval {:.3} s)",
            g.count, g.missing_s, g.longest_interval_s
        )
    }
}
