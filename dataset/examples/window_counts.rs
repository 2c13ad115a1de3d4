//! Windows per class and fold for a dataset and split file: a quick look at what paper
//! 001's per-class strides do.
//!
//! usage: cargo run --release -p terrabench-dataset --example window_counts -- DATASET SPLIT.json [MW_S] [ST_S]

use terrabench_dataset::splits::{Segment, SplitFile};
use terrabench_dataset::windows::{Balancing, WindowPlan, WindowSpec};
use terrabench_dataset::{Dataset, SensorKind};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    if args.len() < 3 {
        return Err("usage: window_counts DATASET SPLIT.json [MW_S] [ST_S]".into());
    }
    let ds = Dataset::open(args[1].as_ref())?;
    let split = SplitFile::read(args[2].as_ref())?;
    split.check_dataset(&ds.manifest, args[2].as_ref())?;
    let mw: f64 = args.get(3).map_or(Ok(1.7), |s| s.parse())?;
    let st: f64 = args.get(4).map_or(Ok(0.1), |s| s.parse())?;
    let every: Vec<Segment> = split.folds.iter().flat_map(|f| f.test.clone()).collect();
    let plan = WindowPlan::new(
        &ds,
        &WindowSpec::from_seconds(mw, st, Balancing::PerClass),
        &every,
    )?;
    let classes = &ds.manifest.classes;
    println!(
        "strides (s): {:?}",
        plan.class_stride_ns
            .iter()
            .map(|&s| s as f64 / 1e9)
            .collect::<Vec<_>>()
    );
    println!("fold side        {}", classes.join(" "));
    for fold in &split.folds {
        for (side, segs) in [
            ("train", &fold.train),
            ("validation", &fold.validation),
            ("test", &fold.test),
        ] {
            let set = plan.extract(&ds, segs, &[SensorKind::Imu, SensorKind::Wheel])?;
            let mut counts = vec![0usize; classes.len()];
            for w in &set.windows {
                counts[w.class as usize] += 1;
            }
            println!("{:>4} {side:<11} {counts:?}", fold.index);
        }
    }
    Ok(())
}
