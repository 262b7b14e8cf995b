//! `pvgrasp segment VIEWS --out DIR`: silhouettes and bounding boxes of posed views.

use super::write_json;
use crate::output::Staged;
use anyhow::{Context, Result};
use pvgrasp::silhouette::{self, SegmentOptions, Silhouette};
use pvgrasp::views::{self, LoadOptions, Views};
use rayon::prelude::*;
use std::path::{Path, PathBuf};

/// The posed views a command reads, and where their silhouettes come from.
#[derive(clap::Args)]
pub struct ViewsArgs {
    /// A transforms.json, or the folder holding one.
    pub views: PathBuf,
    /// Use each frame's mask_path as the silhouette instead of segmenting the image.
    #[arg(long)]
    pub use_masks: bool,
}

impl ViewsArgs {
    /// Reads the views; with `--use-masks` their masks instead of their images.
    pub fn load(&self) -> Result<Views> {
        Ok(views::load(
            &self.views,
            LoadOptions {
                masks: self.use_masks,
                masks_only: self.use_masks,
            },
        )?)
    }
}

#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub input: ViewsArgs,
    /// Output folder: masks/NNN.png and boxes.json.
    #[arg(long)]
    pub out: PathBuf,
}

/// The silhouettes of every frame, in frame order; the first failure names its frame.
pub fn silhouettes(views: &Views, use_masks: bool) -> Result<Vec<Silhouette>> {
    let opts = SegmentOptions::default();
    let results: Vec<_> = views
        .frames
        .par_iter()
        .map(|f| match (&f.mask, &f.image) {
            (Some(m), _) if use_masks => silhouette::from_mask(m),
            (_, Some(image)) => silhouette::segment(image, &opts),
            (Some(m), None) => silhouette::from_mask(m),
            (None, None) => unreachable!("a frame has its image or its mask"),
        })
        .collect();
    results
        .into_iter()
        .enumerate()
        .map(|(i, r)| {
            r.with_context(|| {
                format!(
                    "{}: frame {i} ({})",
                    views.source.display(),
                    views.frames[i].spec.file_path
                )
            })
        })
        .collect()
}

/// Writes `DIR/masks/NNN.png` and `DIR/boxes.json` ([umin, vmin, umax, vmax] per frame).
pub fn write_silhouettes(dir: &Path, sils: &[Silhouette]) -> Result<()> {
    std::fs::create_dir_all(dir.join("masks")).context("cannot create masks/")?;
    for (i, s) in sils.iter().enumerate() {
        let p = dir.join(format!("masks/{i:03}.png"));
        let f = std::io::BufWriter::new(
            std::fs::File::create(&p).with_context(|| format!("{}", p.display()))?,
        );
        s.mask
            .write_with_encoder(pvgrasp::capture::fast_png(f))
            .with_context(|| format!("{}: cannot write", p.display()))?;
    }
    let boxes: Vec<[u32; 4]> = sils.iter().map(|s| s.bbox.to_array()).collect();
    write_json(&dir.join("boxes.json"), &serde_json::json!(boxes))
}

pub fn run(args: Args) -> Result<()> {
    let t0 = std::time::Instant::now();
    let views = args.input.load()?;
    let t1 = std::time::Instant::now();
    let sils = silhouettes(&views, args.input.use_masks)?;
    let t2 = std::time::Instant::now();
    let staged = Staged::new(&args.out)?;
    write_silhouettes(staged.path(), &sils)?;
    staged.commit()?;
    crate::output::status(format_args!(
        "segmented {} frames into {} (load {:.0} ms, segment {:.0} ms)",
        sils.len(),
        args.out.display(),
        (t1 - t0).as_secs_f64() * 1e3,
        (t2 - t1).as_secs_f64() * 1e3
    ));
    Ok(())
}
