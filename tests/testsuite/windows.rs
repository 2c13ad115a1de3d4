//! Window extraction: windows stay inside their segments, hold exactly the samples of
//! their time span, and paper 001's per-class strides balance the classes (Vulpi data).

use std::collections::{BTreeMap, BTreeSet};

use proptest::prelude::*;
use terrabench_dataset::splits::{make_split, Protocol, Segment, SplitParams};
use terrabench_dataset::windows::{windows_in, Balancing, WindowPlan, WindowSet, WindowSpec};
use terrabench_dataset::{Dataset, SensorKind};
use terrabench_e2e::{fetch_vulpi, toy_dataset};

/// Independent check of one window set against its segments and the raw tables.
fn check_windows(ds: &Dataset, set: &WindowSet, segments: &[Segment]) {
    for (i, w) in set.windows.iter().enumerate() {
        let seg = &segments[w.segment as usize];
        assert!(
            seg.start_ns <= w.start_ns && w.end_ns <= seg.end_ns,
            "window {i} leaves its segment"
        );
        assert_eq!(ds.manifest.classes[w.class as usize], seg.class);
        for (s, &kind) in set.sensors.iter().enumerate() {
            let samples = set.samples(i, s);
            let table = ds.table(kind).unwrap();
            let rows = table.rows_of(&seg.recording).unwrap();
            let expected: Vec<i64> = table.t_ns[rows]
                .iter()
                .copied()
                .filter(|&t| t >= w.start_ns && t < w.end_ns)
                .collect();
            assert_eq!(samples.t_ns(), &expected[..], "window {i} sensor {kind}");
            assert_eq!(samples.channel(0).len(), expected.len());
        }
    }
}

#[test]
fn vulpi_windows_are_balanced_per_class_and_exact() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("vulpi");
    let Some(_) = fetch_vulpi(&out) else { return };
    let ds = Dataset::open(&out).unwrap();
    let params = SplitParams {
        protocol: Protocol::Partition { partition_s: 5.0 },
        folds: 5,
        seed: 21,
        validation_fraction: 0.1,
    };
    let split = make_split(&ds.manifest, &params, &[]).unwrap();
    let every: Vec<Segment> = split.folds.iter().flat_map(|f| f.test.clone()).collect();
    let plan = WindowPlan::new(
        &ds,
        &WindowSpec::from_seconds(1.7, 0.1, Balancing::PerClass),
        &every,
    )
    .unwrap();
    // DIRT_ROAD has the fewest partitions (16) and keeps the base stride.
    assert_eq!(plan.class_stride_ns[1], 100_000_000);
    let set = plan
        .extract(&ds, &every, &[SensorKind::Imu, SensorKind::Wheel])
        .unwrap();
    check_windows(&ds, &set, &every);
    let mut per_class: BTreeMap<u16, usize> = BTreeMap::new();
    for w in &set.windows {
        *per_class.entry(w.class).or_default() += 1;
    }
    let (lo, hi) = (
        *per_class.values().min().unwrap(),
        *per_class.values().max().unwrap(),
    );
    assert_eq!(
        per_class[&1],
        16 * 34,
        "DIRT_ROAD: 16 partitions x 34 windows"
    );
    assert!(
        (hi - lo) as f64 / lo as f64 <= 0.15,
        "classes unbalanced: {per_class:?}"
    );
    for i in 0..set.len() {
        assert_eq!(set.samples(i, 0).len(), 85, "1.7 s at 50 Hz");
        assert!(
            (25..=26).contains(&set.samples(i, 1).len()),
            "1.7 s at 15 Hz"
        );
    }

    // Without balancing every class uses the base stride: 34 windows per partition.
    let flat = WindowPlan::new(
        &ds,
        &WindowSpec::from_seconds(1.7, 0.1, Balancing::None),
        &every,
    )
    .unwrap();
    assert_eq!(
        flat.extract(&ds, &every, &[SensorKind::Imu]).unwrap().len(),
        156 * 34
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// Windows of disjoint segments never share a raw sample, and every window holds
    /// exactly the samples of its span.
    #[test]
    fn windows_stay_inside_segments_and_never_share_samples_across_sides(
        // At least two 2-s partitions per run, so every class present fills 2 folds.
        runs in prop::collection::vec((0usize..2, 4.0f64..30.0), 1..8),
        length in 0.2f64..3.0,
        stride in 0.05f64..1.0,
        balanced in any::<bool>(),
    ) {
        let ds = toy_dataset(2, &runs, 50.0, 15.0);
        let params = SplitParams { protocol: Protocol::Partition { partition_s: 2.0 }, folds: 2, seed: 7, validation_fraction: 0.2 };
        let split = make_split(&ds.manifest, &params, &[]).unwrap();
        let balancing = if balanced { Balancing::PerClass } else { Balancing::None };
        let every: Vec<Segment> = split.folds.iter().flat_map(|f| f.test.clone()).collect();
        let plan = WindowPlan::new(&ds, &WindowSpec::from_seconds(length, stride, balancing), &every).unwrap();
        let sensors = [SensorKind::Imu, SensorKind::Wheel];
        for fold in &split.folds {
            let mut rows_by_side = Vec::new();
            for side in [&fold.train, &fold.validation, &fold.test] {
                let set = plan.extract(&ds, side, &sensors).unwrap();
                check_windows(&ds, &set, side);
                if balancing == Balancing::None {
                    let expected: i64 = side.iter().map(|s| windows_in(s.len_ns(), plan.length_ns, plan.class_stride_ns[0])).sum();
                    prop_assert!(set.len() as i64 <= expected);
                }
                let mut rows = BTreeSet::new();
                for i in 0..set.len() {
                    for s in 0..sensors.len() {
                        rows.extend(set.samples(i, s).rows().map(|r| (s, r)));
                    }
                }
                rows_by_side.push(rows);
            }
            prop_assert!(rows_by_side[0].is_disjoint(&rows_by_side[2]));
            prop_assert!(rows_by_side[1].is_disjoint(&rows_by_side[2]));
            prop_assert!(rows_by_side[0].is_disjoint(&rows_by_side[1]));
        }
    }
}
