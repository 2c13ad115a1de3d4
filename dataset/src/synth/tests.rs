//! Tests of the whole generator: determinism, rates and counts, labels, physics sanity,
//! and the simple-baseline difficulty check of `docs/synthetic.md`.

use super::*;
use terrabench_core::NoProgress;

fn tiny_runs() -> Vec<Recording> {
    presets::plan(SynthPreset::Tiny, 5)
        .iter()
        .map(|p| simulate(p, 5))
        .collect()
}

#[test]
fn same_seed_same_bytes_different_seed_different_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b, c) = (
        dir.path().join("a"),
        dir.path().join("b"),
        dir.path().join("c"),
    );
    let sa = generate(&a, SynthPreset::Tiny, 9, false, &NoProgress).unwrap();
    let sb = generate(&b, SynthPreset::Tiny, 9, false, &NoProgress).unwrap();
    generate(&c, SynthPreset::Tiny, 10, false, &NoProgress).unwrap();
    assert_eq!(sa, sb);
    for r in &sa.runs {
        let (x, y, z) = (
            std::fs::read(a.join(&r.bag)).unwrap(),
            std::fs::read(b.join(&r.bag)).unwrap(),
            std::fs::read(c.join(&r.bag)).unwrap(),
        );
        assert_eq!(
            x, y,
            "{} differs between two generations with one seed",
            r.bag
        );
        assert_ne!(x, z, "{} is the same for two seeds", r.bag);
        assert_eq!(x.len() as u64, r.bytes);
    }
    assert_eq!(
        std::fs::read(a.join(LABELS_FILE)).unwrap(),
        std::fs::read(b.join(LABELS_FILE)).unwrap()
    );
    // An existing output is refused without force, replaced with it; no temporary left.
    assert!(matches!(
        generate(&a, SynthPreset::Tiny, 9, false, &NoProgress),
        Err(Error::Core(terrabench_core::Error::OutputExists { .. }))
    ));
    generate(&a, SynthPreset::Tiny, 11, true, &NoProgress).unwrap();
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names.len(), 3, "{names:?}");
}

#[test]
fn rates_counts_and_labels() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("tiny");
    let s = generate(&out, SynthPreset::Tiny, 1, false, &NoProgress).unwrap();
    assert_eq!(s.classes, ["asphalt", "grass", "gravel"]);
    let csv = std::fs::read_to_string(out.join(LABELS_FILE)).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("bag,start_s,end_s,terrain"));
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    for r in &s.runs {
        let d = r.duration_s;
        assert_eq!(r.messages[TOPIC_IMU], (d * 100.0) as u64);
        assert_eq!(r.messages[TOPIC_WHEELS], (d * 20.0) as u64);
        assert_eq!(r.messages[TOPIC_ODOM], (d * 20.0) as u64);
        assert_eq!(r.messages[TOPIC_SPECTRUM], (d * 2.0) as u64);
        assert_eq!(r.messages[TOPIC_IMAGE], d as u64);
        for (topic, (first, last)) in &r.stamps_ns {
            assert_eq!(*first, r.start_ns, "{topic} starts at the bag start");
            let hz = (r.messages[topic] - 1) as f64 / ((last - first) as f64 * 1e-9);
            let expected = [
                (TOPIC_IMU, 100.0),
                (TOPIC_WHEELS, 20.0),
                (TOPIC_ODOM, 20.0),
                (TOPIC_SPECTRUM, 2.0),
                (TOPIC_IMAGE, 1.0),
            ]
            .iter()
            .find(|e| e.0 == topic)
            .unwrap()
            .1;
            assert!((hz - expected).abs() < 1e-6, "{topic}: {hz} Hz");
        }
        // Labels tile the run without gaps, and labels.csv holds them.
        let mine: Vec<_> = rows.iter().filter(|row| row[0] == r.bag).collect();
        assert_eq!(mine.len(), r.labels.len());
        assert_eq!(r.labels[0].start_s, 0.0);
        assert!((r.labels.last().unwrap().end_s - d).abs() < 1e-9);
        for w in r.labels.windows(2) {
            assert_eq!(w[0].end_s, w[1].start_s);
        }
        assert!(out.join(&r.bag).is_file());
    }
}

fn rms(x: &[f64]) -> f64 {
    let m = x.iter().sum::<f64>() / x.len() as f64;
    (x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / x.len() as f64).sqrt()
}

#[test]
fn rougher_ground_shakes_more_and_soft_ground_draws_more_current() {
    let runs = tiny_runs();
    let az = |r: &Recording| {
        rms(&r
            .messages
            .imu
            .iter()
            .map(|m| m.1.linear_acceleration.z)
            .collect::<Vec<_>>())
    };
    let amps = |r: &Recording| {
        let e: Vec<f64> = r
            .messages
            .wheels
            .iter()
            .map(|m| m.1.effort[0] + m.1.effort[1])
            .collect();
        e.iter().sum::<f64>() / e.len() as f64
    };
    // runs: asphalt, gravel, grass→gravel
    assert!(
        az(&runs[1]) > 2.0 * az(&runs[0]),
        "gravel {} vs asphalt {}",
        az(&runs[1]),
        az(&runs[0])
    );
    assert!(
        amps(&runs[1]) > amps(&runs[0]),
        "gravel {} vs asphalt {} A",
        amps(&runs[1]),
        amps(&runs[0])
    );
    // Gravity: mean f_z near g, orientation marked unknown.
    let fz = runs[0]
        .messages
        .imu
        .iter()
        .map(|m| m.1.linear_acceleration.z)
        .sum::<f64>()
        / runs[0].messages.imu.len() as f64;
    assert!((fz - vehicle::G).abs() < 0.2, "{fz}");
    assert!(runs[0]
        .messages
        .imu
        .iter()
        .all(|m| m.1.orientation_covariance[0] == -1.0));
    // Speeds within the driving envelope (wheel speed includes slip and turns).
    for r in &runs {
        for m in &r.messages.odom {
            assert!(
                (0.25..1.9).contains(&m.1.twist.twist.linear.x),
                "{}",
                m.1.twist.twist.linear.x
            );
        }
    }
}

#[test]
fn spectra_show_the_separating_features() {
    let runs = tiny_runs();
    let refl = |r: &Recording, nm: f32| {
        let s = &r.messages.spectra[0].1;
        let i = s.wavelengths_nm.iter().position(|&w| w >= nm).unwrap();
        (s.values[i] - s.dark[i]) / (s.light[i] - s.dark[i])
    };
    // Grass (run 2 starts on grass): red edge, NIR far above red.
    assert!(refl(&runs[2], 850.0) > 2.0 * refl(&runs[2], 670.0));
    // Asphalt: dark and flat.
    assert!(refl(&runs[0], 850.0) < 0.25 && refl(&runs[0], 850.0) < 2.0 * refl(&runs[0], 500.0));
    // Images decode as 64×64 PNG.
    let png = &runs[0].messages.images[0].1.data;
    assert_eq!(&png[1..4], b"PNG");
}

/// Features of one recording, one vector per window.
type Features = fn(&Recording) -> Vec<Vec<f64>>;

/// IMU, per 1-s window: log RMS of the vertical acceleration, of the roll and pitch
/// rates, and the log RMS of the acceleration's differences relative to it.
fn imu_features(r: &Recording) -> Vec<Vec<f64>> {
    r.messages
        .imu
        .chunks(100)
        .map(|c| {
            let f = |g: &dyn Fn(&crate::ros2::Imu) -> f64| {
                rms(&c.iter().map(|m| g(&m.1)).collect::<Vec<_>>())
            };
            let az: Vec<f64> = c.iter().map(|m| m.1.linear_acceleration.z).collect();
            let daz: Vec<f64> = az.windows(2).map(|w| w[1] - w[0]).collect();
            let raz = rms(&az).ln();
            vec![
                raz,
                f(&|m| m.angular_velocity.x).ln(),
                f(&|m| m.angular_velocity.y).ln(),
                rms(&daz).ln() - raz,
            ]
        })
        .collect()
}

/// Wheels, per 1-s window: mean motor current and the log RMS of it.
fn wheel_features(r: &Recording) -> Vec<Vec<f64>> {
    r.messages
        .wheels
        .chunks(20)
        .map(|c| {
            let e: Vec<f64> = c
                .iter()
                .map(|m| 0.5 * (m.1.effort[0] + m.1.effort[1]))
                .collect();
            vec![e.iter().sum::<f64>() / e.len() as f64, rms(&e).ln()]
        })
        .collect()
}

/// Spectra, per reading: calibrated reflectance at five wavelengths.
fn spectrum_features(r: &Recording) -> Vec<Vec<f64>> {
    r.messages
        .spectra
        .iter()
        .map(|(_, s)| {
            [450.0f32, 550.0, 680.0, 750.0, 900.0]
                .iter()
                .map(|&nm| {
                    let i = s.wavelengths_nm.iter().position(|&w| w >= nm).unwrap();
                    f64::from((s.values[i] - s.dark[i]) / (s.light[i] - s.dark[i]))
                })
                .collect()
        })
        .collect()
}

/// Images, per frame: mean red, green and blue.
fn image_features(r: &Recording) -> Vec<Vec<f64>> {
    r.messages
        .images
        .iter()
        .map(|(_, m)| {
            let img = image::load_from_memory(&m.data).unwrap().to_rgb8();
            let mut s = [0.0; 3];
            for p in img.pixels() {
                for c in 0..3 {
                    s[c] += f64::from(p[c]);
                }
            }
            s.iter()
                .map(|v| v / (img.width() * img.height()) as f64)
                .collect()
        })
        .collect()
}

/// Labelled feature vectors (class index, features).
type Labelled = Vec<(usize, Vec<f64>)>;

/// Windows of runs 1–2 of each class for training, of runs 3–4 for testing.
fn split_by_run(recs: &[Recording], classes: &[Terrain], feat: Features) -> (Labelled, Labelled) {
    let mut train = Vec::new();
    let mut test = Vec::new();
    for r in recs {
        let c = classes
            .iter()
            .position(|&t| t == r.plan.segments[0].terrain)
            .unwrap();
        let k: usize = r.plan.id.rsplit('_').next().unwrap().parse().unwrap();
        let dst = if k <= 2 { &mut train } else { &mut test };
        dst.extend(feat(r).into_iter().map(|f| (c, f)));
    }
    (train, test)
}

/// Per column of `x` (all rows of equal length `d`): `stat` of its values.
fn per_column(x: &Labelled, d: usize, stat: impl Fn(&[f64]) -> f64) -> Vec<f64> {
    (0..d)
        .map(|j| stat(&x.iter().map(|x| x.1[j]).collect::<Vec<_>>()))
        .collect()
}

/// Nearest class centroid on features standardized with the training statistics:
/// per class (correct, total) on `test` and the confusion matrix.
fn nearest_centroid(
    train: &Labelled,
    test: &Labelled,
    classes: &[Terrain],
) -> (Vec<(usize, usize)>, Vec<Vec<usize>>) {
    let d = train[0].1.len();
    let mu = per_column(train, d, |v| v.iter().sum::<f64>() / v.len() as f64);
    let sd = per_column(train, d, rms);
    let z = |x: &[f64]| -> Vec<f64> { (0..d).map(|j| (x[j] - mu[j]) / sd[j]).collect() };
    let mut cent = vec![(vec![0.0; d], 0usize); classes.len()];
    for (c, x) in train {
        for (a, b) in cent[*c].0.iter_mut().zip(z(x)) {
            *a += b;
        }
        cent[*c].1 += 1;
    }
    let cent: Vec<Vec<f64>> = cent
        .into_iter()
        .map(|(s, n)| s.into_iter().map(|v| v / n as f64).collect())
        .collect();
    if std::env::var_os("SYNTH_DEBUG").is_some() {
        for (c, m) in classes.iter().zip(&cent) {
            println!(
                "  {:9} {:?}",
                c.name(),
                m.iter()
                    .map(|v| (v * 100.0).round() / 100.0)
                    .collect::<Vec<_>>()
            );
        }
    }
    let mut per_class = vec![(0usize, 0usize); classes.len()];
    let mut confusion = vec![vec![0usize; classes.len()]; classes.len()];
    for (c, x) in test {
        let zx = z(x);
        let dist = |m: &Vec<f64>| m.iter().zip(&zx).map(|(a, b)| (a - b).powi(2)).sum::<f64>();
        let pred = (0..cent.len())
            .min_by(|&a, &b| dist(&cent[a]).total_cmp(&dist(&cent[b])))
            .unwrap();
        confusion[*c][pred] += 1;
        per_class[*c].1 += 1;
        if pred == *c {
            per_class[*c].0 += 1;
        }
    }
    (per_class, confusion)
}

/// Nearest-centroid accuracy per modality on features computed straight from the
/// generated messages; train on runs 1–2 of each class, test on runs 3–4 (whole runs
/// held out, as the `grouped` protocol does). The numbers are quoted in
/// `docs/synthetic.md`. Run: `cargo test --release -p terrabench-dataset baseline -- --ignored --nocapture`.
#[test]
#[ignore = "generates the default preset in memory; run in release"]
fn simple_baseline_accuracy_per_modality() {
    let seed = 21;
    let plans: Vec<_> = presets::plan(SynthPreset::Default, seed)
        .into_iter()
        .filter(|p| p.segments.len() == 1)
        .collect();
    let recs: Vec<Recording> = plans.par_iter().map(|p| simulate(p, seed)).collect();
    let classes = presets::classes(SynthPreset::Default);
    let modalities: [(&str, Features); 4] = [
        ("imu", imu_features),
        ("wheels", wheel_features),
        ("spectra", spectrum_features),
        ("image", image_features),
    ];
    for (name, feat) in modalities {
        let (train, test) = split_by_run(&recs, &classes, feat);
        let (per_class, confusion) = nearest_centroid(&train, &test, &classes);
        if std::env::var_os("SYNTH_DEBUG").is_some() {
            for (c, row) in classes.iter().zip(&confusion) {
                println!("  {:9} {row:?}", c.name());
            }
        }
        let acc = per_class.iter().map(|p| p.0).sum::<usize>() as f64 / test.len() as f64;
        let detail: Vec<String> = classes
            .iter()
            .zip(&per_class)
            .map(|(c, p)| format!("{}={:.2}", c.name(), p.0 as f64 / p.1 as f64))
            .collect();
        println!(
            "baseline {name}: accuracy {acc:.3} on {} test windows ({})",
            test.len(),
            detail.join(" ")
        );
        assert!(acc > 0.3 && acc < 0.97, "{name}: {acc}");
    }
}

/// Wall time of the whole default preset, written to disk (quoted in `docs/synthetic.md`).
/// Run: `cargo test --release -p terrabench-dataset default_preset_timing -- --ignored --nocapture`.
#[test]
#[ignore = "writes the default preset (~1.8 h of driving); run in release"]
fn default_preset_timing() {
    let dir = tempfile::tempdir().unwrap();
    let t = std::time::Instant::now();
    let s = generate(
        &dir.path().join("default"),
        SynthPreset::Default,
        21,
        false,
        &NoProgress,
    )
    .unwrap();
    let secs = t.elapsed().as_secs_f64();
    let bytes: u64 = s.runs.iter().map(|r| r.bytes).sum();
    let driving: f64 = s.runs.iter().map(|r| r.duration_s).sum();
    println!(
        "default preset: {} runs, {driving:.0} s of driving, {:.1} MB, generated in {secs:.1} s",
        s.runs.len(),
        bytes as f64 / 1e6
    );
    assert!(secs < 30.0, "{secs} s");
}

/// Writes the tiny preset to `$SYNTH_OUT` for inspection with other tools.
#[test]
#[ignore = "writes to $SYNTH_OUT"]
fn write_tiny_to_synth_out() {
    let Some(out) = std::env::var_os("SYNTH_OUT") else {
        return;
    };
    generate(Path::new(&out), SynthPreset::Tiny, 21, true, &NoProgress).unwrap();
}
