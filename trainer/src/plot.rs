//! Figures, as PNG and SVG, with plotters: the paper's Fig. 11 box plots
//! of evaluation metrics and its Fig. 9 / Fig. 10 reward curves, and
//! `trainer report`'s performance profiles and Score-against-collisions
//! frontier.
//!
//! Text is drawn with DejaVu Sans compiled in (the `dejavu` crate), so a
//! figure looks the same on every machine and needs no system fonts. Both
//! files are written atomically.

use std::path::{Path, PathBuf};
use std::sync::Once;

use anyhow::{Result, anyhow};
use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use crate::eval::EvalReport;

const FONT: &str = "sans-serif";

fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The bytes are a valid TTF shipped by the crate; a failure here
        // would show as missing text, not as a crash.
        let _ = plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular());
    });
}

/// Colours of the series, in order: matplotlib's ten (`tab10`), so a
/// comparison of up to ten runs' groups (an ablation's levers) gives
/// each its own; an eleventh repeats the first.
const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// The colour of series `k`.
pub fn colour(k: usize) -> RGBColor {
    PALETTE[k % PALETTE.len()]
}

fn err<E: std::fmt::Debug>(e: E) -> anyhow::Error {
    anyhow!("cannot draw the figure: {e:?}")
}

/// A figure that draws itself on any plotters backend.
trait Figure {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>;
}

/// Draws `fig` into `stem.png` and `stem.svg` (both `size` pixels);
/// returns the two paths.
fn both(stem: &Path, size: (u32, u32), fig: &impl Figure) -> Result<[PathBuf; 2]> {
    register_font();
    let (png, svg) = (stem.with_extension("png"), stem.with_extension("svg"));
    let mut pixels = vec![0u8; (size.0 * size.1 * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut pixels, size).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        fig.draw(&root)?;
        root.present().map_err(err)?;
    }
    let mut encoded = Vec::new();
    image_png(&pixels, size, &mut encoded)?;
    crate::io::write_atomic(&png, &encoded)?;
    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, size).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        fig.draw(&root)?;
        root.present().map_err(err)?;
    }
    crate::io::write_atomic(&svg, text.as_bytes())?;
    Ok([png, svg])
}

/// Encodes RGB pixels as PNG.
fn image_png(pixels: &[u8], (w, h): (u32, u32), out: &mut Vec<u8>) -> Result<()> {
    let mut enc = png::Encoder::new(out, w, h);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    let mut writer = enc.write_header().map_err(err)?;
    writer.write_image_data(pixels).map_err(err)?;
    writer.finish().map_err(err)?;
    Ok(())
}

/// Reads one metric of an evaluation episode.
type Metric = fn(&crate::eval::EpisodeResult) -> f64;

/// The four metrics of the paper's Fig. 11 and Table 7.
const METRICS: [(&str, Metric); 4] = [
    ("Score", |e| e.score),
    ("Movement (m)", |e| e.movement),
    ("Collisions", |e| e.collisions as f64),
    ("Score per 1000 m", |e| e.score_per_1000m),
];

/// Fig. 11: one panel per metric, one box per policy (quartiles, whiskers
/// at 1.5 IQR, as plotters draws them). Writes `stem.png` and `stem.svg`.
pub fn box_plots(stem: &Path, reports: &[(String, EvalReport)]) -> Result<[PathBuf; 2]> {
    if reports.is_empty() {
        anyhow::bail!("no evaluations to plot");
    }
    both(stem, (1200, 900), &Boxes(reports))
}

struct Boxes<'a>(&'a [(String, EvalReport)]);

impl Figure for Boxes<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        draw_boxes(root, self.0)
    }
}

/// A box-and-whisker summary: quartiles, whiskers at the most extreme
/// values within 1.5 IQR of the box (Tukey), and the points beyond.
#[derive(Clone, Debug, PartialEq)]
pub struct BoxStats {
    /// Lower whisker end.
    pub low: f64,
    /// First quartile.
    pub q1: f64,
    /// Median.
    pub median: f64,
    /// Third quartile.
    pub q3: f64,
    /// Upper whisker end.
    pub high: f64,
    /// Values outside the whiskers.
    pub outliers: Vec<f64>,
}

impl BoxStats {
    /// The summary of `values` (all zeros when empty).
    pub fn of(values: &[f64]) -> Self {
        let s = fmaac_learn::stats::Summary::of(values);
        let fence = 1.5 * (s.q3 - s.q1);
        let inside = |v: &&f64| **v >= s.q1 - fence && **v <= s.q3 + fence;
        let low = values.iter().filter(inside).copied().fold(s.q1, f64::min);
        let high = values.iter().filter(inside).copied().fold(s.q3, f64::max);
        let outliers = values.iter().filter(|v| !inside(v)).copied().collect();
        Self { low, q1: s.q1, median: s.median, q3: s.q3, high, outliers }
    }
}

/// The box plots' x-axis labels: the policies' own, or, where the longest
/// would not fit under its box (`slot` pixels at 14 px type, about 7.5 px
/// a character), their numbers 1..n, and then a key says which is which.
fn axis_labels(labels: &[&str], slot: f64) -> (Vec<String>, bool) {
    let widest = labels.iter().map(|l| l.chars().count()).max().unwrap_or(0) as f64 * 7.5;
    if widest <= slot {
        (labels.iter().map(|l| l.to_string()).collect(), false)
    } else {
        ((1..=labels.len()).map(|k| k.to_string()).collect(), true)
    }
}

fn draw_boxes<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, reports: &[(String, EvalReport)]) -> Result<()> {
    let names: Vec<&str> = reports.iter().map(|(l, _)| l.as_str()).collect();
    let episodes = reports[0].1.means.episodes;
    let steps = reports[0].1.means.steps;
    let title = format!("Evaluation: {episodes} episodes x {steps} steps");
    let root = root.titled(&title, (FONT, 26)).map_err(err)?;
    let n = names.len();
    let (w, h) = root.dim_in_pixel();
    // A panel is half the width, less its margins and y labels.
    let (labels, keyed) = axis_labels(&names, (w as f64 / 2.0 - 80.0) / n as f64);
    let root = if keyed {
        let rows = n.div_ceil(2);
        let (body, key) = root.split_vertically(h.saturating_sub(22 * rows as u32 + 12));
        for (k, name) in names.iter().enumerate() {
            let at = (12 + (k % 2) as i32 * (w as i32 / 2), 6 + (k / 2) as i32 * 22);
            let c = colour(k);
            let style = TextStyle::from((FONT, 16).into_font()).color(&c);
            key.draw(&Text::new(format!("{}: {name}", k + 1), at, style)).map_err(err)?;
        }
        body
    } else {
        root
    };
    for (panel, (name, metric)) in root.split_evenly((2, 2)).iter().zip(METRICS) {
        let values: Vec<Vec<f64>> = reports.iter().map(|(_, r)| r.per_episode.iter().map(metric).collect()).collect();
        let hi = values.iter().flatten().copied().fold(f64::MIN, f64::max);
        let lo = values.iter().flatten().copied().fold(f64::MAX, f64::min);
        let pad = ((hi - lo) * 0.08).max(0.5);
        let mut chart = ChartBuilder::on(panel)
            .caption(name, (FONT, 20))
            .margin(12)
            .x_label_area_size(36)
            .y_label_area_size(56)
            .build_cartesian_2d(-0.5..(n as f64 - 0.5), (lo - pad).min(0.0)..(hi + pad))
            .map_err(err)?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(n)
            .x_label_formatter(&|x| {
                let k = x.round();
                if (x - k).abs() < 1e-6 && k >= 0.0 {
                    labels.get(k as usize).cloned().unwrap_or_default()
                } else {
                    String::new()
                }
            })
            .label_style((FONT, 14))
            .draw()
            .map_err(err)?;
        for (k, v) in values.iter().enumerate() {
            let (b, c, x) = (BoxStats::of(v), colour(k), k as f64);
            let (w, cap) = (0.18, 0.08);
            let style = c.stroke_width(2);
            let lines = [
                vec![(x - w, b.q1), (x + w, b.q1), (x + w, b.q3), (x - w, b.q3), (x - w, b.q1)],
                vec![(x - w, b.median), (x + w, b.median)],
                vec![(x, b.q3), (x, b.high)],
                vec![(x, b.q1), (x, b.low)],
                vec![(x - cap, b.high), (x + cap, b.high)],
                vec![(x - cap, b.low), (x + cap, b.low)],
            ];
            chart.draw_series(lines.into_iter().map(|l| PathElement::new(l, style))).map_err(err)?;
            chart.draw_series(b.outliers.iter().map(|&y| Circle::new((x, y), 3, c.stroke_width(1)))).map_err(err)?;
        }
    }
    Ok(())
}

/// One line of a curve figure: a mean and a band around it.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct Band {
    /// Legend label.
    pub label: String,
    /// x values (episodes).
    pub x: Vec<f64>,
    /// The mean.
    pub mean: Vec<f64>,
    /// Lower edge of the band.
    pub lo: Vec<f64>,
    /// Upper edge of the band.
    pub hi: Vec<f64>,
}

/// The chart of a report figure or curve: f64 on both axes.
type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Draws the series' legend at `position`, in `size`-point text.
fn legend<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    position: SeriesLabelPosition,
    size: u32,
) -> Result<()> {
    chart
        .configure_series_labels()
        .position(position)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font((FONT, size))
        .draw()
        .map_err(err)
}

/// Fig. 9 / Fig. 10: mean lines with shaded bands. Writes `stem.png` and
/// `stem.svg`.
pub fn curves(stem: &Path, title: &str, y_label: &str, bands: &[Band]) -> Result<[PathBuf; 2]> {
    if bands.iter().all(|b| b.x.is_empty()) {
        anyhow::bail!("no curve has any points to plot");
    }
    both(stem, (1100, 700), &Curves { title, y_label, bands })
}

struct Curves<'a> {
    title: &'a str,
    y_label: &'a str,
    bands: &'a [Band],
}

impl Figure for Curves<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        draw_curves(root, self.title, self.y_label, self.bands)
    }
}

fn draw_curves<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    y_label: &str,
    bands: &[Band],
) -> Result<()> {
    let all_x = bands.iter().flat_map(|b| b.x.iter().copied());
    let (x0, x1) = all_x.fold((f64::MAX, f64::MIN), |(a, b), x| (a.min(x), b.max(x)));
    let all_y = bands.iter().flat_map(|b| b.lo.iter().chain(&b.hi).copied());
    let (y0, y1) = all_y.fold((f64::MAX, f64::MIN), |(a, b), y| (a.min(y), b.max(y)));
    let pad = ((y1 - y0) * 0.05).max(1e-3);
    let mut chart = ChartBuilder::on(root)
        .caption(title, (FONT, 24))
        .margin(16)
        .x_label_area_size(44)
        .y_label_area_size(64)
        .build_cartesian_2d(x0..x1.max(x0 + 1.0), (y0 - pad)..(y1 + pad))
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc("Episode")
        .y_desc(y_label)
        .x_label_formatter(&|x| format!("{x:.0}"))
        .label_style((FONT, 14))
        .axis_desc_style((FONT, 16))
        .draw()
        .map_err(err)?;
    for (k, b) in bands.iter().enumerate() {
        let c = colour(k);
        let upper = b.x.iter().copied().zip(b.hi.iter().copied());
        let lower = b.x.iter().copied().zip(b.lo.iter().copied()).rev();
        chart
            .draw_series(std::iter::once(Polygon::new(upper.chain(lower).collect::<Vec<_>>(), c.mix(0.2))))
            .map_err(err)?;
        chart
            .draw_series(LineSeries::new(b.x.iter().copied().zip(b.mean.iter().copied()), c.stroke_width(2)))
            .map_err(err)?
            .label(b.label.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(3)));
    }
    legend(&mut chart, SeriesLabelPosition::LowerRight, 16)?;
    Ok(())
}

/// A report figure's chart: its caption, f64 ranges and labelled axes.
fn report_chart<'a, DB: DrawingBackend + 'a>(
    root: &'a DrawingArea<DB, Shift>,
    title: &str,
    (x, y): (std::ops::Range<f64>, std::ops::Range<f64>),
    (x_desc, y_desc): (&str, &str),
) -> Result<Chart<'a, DB>> {
    let mut chart = ChartBuilder::on(root)
        .caption(title, (FONT, 22))
        .margin(16)
        .x_label_area_size(44)
        .y_label_area_size(64)
        .build_cartesian_2d(x, y)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .label_style((FONT, 14))
        .axis_desc_style((FONT, 16))
        .draw()
        .map_err(err)?;
    Ok(chart)
}

/// A learner's runs in the report's figures: its label and, per run, its
/// (Score, collisions).
#[derive(Clone, Debug)]
pub struct RunPoints {
    /// Legend label.
    pub label: String,
    /// One (Score, collisions) per run.
    pub points: Vec<(f64, f64)>,
}

/// Performance profiles (rliable): per learner, the share of its runs with
/// a Score above tau, against tau, with the reference policies' Scores as
/// vertical lines. Writes `stem.png` and `stem.svg`.
pub fn profiles(
    stem: &Path,
    title: &str,
    learners: &[RunPoints],
    references: &[(String, f64)],
) -> Result<[PathBuf; 2]> {
    both(stem, (1000, 650), &Profiles { title, learners, references })
}

struct Profiles<'a> {
    title: &'a str,
    learners: &'a [RunPoints],
    references: &'a [(String, f64)],
}

impl Figure for Profiles<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let scores = self.learners.iter().flat_map(|l| l.points.iter().map(|p| p.0));
        let all: Vec<f64> = scores.chain(self.references.iter().map(|r| r.1)).collect();
        let (lo, hi) = all.iter().fold((0.0f64, 1.0f64), |(a, b), &x| (a.min(x), b.max(x)));
        let x1 = hi + (hi - lo) * 0.05;
        let axes = ("Score (tau)", "fraction of runs with Score > tau");
        let mut chart = report_chart(root, self.title, (lo..x1, 0.0..1.05), axes)?;
        for (k, l) in self.learners.iter().enumerate() {
            let c = colour(k);
            let mut s: Vec<f64> = l.points.iter().map(|p| p.0).collect();
            s.sort_by(f64::total_cmp);
            let n = s.len().max(1) as f64;
            // A step down by 1/n at each run's Score.
            let mut line = vec![(lo, 1.0)];
            for (i, &x) in s.iter().enumerate() {
                let before = 1.0 - i as f64 / n;
                line.push((x, before));
                line.push((x, before - 1.0 / n));
            }
            line.push((x1, 0.0));
            chart
                .draw_series(LineSeries::new(line, c.stroke_width(2)))
                .map_err(err)?
                .label(format!("{} ({} runs)", l.label, s.len()))
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(3)));
        }
        for (k, (name, x)) in self.references.iter().enumerate() {
            let c = colour(self.learners.len() + k);
            chart
                .draw_series(DashedLineSeries::new(vec![(*x, 0.0), (*x, 1.05)], 6, 4, c.stroke_width(2)))
                .map_err(err)?
                .label(name.clone())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
        }
        legend(&mut chart, SeriesLabelPosition::UpperRight, 15)?;
        Ok(())
    }
}

/// Score against collisions: every run of every learner, and each
/// reference policy as a labelled cross. Writes `stem.png` and `stem.svg`.
pub fn frontier(
    stem: &Path,
    title: &str,
    learners: &[RunPoints],
    references: &[(String, (f64, f64))],
) -> Result<[PathBuf; 2]> {
    both(stem, (1000, 650), &Frontier { title, learners, references })
}

struct Frontier<'a> {
    title: &'a str,
    learners: &'a [RunPoints],
    references: &'a [(String, (f64, f64))],
}

impl Figure for Frontier<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let points = self.learners.iter().flat_map(|l| l.points.iter().copied());
        let all: Vec<(f64, f64)> = points.chain(self.references.iter().map(|r| r.1)).collect();
        // Points are (Score, collisions); collisions go along x.
        let (score_hi, coll_hi) = all.iter().fold((1.0f64, 1.0f64), |(a, b), &(s, c)| (a.max(s), b.max(c)));
        let (score_lo, coll_lo) = all.iter().fold((0.0f64, 0.0f64), |(a, b), &(s, c)| (a.min(s), b.min(c)));
        let (x0, x1, y0, y1) = (coll_lo, coll_hi, score_lo, score_hi);
        let axes = ("collisions per episode (fewer is better)", "Score per episode");
        let mut chart = report_chart(root, self.title, (x0..x1 * 1.08, y0..y1 * 1.08), axes)?;
        for (k, l) in self.learners.iter().enumerate() {
            let c = colour(k);
            chart
                .draw_series(l.points.iter().map(|&(score, coll)| Circle::new((coll, score), 5, c.filled())))
                .map_err(err)?
                .label(format!("{} ({} runs)", l.label, l.points.len()))
                .legend(move |(x, y)| Circle::new((x + 10, y), 5, c.filled()));
        }
        for (k, (name, (score, coll))) in self.references.iter().enumerate() {
            let c = colour(self.learners.len() + k);
            chart
                .draw_series(std::iter::once(Cross::new((*coll, *score), 8, c.stroke_width(3))))
                .map_err(err)?
                .label(name.clone())
                .legend(move |(x, y)| Cross::new((x + 10, y), 6, c.stroke_width(3)));
        }
        legend(&mut chart, SeriesLabelPosition::UpperLeft, 15)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eval::{LoadedPolicy, evaluate};
    use fmaac_core::{ActMode, EnvConfig};

    fn tmp(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("fmaac-plot-{name}-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn assert_figures(paths: &[PathBuf; 2]) {
        let png = std::fs::read(&paths[0]).unwrap();
        assert!(png.len() > 1000, "a real image, not a stub: {} bytes", png.len());
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "PNG signature");
        let decoder = png::Decoder::new(std::io::Cursor::new(&png));
        let mut reader = decoder.read_info().expect("a PNG that decodes");
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert!(info.width > 100 && info.height > 100);
        assert!(buf.iter().any(|&b| b < 128), "something dark is drawn on the white page");
        let svg = std::fs::read_to_string(&paths[1]).unwrap();
        assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"), "an SVG document");
        assert!(svg.contains("<text"), "with its labels");
    }

    /// Random play and the planner evaluated under the two names given.
    fn random_and_planner(names: [&str; 2], steps: u32, episodes: usize) -> Vec<(String, EvalReport)> {
        let cfg = EnvConfig { episode_len: steps, ..EnvConfig::default() };
        names
            .into_iter()
            .zip([LoadedPolicy::Random, LoadedPolicy::Planner])
            .map(|(n, p)| (n.to_string(), evaluate(&cfg, &p, ActMode::Greedy, episodes, 0, true).unwrap()))
            .collect()
    }

    #[test]
    fn ten_series_get_ten_colours() {
        let first_ten: Vec<_> = (0..10).map(colour).collect();
        for (i, a) in first_ten.iter().enumerate() {
            assert!(first_ten[i + 1..].iter().all(|b| b != a), "series {i} shares its colour");
        }
        assert_eq!(colour(10), colour(0));
    }

    #[test]
    fn box_plots_are_written_as_png_and_svg() {
        let reports = random_and_planner(["random", "planner"], 100, 4);
        let d = tmp("boxes");
        let paths = box_plots(&d.join("fig11"), &reports).unwrap();
        assert_figures(&paths);
        assert!(std::fs::read_to_string(&paths[1]).unwrap().contains("planner"));
        assert!(box_plots(&d.join("none"), &[]).is_err());
        std::fs::remove_dir_all(d).ok();
    }

    #[test]
    fn long_policy_names_become_numbers_with_a_key() {
        assert_eq!(axis_labels(&["random", "planner"], 200.0), (vec!["random".into(), "planner".into()], false));
        let long = ["maac k5 n3 team0.5 penalty30@1500+1000 shared H1", "planner"];
        assert_eq!(axis_labels(&long, 200.0), (vec!["1".into(), "2".into()], true));
        let reports = random_and_planner(long, 50, 2);
        let d = tmp("boxes-keyed");
        let paths = box_plots(&d.join("fig11"), &reports).unwrap();
        assert_figures(&paths);
        let svg = std::fs::read_to_string(&paths[1]).unwrap();
        assert!(svg.contains("1: maac k5 n3") && svg.contains("2: planner"), "the key names both");
        std::fs::remove_dir_all(d).ok();
    }

    #[test]
    fn whiskers_end_at_data_within_the_fences() {
        // Quartiles 2.5, 3, 4.5 (IQR 2, fences -0.5 and 7.5): 100 is an
        // outlier; the whiskers end at data points 1 and 5, not at the fences.
        let b = BoxStats::of(&[1.0, 2.0, 3.0, 3.0, 4.0, 5.0, 100.0]);
        assert_eq!((b.low, b.q1, b.median, b.q3, b.high), (1.0, 2.5, 3.0, 4.5, 5.0));
        assert_eq!(b.outliers, vec![100.0]);
        let one = BoxStats::of(&[2.0]);
        assert_eq!((one.low, one.high, one.outliers.len()), (2.0, 2.0, 0));
    }

    #[test]
    fn curves_are_written_as_png_and_svg() {
        let x: Vec<f64> = (1..=50).map(f64::from).collect();
        let mean: Vec<f64> = x.iter().map(|v| v.sqrt()).collect();
        let band = Band {
            label: "fmaac".into(),
            lo: mean.iter().map(|m| m - 0.5).collect(),
            hi: mean.iter().map(|m| m + 0.5).collect(),
            x,
            mean,
        };
        let d = tmp("curves");
        let paths = curves(&d.join("fig9"), "Mean episode reward", "reward", &[band]).unwrap();
        assert_figures(&paths);
        assert!(std::fs::read_to_string(&paths[1]).unwrap().contains("fmaac"));
        std::fs::remove_dir_all(d).ok();
    }
}
