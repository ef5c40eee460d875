//! `haga track`'s input: mask images, or colour frames segmented on the fly, read one by one
//! in order, and which of them have no usable silhouette, and why (README, Tracking:
//! "Frames without a silhouette").

use super::segment::BackgroundArgs;
use anyhow::{Context as _, Result, bail};
use haga::segment::{BackgroundModel, SegmentParams};
use haga::shape::{Observation, ObserveParams, ShapeError};
use std::path::{Path, PathBuf};

/// `haga track --max-gap`'s default.
pub const DEFAULT_MAX_GAP: usize = 3;

/// What to do with a frame without a usable silhouette.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum EmptyFrames {
    /// Track the other frames and interpolate these.
    Fill,
    /// Stop with an error at the first.
    Error,
}

/// What to do with a silhouette that reaches the image's edge.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum EdgeFrames {
    /// Skip them until the first whole silhouette (of the sequence, and of each segment),
    /// track them after it.
    Leading,
    /// Skip them all.
    Skip,
    /// Track them all.
    Track,
}

/// The options of `haga track` on its input frames.
#[derive(Debug, Clone, clap::Args)]
pub struct FrameArgs {
    /// Foreground threshold of mask images (0–255; not used with a background).
    #[arg(long, default_value_t = 127)]
    pub mask_threshold: u8,
    /// Frames without a usable silhouette (no foreground, all foreground, or a largest
    /// component under `--min-area` pixels): `fill` tracks the other frames and
    /// interpolates these (track.csv's `observed` column 0, summary.json's
    /// `unobserved_frames`); `error` stops at the first.
    #[arg(long, value_enum, default_value_t = EmptyFrames::Fill)]
    pub empty_frames: EmptyFrames,
    /// Silhouettes that reach the image's edge (the person cut off by the border, as when
    /// they walk into or out of a fixed camera's view): `leading` skips them, like frames
    /// without a silhouette, until the first whole one (of the sequence, and of each
    /// segment after a gap of more than `--max-gap` frames), so that the track starts on a
    /// whole body, and tracks them after it; `skip` skips them all; `track` tracks them all.
    #[arg(long, value_enum, default_value_t = EdgeFrames::Leading)]
    pub edge_frames: EdgeFrames,
    /// The smallest silhouette tracked, in pixels of its largest connected component.
    #[arg(long, default_value_t = 100, value_name = "PIXELS")]
    pub min_area: usize,
    /// The longest run of frames without a silhouette that the tracker steps across; after
    /// a longer one the rest is tracked afresh, from a new initialisation (not with
    /// `--adapt`, which steps across every gap).
    #[arg(long, default_value_t = DEFAULT_MAX_GAP, value_name = "FRAMES")]
    pub max_gap: usize,
}

/// Why a frame was not tracked.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Skip {
    /// No pixel above the threshold.
    NoForeground,
    /// Every pixel above it.
    AllForeground,
    /// The largest component has this many pixels, fewer than `--min-area`.
    Small(usize),
    /// The silhouette reaches the image's edge (skipped by `--edge-frames`).
    AtEdge,
}

impl Skip {
    /// One of each kind, in the order they are reported.
    const KINDS: [Skip; 4] = [
        Skip::NoForeground,
        Skip::AllForeground,
        Skip::Small(0),
        Skip::AtEdge,
    ];

    /// The kind of reason, for the report (`threshold` and `min_area` as given).
    fn described(self, threshold: u8, min_area: usize) -> String {
        match self {
            Skip::NoForeground => {
                format!("no foreground (no pixel above the threshold {threshold})")
            }
            Skip::AllForeground => "all foreground".to_string(),
            Skip::Small(_) => format!("a silhouette under --min-area {min_area} pixels"),
            Skip::AtEdge => "a silhouette reaching the image's edge".to_string(),
        }
    }

    /// The reason as summary.json names it.
    pub fn name(self) -> &'static str {
        match self {
            Skip::NoForeground => "no foreground",
            Skip::AllForeground => "all foreground",
            Skip::Small(_) => "too small",
            Skip::AtEdge => "at the edge",
        }
    }
}

/// Frame numbers (increasing) as ranges: `frames 3, 40–49`.
pub fn frame_ranges(frames: &[usize]) -> String {
    let mut parts: Vec<String> = Vec::new();
    let mut i = 0;
    while i < frames.len() {
        let mut j = i;
        while j + 1 < frames.len() && frames[j + 1] == frames[j] + 1 {
            j += 1;
        }
        parts.push(if j > i {
            format!("{}–{}", frames[i], frames[j])
        } else {
            frames[i].to_string()
        });
        i = j + 1;
    }
    format!(
        "{} {}",
        if frames.len() == 1 { "frame" } else { "frames" },
        parts.join(", ")
    )
}

/// Whether frame `k` lies beyond a gap of more than `max_gap` frames after `last`, the last
/// frame of a segment, and so begins a new one (`track::track_observations`).
pub fn ends_segment(k: usize, last: Option<usize>, max_gap: usize) -> bool {
    last.is_some_and(|l| k > l + max_gap + 1)
}

/// The input frames, read in order ([`FrameReader::read`]).
pub struct FrameReader {
    /// The frames' files, in order (the background frames left out).
    pub files: Vec<PathBuf>,
    /// The learned background for colour input, `None` for masks.
    background: Option<(BackgroundModel, SegmentParams, f64)>,
    observe: ObserveParams,
    args: FrameArgs,
    /// The last frame returned.
    last_tracked: Option<usize>,
    /// Whether a whole silhouette (inside the picture) has been seen since the sequence or
    /// its segment began.
    seen_whole: bool,
    /// The frames without a usable silhouette so far: index and why.
    pub skipped: Vec<(usize, Skip)>,
}

impl FrameReader {
    /// The frames of `input` (a folder of masks, or with a background colour frames or a
    /// video, decoded into `scratch`). Warns if the first mask does not look like one.
    pub fn open(
        input: &Path,
        background: &BackgroundArgs,
        args: &FrameArgs,
        scratch: &Path,
    ) -> Result<Self> {
        let (model, files) = if background.given() {
            let all = super::segment::input_frames(input, scratch)?;
            let (m, rest) = super::segment::learn_background(background, all)?;
            (
                Some((m, background.params(), background.learning_rate)),
                rest,
            )
        } else {
            let files = super::track::frame_files(input)?;
            if let Some(first) = files.first() {
                super::estimate::warn_unless_mask(
                    first,
                    "; colour frames need --background DIR or --background-frames N",
                );
            }
            (None, files)
        };
        Ok(Self {
            files,
            background: model,
            observe: ObserveParams {
                threshold: args.mask_threshold,
                ..ObserveParams::default()
            },
            args: args.clone(),
            last_tracked: None,
            seen_whole: false,
            skipped: Vec::new(),
        })
    }

    /// Frame `k`'s observation, or `None` (recorded in [`FrameReader::skipped`]) when it
    /// has no usable silhouette; with `--empty-frames error` that is an error. Frames are
    /// read in order (a background model learns as it goes).
    pub fn read(&mut self, k: usize) -> Result<Option<Observation>> {
        let Some(file) = self.files.get(k) else {
            bail!("no frame {}", k + 1);
        };
        // A gap that ends a segment: the next one begins anew.
        if ends_segment(k, self.last_tracked, self.args.max_gap) {
            self.seen_whole = false;
        }
        let obs = match self.background.as_mut() {
            None => Observation::from_file(file, &self.observe),
            Some((m, params, rate)) => {
                let frame = super::segment::read_rgb(file)?;
                let s = m
                    .segment_and_update(&frame, params, *rate)
                    .with_context(|| format!("segmenting {}", file.display()))?;
                Observation::from_mask(&s.mask, &ObserveParams::default())
            }
        };
        let min_area = self.args.min_area;
        let skip_edge = match self.args.edge_frames {
            EdgeFrames::Leading => !self.seen_whole,
            EdgeFrames::Skip => true,
            EdgeFrames::Track => false,
        };
        let (skip, why) = match obs {
            Ok(o) if o.area < min_area => (
                Skip::Small(o.area),
                format!(
                    "a silhouette of {} pixels, fewer than --min-area {min_area}",
                    o.area
                ),
            ),
            Ok(o) if o.touches_border && skip_edge => (
                Skip::AtEdge,
                "the silhouette reaches the image's edge (--edge-frames track would track it)"
                    .to_string(),
            ),
            Ok(o) => {
                self.seen_whole |= !o.touches_border;
                self.last_tracked = Some(k);
                return Ok(Some(o));
            }
            Err(e @ ShapeError::EmptyMask(_)) => (Skip::NoForeground, e.to_string()),
            Err(e @ ShapeError::FullMask) => (Skip::AllForeground, e.to_string()),
            Err(e) => {
                return Err(e)
                    .with_context(|| format!("reading the silhouette {}", file.display()));
            }
        };
        if self.args.empty_frames == EmptyFrames::Error {
            bail!(
                "{}: {why} (with --empty-frames fill such frames are interpolated)",
                file.display()
            );
        }
        self.skipped.push((k, skip));
        Ok(None)
    }

    /// The skipped frames grouped by reason, each with its frame numbers.
    pub fn report(&self) -> String {
        let mut groups: Vec<String> = Vec::new();
        for kind in Skip::KINDS {
            let frames: Vec<usize> = self
                .skipped
                .iter()
                .filter(|(_, why)| why.name() == kind.name())
                .map(|&(k, _)| k + 1)
                .collect();
            if !frames.is_empty() {
                let what = kind.described(self.args.mask_threshold, self.args.min_area);
                groups.push(format!("{what} on {}", frame_ranges(&frames)));
            }
        }
        groups.join("; ")
    }

    /// The skipped frames and the options, as summary.json keys.
    pub fn json(&self) -> serde_json::Map<String, serde_json::Value> {
        use serde_json::json;
        let unobserved: Vec<serde_json::Value> = self
            .skipped
            .iter()
            .map(|&(k, why)| {
                let mut v = json!({
                    "frame": k + 1,
                    "file": self.files[k].display().to_string(),
                    "reason": why.name(),
                });
                if let (Skip::Small(area), Some(o)) = (why, v.as_object_mut()) {
                    o.insert("area_pixels".into(), json!(area));
                }
                v
            })
            .collect();
        let mut m = serde_json::Map::new();
        m.insert("unobserved_frames".into(), json!(unobserved));
        m.insert("min_area_pixels".into(), json!(self.args.min_area));
        m.insert("max_gap_frames".into(), json!(self.args.max_gap));
        m.insert(
            "edge_frames".into(),
            json!(value_name(&self.args.edge_frames)),
        );
        m.insert(
            "empty_frames".into(),
            json!(value_name(&self.args.empty_frames)),
        );
        m
    }
}

/// An option value as given on the command line.
fn value_name<T: clap::ValueEnum>(v: &T) -> String {
    v.to_possible_value()
        .map_or(String::new(), |p| p.get_name().to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_numbers_read_as_ranges() {
        assert_eq!(frame_ranges(&[7]), "frame 7");
        assert_eq!(frame_ranges(&[1, 2, 3, 5, 8, 9]), "frames 1–3, 5, 8–9");
    }

    #[test]
    fn a_gap_ends_a_segment_only_when_longer_than_the_limit() {
        assert!(!ends_segment(0, None, 0));
        // Frames 4 and 5 missing after frame 3: a gap of 2.
        assert!(!ends_segment(6, Some(3), 2));
        assert!(ends_segment(6, Some(3), 1));
        assert!(!ends_segment(4, Some(3), 0));
    }
}
