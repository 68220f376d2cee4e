//! How `trainer train` runs, and its progress bar.

use std::path::Path;

use burn::tensor::Device;
use fmaac_learn::folder::{BatchView, Flow, Watch};
use indicatif::{ProgressBar, ProgressStyle};

/// How `train` runs.
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// Continue the run in the folder instead of starting one.
    pub resume: bool,
    /// Draw a progress bar on stderr.
    pub progress: bool,
    /// Where the networks live.
    pub device: Device,
    /// Draw the bar in this group (runs in parallel), labelled with the
    /// run folder's name.
    pub bars: Option<indicatif::MultiProgress>,
}

impl RunOptions {
    /// A fresh run (or `resume`), with or without a bar, on `device`.
    pub fn new(resume: bool, progress: bool, device: Device) -> Self {
        Self { resume, progress, device, bars: None }
    }
}

/// A run's bar (hidden without `opts.progress`): episodes, steps per
/// second, recent reward, ETA.
pub(super) struct Bar(ProgressBar);

impl Bar {
    pub fn new(dir: &Path, opts: &RunOptions) -> Self {
        let bar = match (&opts.bars, opts.progress) {
            (_, false) => ProgressBar::hidden(),
            (Some(group), true) => group.add(ProgressBar::new(0)),
            (None, true) => ProgressBar::new(0),
        };
        bar.set_style(
            ProgressStyle::with_template("{prefix} {bar:30} {pos}/{len} episodes  {msg}  ETA {eta}")
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        if opts.bars.is_some() {
            bar.set_prefix(dir.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default());
        }
        Self(bar)
    }
}

impl Watch for Bar {
    fn start(&mut self, done: u64, total: u64) {
        self.0.set_length(total);
        self.0.set_position(done);
        self.0.reset_eta();
    }

    fn batch(&mut self, v: &BatchView<'_>) -> Flow {
        self.0.set_position(v.progress.episodes);
        self.0.set_message(format!("{:.0} steps/s  reward {:.2}", v.env_steps_per_sec, v.recent_mean_reward));
        Flow::Continue
    }

    fn finish(&mut self) {
        self.0.finish_and_clear();
    }
}
