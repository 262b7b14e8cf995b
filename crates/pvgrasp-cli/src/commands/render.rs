//! `pvgrasp render MESH --out DIR`: synthetic posed views of a mesh.

use super::{mesh_argument, parse_size};
use crate::output::Staged;
use anyhow::{bail, Context, Result};
use pvgrasp::capture::{capture, CaptureOptions, ImageFormat};
use pvgrasp::stations::StationLayout;
use std::path::PathBuf;

#[derive(clap::Args, Clone)]
pub struct Args {
    /// Mesh file (OBJ, STL or PLY, metres, +z up, resting on z = 0) or `builtin:NAME`
    /// (teddy, bottle, sphere, box, cylinder, ellipsoid).
    pub mesh: String,
    /// Output folder: transforms.json, images/, masks/.
    #[arg(long)]
    pub out: PathBuf,
    #[command(flatten)]
    pub capture: CaptureArgs,
}

/// The options of a synthetic capture, shared by `render`, `run`, `demo` and `eval`.
#[derive(clap::Args, Clone)]
pub struct CaptureArgs {
    /// Camera stations: `paper13` or a layout such as `top+ring:8@45+ring:8@15/22.5`
    /// [default: paper13, or `run`'s configuration].
    #[arg(long)]
    pub stations: Option<String>,
    /// Image size in pixels, WIDTHxHEIGHT.
    #[arg(long, default_value = "1280x960", value_parser = parse_size)]
    pub size: (u32, u32),
    /// Vertical field of view of the camera (degrees).
    #[arg(long, default_value_t = 40.0)]
    pub fov_deg: f64,
    /// Seed of the sensor noise and perturbations (same seed, same files).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Displace the written masks' borders by up to this fraction of the silhouette's diagonal.
    #[arg(long, default_value_t = 0.0)]
    pub silhouette_noise: f64,
    /// Turn each recorded camera pose by this angle about a random axis (degrees).
    #[arg(long, default_value_t = 0.0)]
    pub pose_noise_deg: f64,
    /// Image encoding: png or jpg.
    #[arg(long, default_value = "png")]
    pub image_format: String,
    /// JPEG quality (1-100) with --image-format jpg.
    #[arg(long, default_value_t = 90)]
    pub jpeg_quality: u8,
    /// The object's albedo as R,G,B in [0, 1].
    #[arg(long, default_value = "0.62,0.42,0.24")]
    pub object_color: String,
    /// Paint about this fraction of the object with patches of a colour close to the table's.
    #[arg(long, default_value_t = 0.0)]
    pub patches: f64,
}

impl CaptureArgs {
    /// The library's options, validated.
    pub fn options(&self) -> Result<CaptureOptions> {
        let layout: StationLayout = self.stations.as_deref().unwrap_or("paper13").parse()?;
        if !(self.fov_deg > 5.0 && self.fov_deg < 150.0) {
            bail!(
                "--fov-deg {} must lie between 5 and 150 degrees",
                self.fov_deg
            );
        }
        if !(0.0..=0.2).contains(&self.silhouette_noise) {
            bail!(
                "--silhouette-noise {} must lie between 0 and 0.2",
                self.silhouette_noise
            );
        }
        if !(0.0..=20.0).contains(&self.pose_noise_deg) {
            bail!(
                "--pose-noise-deg {} must lie between 0 and 20",
                self.pose_noise_deg
            );
        }
        if !(0.0..=0.8).contains(&self.patches) {
            bail!("--patches {} must lie between 0 and 0.8", self.patches);
        }
        let format = match self.image_format.as_str() {
            "png" => ImageFormat::Png,
            "jpg" | "jpeg" if (1..=100).contains(&self.jpeg_quality) => {
                ImageFormat::Jpeg(self.jpeg_quality)
            }
            "jpg" | "jpeg" => bail!(
                "--jpeg-quality {} must lie between 1 and 100",
                self.jpeg_quality
            ),
            other => bail!("--image-format {other:?}: expected png or jpg"),
        };
        let rgb: Vec<f32> = self
            .object_color
            .split(',')
            .map(|c| c.trim().parse::<f32>())
            .collect::<Result<_, _>>()
            .ok()
            .filter(|v: &Vec<f32>| v.len() == 3 && v.iter().all(|c| (0.0..=1.0).contains(c)))
            .with_context(|| {
                format!(
                    "--object-color {:?}: expected R,G,B in [0, 1]",
                    self.object_color
                )
            })?;
        let mut opts = CaptureOptions {
            size: self.size,
            fov_deg: self.fov_deg,
            seed: self.seed,
            silhouette_noise: self.silhouette_noise,
            pose_noise_deg: self.pose_noise_deg,
            layout,
            format,
            ..Default::default()
        };
        opts.style.object_albedo = [rgb[0], rgb[1], rgb[2]];
        opts.style.patches = self.patches;
        Ok(opts)
    }
}

pub fn run(args: Args) -> Result<()> {
    let opts = args.capture.options()?;
    let (name, mesh) = mesh_argument(&args.mesh)?;
    let staged = Staged::new(&args.out)?;
    let t0 = std::time::Instant::now();
    let cap =
        capture(&mesh, &opts).with_context(|| format!("{}: acquisition failed", args.mesh))?;
    cap.write(staged.path())
        .with_context(|| format!("{}: cannot write the views", args.out.display()))?;
    staged.commit()?;
    let a = &cap.acquisition;
    crate::output::status(format_args!(
        "rendered {} views of {name} to {} in {:.2} s (P = [{:.4}, {:.4}, {:.4}] m, r = {:.3} m, {} attempt(s))",
        a.cameras.len(),
        args.out.display(),
        t0.elapsed().as_secs_f64(),
        a.centre.x,
        a.centre.y,
        a.centre.z,
        a.radius,
        a.attempts
    ));
    Ok(())
}
