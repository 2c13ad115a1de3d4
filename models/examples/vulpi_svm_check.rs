//! Sanity check of the `svm-paper001` preset on the real Vulpi CSV runs, with a minimal,
//! self-contained version of paper 001's partition protocol (the benchmark CLI owns the
//! real one, built on the dataset crate's split files):
//! runs cut into 5-s partitions on the IMU clock (tail dropped), stratified 5-fold over
//! partitions (seeded shuffle per class, round-robin), moving windows of MW = 1.7 s, per-
//! class window counts balanced to the class with the fewest partitions (33 windows per
//! partition at stride 0.1 s), 40 moments at native rates, SVM fit on each fold.
//!
//! `cargo run --release -p terrabench-models --example vulpi_svm_check -- ../shared/data/vulpi [SEED]`

use std::path::Path;
use std::time::Instant;
use terrabench_models::features::moments::moments_into;
use terrabench_models::features::rms::{log_ratios, LogRatioInput};
use terrabench_models::mixture::{FmmClassifier, HmmClassifier, MixtureConfig};
use terrabench_models::pnn::{Pnn, PnnConfig};
use terrabench_models::presets::preset;
use terrabench_models::rng::SplitMix64;
use terrabench_models::Classifier;
use terrabench_models::FeatureMatrix;

const CLASSES: [&str; 4] = ["CONCRETE", "DIRT_ROAD", "PLOUGHED", "UNPLOUGHED"];

/// Columns of a CSV with a header line: (time, channels).
fn read_csv(path: &Path) -> (Vec<f64>, Vec<Vec<f32>>) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let nc = lines.next().expect("header").split(',').count() - 1;
    let (mut t, mut ch) = (Vec::new(), vec![Vec::new(); nc]);
    for l in lines.filter(|l| !l.is_empty()) {
        let mut it = l.split(',');
        t.push(it.next().unwrap().parse::<f64>().unwrap());
        for c in ch.iter_mut() {
            c.push(it.next().unwrap().parse::<f32>().unwrap());
        }
    }
    (t, ch)
}

/// One run: class, IMU times and channels, wheel times and channels.
type Run = (usize, Vec<f64>, Vec<Vec<f32>>, Vec<f64>, Vec<Vec<f32>>);

struct Partition {
    class: usize,
    imu: Vec<Vec<f32>>,
    imu_t0: f64,
    pro_t: Vec<f64>,
    pro: Vec<Vec<f32>>,
}

fn main() {
    let root = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "../shared/data/vulpi".into());
    let seed: u64 = std::env::args()
        .nth(2)
        .map_or(21, |s| s.parse().expect("seed"));
    let t_start = Instant::now();
    let (pw, mw, st) = (5.0, 1.7, 0.1);
    let mut parts = Vec::new();
    let mut runs: Vec<Run> = Vec::new();
    for (class, name) in CLASSES.iter().enumerate() {
        for run in 1.. {
            let imu_path = Path::new(&root).join(name).join(format!("imu_{run}.csv"));
            if !imu_path.exists() {
                break;
            }
            let (it, imu) = read_csv(&imu_path);
            let (pt, pro) = read_csv(&Path::new(&root).join(name).join(format!("pro_{run}.csv")));
            runs.push((class, it.clone(), imu.clone(), pt.clone(), pro.clone()));
            let per = (pw * 50.0) as usize;
            for p in 0..it.len() / per {
                let (a, b) = (p * per, (p + 1) * per);
                let (t0, t1) = (it[a], it[a] + pw);
                let sel: Vec<usize> = (0..pt.len())
                    .filter(|&i| pt[i] >= t0 && pt[i] < t1)
                    .collect();
                parts.push(Partition {
                    class,
                    imu: imu.iter().map(|c| c[a..b].to_vec()).collect(),
                    imu_t0: t0,
                    pro_t: sel.iter().map(|&i| pt[i]).collect(),
                    pro: pro
                        .iter()
                        .map(|c| sel.iter().map(|&i| c[i]).collect())
                        .collect(),
                });
            }
        }
    }
    let counts: Vec<usize> = (0..4)
        .map(|c| parts.iter().filter(|p| p.class == c).count())
        .collect();
    println!("partitions per class {counts:?} (paper: [24, 16, 60, 56])");
    // Windows: the class with fewest partitions gets (PW − MW)/ST windows per partition.
    let target = counts.iter().min().unwrap() * ((pw - mw) / st).round() as usize;
    let mut feats: Vec<Vec<f32>> = Vec::new();
    let mut labels = Vec::new();
    let mut part_of = Vec::new();
    let t_feat = Instant::now();
    for (pi, p) in parts.iter().enumerate() {
        let per_part = target.div_ceil(counts[p.class]);
        for w in 0..per_part {
            let start = if per_part > 1 {
                (pw - mw) * w as f64 / (per_part - 1) as f64
            } else {
                0.0
            };
            let a = (start * 50.0).round() as usize;
            let imu: Vec<&[f32]> = p
                .imu
                .iter()
                .map(|c| &c[a..a + (mw * 50.0) as usize])
                .collect();
            let (t0, t1) = (p.imu_t0 + start, p.imu_t0 + start + mw);
            let idx: Vec<usize> = (0..p.pro_t.len())
                .filter(|&i| p.pro_t[i] >= t0 && p.pro_t[i] < t1)
                .collect();
            let (lo, hi) = (idx[0], idx[idx.len() - 1] + 1);
            let mut chans = imu;
            chans.extend(p.pro.iter().map(|c| &c[lo..hi]));
            let mut f = vec![0.0f32; 40];
            moments_into(&chans, &mut f).expect("moments");
            feats.push(f);
            labels.push(p.class as u16);
            part_of.push(pi);
        }
    }
    let feat_s = t_feat.elapsed().as_secs_f64();
    // Stratified 5-fold over partitions: seeded shuffle within each class, round-robin.
    let mut fold_of = vec![0usize; parts.len()];
    let mut rng = SplitMix64::new(seed);
    for c in 0..4 {
        let mut ids: Vec<usize> = (0..parts.len()).filter(|&i| parts[i].class == c).collect();
        for i in (1..ids.len()).rev() {
            ids.swap(i, rng.below(i + 1));
        }
        for (r, &i) in ids.iter().enumerate() {
            fold_of[i] = r % 5;
        }
    }
    for name in ["svm-paper001", "pnn-paper003", "pnn-paper003+standardized"] {
        let (mut ok, mut total) = (0usize, 0usize);
        let mut fold_acc = Vec::new();
        let t0 = Instant::now();
        for f in 0..5 {
            let tr: Vec<usize> = (0..feats.len())
                .filter(|&i| fold_of[part_of[i]] != f)
                .collect();
            let te: Vec<usize> = (0..feats.len())
                .filter(|&i| fold_of[part_of[i]] == f)
                .collect();
            let mat = |idx: &[usize]| {
                FeatureMatrix::from_rows(&idx.iter().map(|&i| feats[i].clone()).collect::<Vec<_>>())
                    .unwrap()
            };
            let ytr: Vec<u16> = tr.iter().map(|&i| labels[i]).collect();
            let groups: Vec<u32> = tr.iter().map(|&i| part_of[i] as u32).collect();
            let mut m = match name.strip_suffix("+standardized") {
                None => preset(name).expect("preset"),
                Some(_) => Box::new(Pnn::new(PnnConfig {
                    standardize: true,
                    ..PnnConfig::paper003()
                })),
            };
            m.fit_grouped(&mat(&tr), &ytr, &groups, 4, None)
                .expect("fit");
            let pred = m.predict(&mat(&te)).expect("predict");
            let k = te
                .iter()
                .zip(&pred)
                .filter(|(&i, p)| **p == Some(labels[i]))
                .count();
            fold_acc.push(100.0 * k as f64 / te.len() as f64);
            ok += k;
            total += te.len();
        }
        println!(
            "{name}: pooled accuracy {:.2} % over {total} test windows; folds {:?}; 5-fold fit+predict {:.3} s",
            100.0 * ok as f64 / total as f64,
            fold_acc.iter().map(|a| (a * 100.0).round() / 100.0).collect::<Vec<_>>(),
            t0.elapsed().as_secs_f64()
        );
    }
    println!(
        "{} windows, moments {:.1} ms; whole run incl. CSV parsing {:.3} s",
        feats.len(),
        feat_s * 1e3,
        t_start.elapsed().as_secs_f64()
    );

    // Paper 000, unsupervised: all runs concatenated (class order), W = 128 IMU samples,
    // non-overlapping, the three log RMS ratios; K = 4 clusters relabelled by Hungarian matching.
    let (w, stride) = (128usize, 128usize);
    let (mut rows, mut truth) = (Vec::new(), Vec::new());
    for (class, it, imu, pt, pro) in &runs {
        let mut a = 0;
        while a + w <= it.len() {
            let (t0, t1) = (it[a], it[a + w - 1]);
            let speed: Vec<f32> = (0..pt.len())
                .filter(|&i| pt[i] >= t0 && pt[i] <= t1)
                .map(|i| 0.5 * (pro[0][i] + pro[1][i]))
                .collect();
            let f = log_ratios(&LogRatioInput {
                roll_rate: &imu[0][a..a + w],
                pitch_rate: &imu[1][a..a + w],
                ax: &imu[3][a..a + w],
                ay: &imu[4][a..a + w],
                speed: &speed,
            })
            .expect("log ratios");
            rows.push(f.to_vec());
            truth.push(*class as u16);
            a += stride;
        }
    }
    let x = FeatureMatrix::from_rows(&rows).unwrap();
    let mut models: Vec<Box<dyn Classifier>> = vec![
        Box::new(FmmClassifier::new(MixtureConfig::paper000("fmm-paper000"))),
        Box::new(HmmClassifier::new(MixtureConfig::paper000("hmm-paper000"))),
    ];
    for m in models.iter_mut() {
        let t0 = Instant::now();
        m.fit(&x, &truth, 4, None).expect("fit");
        let fit_s = t0.elapsed().as_secs_f64();
        let p = m.predict_proba(&x).expect("proba");
        let hard = m.predict(&x).expect("predict");
        let argmax = p.argmax_rows();
        let err_all = argmax
            .iter()
            .zip(&truth)
            .filter(|(a, t)| **a != Some(**t))
            .count() as f64
            / truth.len() as f64;
        let kept: Vec<(u16, u16)> = hard
            .iter()
            .zip(&truth)
            .filter_map(|(h, t)| h.map(|h| (h, *t)))
            .collect();
        let err_kept =
            kept.iter().filter(|(h, t)| h != t).count() as f64 / kept.len().max(1) as f64;
        println!(
            "{}: {} windows (W = {w}, stride {stride}); error {:.2} % unscreened, {:.2} % on the {:.1} % kept by tau = 0.7 / outlier class; fit {:.1} ms",
            m.name(),
            truth.len(),
            100.0 * err_all,
            100.0 * err_kept,
            100.0 * kept.len() as f64 / truth.len() as f64,
            fit_s * 1e3
        );
    }
}
