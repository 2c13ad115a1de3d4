//! Progress bars for the library's [`Progress`] hooks (hidden when stderr is not a
//! terminal, so logs and tests stay clean).

use std::sync::{Arc, Mutex};

use indicatif::{ProgressBar, ProgressStyle};
use terrabench_core::Progress;
use terrabench_models::neural::{EpochReport, Observer};

/// A bar over training epochs showing loss and accuracies, labelled `label` (a fold);
/// finish it with `finish_and_clear` after the fit.
pub fn epoch_bar(label: String) -> (ProgressBar, Observer) {
    let bar = ProgressBar::new(0);
    bar.set_style(
        ProgressStyle::with_template("{prefix:18} epoch {pos}/{len} {msg} {elapsed}")
            .expect("valid template"),
    );
    bar.set_prefix(label);
    let b = bar.clone();
    let observer: Observer = Arc::new(move |r: &EpochReport| {
        b.set_length(r.max_epochs as u64);
        b.set_position(r.epoch as u64);
        b.set_message(format!(
            "loss {:.3} acc {:.3} | val loss {:.3} acc {:.3} | lr {:.0e}",
            r.train_loss,
            r.train_accuracy,
            r.validation_loss,
            r.validation_accuracy,
            r.learning_rate
        ));
    });
    (bar, observer)
}

/// A [`Progress`] drawing one indicatif bar per stage on stderr: counts of units, or
/// ([`Bars::bytes`]) bytes with their rate and the time left.
#[derive(Default)]
pub struct Bars {
    bar: Mutex<Option<ProgressBar>>,
    bytes: bool,
}

impl Bars {
    /// Bars over bytes (downloads): done / total, rate, ETA.
    pub fn bytes() -> Bars {
        Bars {
            bar: Mutex::default(),
            bytes: true,
        }
    }
}

impl Progress for Bars {
    fn start(&self, total: u64, stage: &str) {
        let bar = ProgressBar::new(total);
        let template = if self.bytes {
            "{msg:24} [{bar:30}] {bytes}/{total_bytes} {bytes_per_sec} eta {eta}"
        } else {
            "{msg:24} [{bar:30}] {pos}/{len} {elapsed}"
        };
        bar.set_style(
            ProgressStyle::with_template(template)
                .expect("valid template")
                .progress_chars("=> "),
        );
        bar.set_message(stage.to_string());
        *self.bar.lock().expect("not poisoned") = Some(bar);
    }

    fn inc(&self, n: u64) {
        if let Some(bar) = self.bar.lock().expect("not poisoned").as_ref() {
            bar.inc(n);
        }
    }

    fn finish(&self) {
        if let Some(bar) = self.bar.lock().expect("not poisoned").take() {
            bar.finish_and_clear();
        }
    }
}
