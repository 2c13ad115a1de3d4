//! Golden tests of the feature extractors against independent Python references
//! (`tests/python/ref_features.py`): moments against numpy/scipy, FFT band magnitudes
//! against `numpy.fft.rfft` (both 1e-5 relative), the paper-001 spectrogram against a
//! numpy framing of eq. 1–7 (1e-5 relative), CAM16-UCS against colour-science's
//! `colour.convert(RGB, 'sRGB', 'CAM16UCS')` on a grid of colours.

use super::floats;
use serde_json::{json, Value};
use terrabench_e2e::{python_has, run_python};
use terrabench_models::features::colour::Cam16Ucs;
use terrabench_models::features::fft_band::{FftBand, FftBandConfig};
use terrabench_models::features::moments::moments;
use terrabench_models::features::spectrogram::{Channel, Spectrogram, SpectrogramConfig};
use terrabench_models::rng::SplitMix64;

/// Seeded test signals: sinusoids, noise, offsets, a spike and a constant-ish channel.
fn signals(n_ch: usize, len: usize, seed: u64) -> Vec<Vec<f32>> {
    let mut rng = SplitMix64::new(seed);
    (0..n_ch)
        .map(|c| {
            let (f, off, amp) = (1.0 + 3.7 * c as f64, c as f64 - 2.0, 0.5 + c as f64 * 0.3);
            (0..len)
                .map(|t| {
                    let noise = rng.next_f64() - 0.5;
                    let spike = if t == len / 3 && c % 2 == 0 { 5.0 } else { 0.0 };
                    (off + amp * (2.0 * std::f64::consts::PI * f * t as f64 / 50.0).sin()
                        + 0.3 * noise * noise * noise
                        + spike) as f32
                })
                .collect()
        })
        .collect()
}

fn as_f64(v: &[f32]) -> Vec<f64> {
    v.iter().map(|&x| x as f64).collect()
}

fn close(got: f64, want: f64, floor: f64, what: &str) {
    let tol = 1e-5 * want.abs().max(floor);
    assert!(
        (got - want).abs() <= tol,
        "{what}: rust {got} vs python {want} (tol {tol})"
    );
}

/// The inputs of every check: paper 001 windows (10 channels, MW = 1.7 s at 50 Hz),
/// paper 003's 3 channels (10 s at 200 Hz) and a grid of sRGB colours.
struct Inputs {
    mom_ch: Vec<Vec<f32>>,
    fft_ch: Vec<Vec<f32>>,
    rgb: Vec<[f64; 3]>,
}

impl Inputs {
    fn new() -> Inputs {
        let steps = [0.0, 0.05, 0.2, 0.4, 0.6, 0.8, 0.95, 1.0];
        let mut rgb = Vec::new();
        for &r in &steps {
            for &g in &steps {
                for &b in &steps {
                    rgb.push([r, g, b]);
                }
            }
        }
        Inputs {
            mom_ch: signals(10, 85, 1),
            fft_ch: signals(3, 2000, 2),
            rgb,
        }
    }

    /// The spectrogram's channels: one 50 Hz and two 15 Hz ones.
    fn spectrogram_channels(&self) -> [Channel<'_>; 3] {
        let m = &self.mom_ch;
        [
            Channel {
                data: &m[0],
                fs: 50.0,
            },
            Channel {
                data: &m[1][..25],
                fs: 15.0,
            },
            Channel {
                data: &m[2][..26],
                fs: 15.0,
            },
        ]
    }

    /// What `ref_features.py` computes from these inputs.
    fn reference(&self) -> Value {
        let dir = tempfile::tempdir().unwrap();
        let (inp, outp) = (dir.path().join("in.json"), dir.path().join("out.json"));
        let spectrogram: Vec<Value> = self
            .spectrogram_channels()
            .iter()
            .map(|c| json!({"data": as_f64(c.data), "fs": c.fs}))
            .collect();
        let payload = json!({
            "moments": self.mom_ch.iter().map(|c| as_f64(c)).collect::<Vec<_>>(),
            "fft": {"channels": self.fft_ch.iter().map(|c| as_f64(c)).collect::<Vec<_>>(), "fs": 200.0, "n_fft": 2048, "f_lo": 3.0, "f_hi": 30.0},
            "rgb": self.rgb,
            "spectrogram": {"window_s": 0.4, "overlap_s": 0.2, "hamming": true, "channels": spectrogram},
        });
        std::fs::write(&inp, serde_json::to_vec(&payload).unwrap()).unwrap();
        run_python(
            "ref_features.py",
            &[inp.to_str().unwrap(), outp.to_str().unwrap()],
        );
        serde_json::from_slice(&std::fs::read(&outp).unwrap()).unwrap()
    }
}

fn check_moments(inputs: &Inputs, r: &Value) {
    let refs: Vec<&[f32]> = inputs.mom_ch.iter().map(|c| c.as_slice()).collect();
    let ours = moments(&refs).unwrap();
    for (c, want) in r["moments"].as_array().unwrap().iter().enumerate() {
        let names = ["mean", "std", "skewness", "kurtosis"];
        let std = want[1].as_f64().unwrap();
        for m in 0..4 {
            // Mean is compared on the scale of the channel's spread; the others relatively
            // (with a floor of 1 for the dimensionless skewness near 0).
            let floor = [std, 0.0, 1.0, 0.0][m];
            close(
                ours[c * 4 + m] as f64,
                want[m].as_f64().unwrap(),
                floor,
                &format!("channel {c} {}", names[m]),
            );
        }
    }
}

fn check_fft_band(inputs: &Inputs, r: &Value) {
    let mut band = FftBand::new(FftBandConfig {
        n_fft: Some(2048),
        ..FftBandConfig::paper003(200.0)
    })
    .unwrap();
    let refs: Vec<&[f32]> = inputs.fft_ch.iter().map(|c| c.as_slice()).collect();
    let ours = band.extract(&refs).unwrap();
    assert_eq!(
        *band.bins(2000).unwrap().start() as u64,
        r["fft_first_bin"].as_u64().unwrap()
    );
    let want_all = r["fft"].as_array().unwrap();
    let nb = want_all[0].as_array().unwrap().len();
    assert_eq!(nb, 277);
    assert_eq!(ours.len(), 3 * nb);
    for (c, want) in want_all.iter().enumerate() {
        let want = floats(want);
        let peak = want.iter().cloned().fold(0.0, f64::max);
        for (k, w) in want.iter().enumerate() {
            // Bins far below the channel's peak carry no relative precision in f32.
            close(
                ours[c * nb + k] as f64,
                *w,
                1e-3 * peak,
                &format!("fft channel {c} bin {k}"),
            );
        }
    }
}

/// Paper 001 eq. 1–7 with a Hamming window.
fn check_spectrogram(inputs: &Inputs, r: &Value) {
    let mut spec = Spectrogram::new(SpectrogramConfig {
        hamming: true,
        ..SpectrogramConfig::paper001()
    })
    .unwrap();
    let (shape, ours) = spec.compute(&inputs.spectrogram_channels()).unwrap();
    let want_shape: Vec<u64> = floats(&r["spectrogram"]["shape"])
        .into_iter()
        .map(|v| v as u64)
        .collect();
    assert_eq!(
        want_shape,
        vec![
            shape.n_wind as u64,
            shape.n_freq as u64,
            shape.n_channels as u64
        ]
    );
    let want = floats(&r["spectrogram"]["data"]);
    let peak = want.iter().cloned().fold(0.0, f64::max);
    for (i, (a, b)) in ours.iter().zip(&want).enumerate() {
        close(
            *a as f64,
            *b,
            1e-3 * peak,
            &format!("spectrogram element {i}"),
        );
    }
}

fn check_cam16ucs(inputs: &Inputs, r: &Value) {
    let cam = Cam16Ucs::srgb_default();
    for (rgb, want) in inputs.rgb.iter().zip(r["cam16ucs"].as_array().unwrap()) {
        let got = cam.from_srgb(*rgb);
        for k in 0..3 {
            let w = want[k].as_f64().unwrap();
            assert!(
                (got[k] - w).abs() <= 1e-6 * w.abs().max(1.0),
                "CAM16-UCS {rgb:?}[{k}]: rust {} vs colour {w}",
                got[k]
            );
        }
    }
}

#[test]
fn features_match_numpy_scipy_and_colour_science() {
    if !python_has(&["numpy", "scipy", "colour"]) {
        return;
    }
    let inputs = Inputs::new();
    let r = inputs.reference();
    check_moments(&inputs, &r);
    check_fft_band(&inputs, &r);
    check_spectrogram(&inputs, &r);
    check_cam16ucs(&inputs, &r);
}
