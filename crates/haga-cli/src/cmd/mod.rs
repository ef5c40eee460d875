//! Subcommands and what they share: data lookup and file loading with context.

pub mod bench;
pub mod demo;
pub mod estimate;
pub mod eval;
pub mod experiment;
pub mod export;
pub mod frames;
pub mod info;
pub mod learn;
pub mod plot;
pub mod render;
pub mod segment;
pub mod track;

use anyhow::{Context as _, Result};
use haga::mocap::{Motion, Skeleton};
use std::path::{Path, PathBuf};

/// What every subcommand needs: where the data is.
#[derive(Debug)]
pub struct Context {
    data: Result<PathBuf, haga::data::DataNotFound>,
    explicit: bool,
}

impl Context {
    /// Resolves the data folder now; a missing folder is not an error until a file has to be
    /// looked up in it.
    pub fn new(flag: Option<PathBuf>) -> Self {
        let explicit = flag.is_some() || std::env::var_os(haga::data::DATA_ENV).is_some();
        let data = haga::data::locate_data(flag.as_deref());
        Self { data, explicit }
    }

    /// The data folder, or the error saying where it was looked for.
    pub fn data_dir(&self) -> Result<&Path> {
        match &self.data {
            Ok(p) => Ok(p),
            Err(e) => Err(anyhow::anyhow!("{e}")),
        }
    }

    /// A user-given file name: as typed if it exists, else looked up in the data folder
    /// (`DATA/name`, `DATA/cmu/name`). A `--data`/`HAGA_DATA` folder that does not exist is an
    /// error, so a typo there is not silently ignored.
    pub fn file(&self, path: &Path) -> Result<PathBuf> {
        if self.explicit {
            self.data_dir()?;
        }
        Ok(haga::data::resolve_file(
            path,
            self.data.as_ref().ok().map(|p| p.as_path()),
        ))
    }

    /// Loads an ASF skeleton.
    pub fn skeleton(&self, path: &Path) -> Result<(PathBuf, Skeleton)> {
        let p = self.file(path)?;
        let s = Skeleton::from_asf_file(&p).context("reading the skeleton (ASF)")?;
        Ok((p, s))
    }

    /// Loads an AMC motion of `skeleton`.
    pub fn motion(&self, path: &Path, skeleton: &Skeleton) -> Result<(PathBuf, Motion)> {
        let p = self.file(path)?;
        let m = Motion::from_amc_file(&p, skeleton).context("reading the motion (AMC)")?;
        Ok((p, m))
    }
}

/// A mocap motion on the command line: its skeleton and its frames (`--asf`, `--amc`).
#[derive(Debug, Clone, clap::Args)]
pub struct MotionFiles {
    /// The skeleton (ASF).
    #[arg(long, value_name = "FILE")]
    pub asf: PathBuf,
    /// The motion (AMC).
    #[arg(long, value_name = "FILE")]
    pub amc: PathBuf,
}

impl MotionFiles {
    /// Loads both: the ASF's path and skeleton, the AMC's path and motion.
    pub fn load(&self, ctx: &Context) -> Result<((PathBuf, Skeleton), (PathBuf, Motion))> {
        let (asf, skel) = ctx.skeleton(&self.asf)?;
        let motion = ctx.motion(&self.amc, &skel)?;
        Ok(((asf, skel), motion))
    }
}

/// The fitness's camera model and body thickness, shared by the commands that score poses.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct FitnessArgs {
    /// The fitness's camera distance in body heights (perspective; 0: orthographic; default
    /// 3, about 5 m for an adult).
    #[arg(long)]
    pub camera_distance: Option<f64>,
    /// The fitness body's thickness: six factors on its radius table for the trunk, hips,
    /// thighs, shanks, arms and head, comma-separated (default: the calibrated
    /// 0.75,0.85,0.87,0.8,0.85,1; 1,1,1,1,1,1 is the table's body).
    #[arg(long, value_delimiter = ',', value_name = "F,F,F,F,F,F")]
    pub body_scale: Option<Vec<f64>>,
}

impl FitnessArgs {
    /// Applies `--camera-distance` and `--body-scale` (where given) to fitness parameters.
    pub fn apply(&self, fitness: &mut haga::fitness::FitnessParams) -> Result<()> {
        match self.camera_distance {
            None => {}
            Some(d) if d == 0.0 || (d > 1.0 && d.is_finite()) => fitness.outline.distance = d,
            Some(d) => anyhow::bail!(
                "--camera-distance must be 0 (orthographic) or above 1 body height, not {d}"
            ),
        }
        if let Some(v) = &self.body_scale {
            let parts = haga::render::body::BODY_PARTS;
            if v.len() != parts.len() {
                anyhow::bail!(
                    "--body-scale takes {} factors ({}), got {}",
                    parts.len(),
                    parts.map(|p| p.0).join(", "),
                    v.len()
                );
            }
            if let Some((k, f)) = v
                .iter()
                .enumerate()
                .find(|(_, f)| !(f.is_finite() && (0.2..=5.0).contains(*f)))
            {
                anyhow::bail!(
                    "--body-scale: the {} factor must be between 0.2 and 5, not {f}",
                    parts[k].0
                );
            }
            for (d, f) in fitness.outline.part_scale.iter_mut().zip(v) {
                *d = *f;
            }
        }
        Ok(())
    }
}

/// HAGA's two settings that the paper leaves open, shared by the single-image commands.
#[derive(Debug, Clone, clap::Args)]
pub struct HagaArgs {
    /// HAGA: how many of the best chromosomes so far cut the next round's search domain
    /// (N of Eq. 7)
    #[arg(long, value_name = "N", default_value_t = 30,
          value_parser = clap::value_parser!(u32).range(1..))]
    pub haga_archive: u32,
    /// HAGA's first round over the global rotation: from `each` k-means centre in turn, or
    /// from one chosen at `random` (the paper's)
    #[arg(long, value_name = "each|random", default_value = "each",
          value_parser = ["each", "random"])]
    pub haga_first_round: String,
}

impl HagaArgs {
    /// The library's settings.
    pub fn settings(&self) -> haga::estimate::HagaSettings {
        haga::estimate::HagaSettings {
            archive: self.haga_archive as usize,
            each_centre: self.haga_first_round == "each",
        }
    }
}

/// Writes an output file atomically, with the path in the error.
pub fn write_output(path: &Path, bytes: &[u8]) -> Result<()> {
    haga::io::write_atomic(path, bytes).with_context(|| format!("writing {}", path.display()))
}

/// Writes a JSON value, pretty-printed with a final newline, atomically.
pub fn write_json(path: &Path, value: &serde_json::Value) -> Result<()> {
    let text = serde_json::to_string_pretty(value).context("formatting JSON")?;
    write_output(path, format!("{text}\n").as_bytes())
}

/// Appends a line to a `String` (formatting into a `String` cannot fail).
#[macro_export]
macro_rules! outln {
    ($s:expr) => { $s.push('\n') };
    ($s:expr, $($arg:tt)*) => {{
        use std::fmt::Write as _;
        let _ = writeln!($s, $($arg)*);
    }};
}

/// The observations of rendered masks (default observation settings); an error names the
/// frame, after `what` (e.g. the trial and view).
pub fn observe_masks(
    masks: &[image::GrayImage],
    what: &str,
) -> Result<Vec<haga::shape::Observation>> {
    masks
        .iter()
        .enumerate()
        .map(|(k, m)| {
            haga::shape::Observation::from_mask(m, &haga::shape::ObserveParams::default())
                .with_context(|| format!("{what}frame {}", k + 1))
        })
        .collect()
}

/// `n` and its noun, singular for one: `counted(1, "frame", "frames")` is "1 frame".
pub fn counted(n: usize, one: &str, many: &str) -> String {
    format!("{n} {}", if n == 1 { one } else { many })
}

/// Prints a command's result to stdout; a closed pipe (`haga info … | head`) is not an error.
pub fn print_stdout(text: &str) -> Result<()> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|_| out.flush()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => {
            Err(e).context("writing to standard output")
        }
        _ => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::counted;

    #[test]
    fn counted_nouns_are_singular_for_one_only() {
        assert_eq!(counted(1, "frame", "frames"), "1 frame");
        assert_eq!(counted(0, "flip", "flips"), "0 flips");
        assert_eq!(counted(2, "flip", "flips"), "2 flips");
    }
}
