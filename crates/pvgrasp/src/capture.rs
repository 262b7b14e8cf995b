//! Synthetic capture: the acquisition procedure run on a rendered scene, with optional
//! perturbations, written as a `transforms.json` dataset.
//!
//! The perturbations test robustness downstream:
//! - `silhouette_noise` = P: the written masks' borders move by a smooth random displacement of
//!   up to P × the silhouette's bounding-box diagonal (value noise whose features are a tenth of
//!   that diagonal), as a poor segmentation would; the RGB images are not changed.
//! - `pose_noise_deg` = A: each recorded camera orientation is turned by A degrees about a random
//!   axis through its optical centre, as a poor hand-eye calibration would; the images are taken
//!   from the true poses.

use crate::acquisition::{acquire, Acquisition, AcquisitionError, AcquisitionOptions, Imager};
use crate::camera::{Camera, Intrinsics};
use crate::mesh::Mesh;
use crate::render::{render, value_noise_2d, RenderedView, Scene, SceneStyle};
use crate::rng::{mix64, SplitMix64};
use crate::silhouette::{from_mask, Silhouette};
use crate::stations::StationLayout;
use crate::views::{transforms_json, FrameSpec, Transforms};
use image::{GrayImage, Luma, RgbImage};
use nalgebra::{Unit, UnitQuaternion};
use serde_json::{json, Map};
use std::path::Path;

/// Encoding of the written RGB images.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ImageFormat {
    Png,
    /// JPEG at the given quality (1–100).
    Jpeg(u8),
}

/// Parameters of a synthetic capture.
#[derive(Clone, Debug, PartialEq)]
pub struct CaptureOptions {
    /// Image width and height (px).
    pub size: (u32, u32),
    /// Vertical field of view (degrees).
    pub fov_deg: f64,
    /// Seed of the sensor noise and perturbations; the same seed gives the same files.
    pub seed: u64,
    pub silhouette_noise: f64,
    pub pose_noise_deg: f64,
    pub layout: StationLayout,
    pub style: SceneStyle,
    pub format: ImageFormat,
}

impl Default for CaptureOptions {
    fn default() -> Self {
        Self {
            size: (1280, 960),
            fov_deg: 40.0,
            seed: 0,
            silhouette_noise: 0.0,
            pose_noise_deg: 0.0,
            layout: StationLayout::paper13(),
            style: SceneStyle::default(),
            format: ImageFormat::Png,
        }
    }
}

/// A renderer standing in for the robot's camera.
pub struct SyntheticCamera {
    pub scene: Scene,
    pub seed: u64,
}

impl Imager for SyntheticCamera {
    type Shot = RenderedView;
    fn capture(&self, camera: &Camera, shot: u64) -> RenderedView {
        render(&self.scene, camera, mix64(self.seed) ^ shot)
    }
    fn image(shot: &RenderedView) -> &RgbImage {
        &shot.image
    }
}

/// A finished synthetic capture.
pub struct Capture {
    pub options: CaptureOptions,
    /// What the acquisition procedure chose, with the true cameras and rendered views.
    pub acquisition: Acquisition<RenderedView>,
    /// The cameras as recorded (the true ones unless `pose_noise_deg` > 0).
    pub recorded: Vec<Camera>,
    /// The masks as written (exact unless `silhouette_noise` > 0).
    pub masks: Vec<GrayImage>,
}

/// Runs the acquisition procedure on `mesh` (m, resting on the table z = 0) and applies the
/// perturbations of `opts`.
pub fn capture(mesh: &Mesh, opts: &CaptureOptions) -> Result<Capture, AcquisitionError> {
    let intrinsics =
        Intrinsics::from_vertical_fov(opts.size.0, opts.size.1, opts.fov_deg.to_radians());
    let imager = SyntheticCamera {
        scene: Scene::new(mesh, opts.style.clone()),
        seed: opts.seed,
    };
    let mut acq_opts = AcquisitionOptions::new(intrinsics);
    acq_opts.layout = opts.layout.clone();
    let acquisition = acquire(&imager, &acq_opts)?;
    let mut rng = SplitMix64::new(opts.seed ^ 0xC0FF_EE00);
    let recorded = acquisition
        .cameras
        .iter()
        .map(|c| perturb_pose(c, opts.pose_noise_deg.to_radians(), &mut rng))
        .collect();
    let masks = acquisition
        .shots
        .iter()
        .enumerate()
        .map(|(k, s)| {
            noisy_mask(
                &s.mask,
                opts.silhouette_noise,
                opts.seed ^ mix64(k as u64 + 17),
            )
        })
        .collect();
    Ok(Capture {
        options: opts.clone(),
        acquisition,
        recorded,
        masks,
    })
}

/// `camera` turned by `angle` (rad) about a random axis through its optical centre.
fn perturb_pose(camera: &Camera, angle: f64, rng: &mut SplitMix64) -> Camera {
    let axis = Unit::new_normalize(rng.next_unit_vector());
    if angle == 0.0 {
        return *camera;
    }
    let centre = camera.centre();
    let mut out = *camera;
    out.world_to_camera.rotation =
        UnitQuaternion::from_axis_angle(&axis, angle) * camera.world_to_camera.rotation;
    out.world_to_camera.translation.vector = -(out.world_to_camera.rotation * centre);
    out
}

/// `mask` with its border displaced by smooth noise of amplitude `p` × its box diagonal.
fn noisy_mask(mask: &GrayImage, p: f64, seed: u64) -> GrayImage {
    if p <= 0.0 {
        return mask.clone();
    }
    let Ok(s) = from_mask(mask) else {
        return mask.clone();
    };
    let b = s.bbox;
    let diag = (((b.umax - b.umin) as f64).powi(2) + ((b.vmax - b.vmin) as f64).powi(2)).sqrt();
    let amplitude = p * diag;
    let scale = (0.1 * diag).max(4.0);
    let field = crate::silhouette::signed_distance_field(mask);
    let w = mask.width() as usize;
    GrayImage::from_fn(mask.width(), mask.height(), |u, v| {
        let sd = field[v as usize * w + u as usize] as f64;
        let n = amplitude * (2.0 * value_noise_2d(u as f64 / scale, v as f64 / scale, seed) - 1.0);
        Luma([if sd < n { 255 } else { 0 }])
    })
}

impl Capture {
    /// Each recorded camera with the silhouette of its mask as written, as a reconstruction
    /// reads them; the error names the view whose mask holds no usable silhouette.
    pub fn silhouettes(&self) -> Result<Vec<(Camera, Silhouette)>, String> {
        self.recorded
            .iter()
            .zip(&self.masks)
            .enumerate()
            .map(|(k, (c, m))| Ok((*c, from_mask(m).map_err(|e| format!("view {k}: {e}"))?)))
            .collect()
    }

    /// The frames as recorded, with their file names.
    pub fn transforms(&self) -> Transforms {
        let ext = match self.options.format {
            ImageFormat::Png => "png",
            ImageFormat::Jpeg(_) => "jpg",
        };
        let frames = self
            .recorded
            .iter()
            .enumerate()
            .map(|(k, camera)| FrameSpec {
                file_path: format!("images/{k:03}.{ext}"),
                mask_path: Some(format!("masks/{k:03}.png")),
                camera: *camera,
            })
            .collect();
        Transforms {
            frames,
            table_plane: Some([0.0, 0.0, 1.0, 0.0]),
        }
    }

    /// What the acquisition chose, as the `pvgrasp` block of `transforms.json`.
    pub fn metadata(&self) -> Map<String, serde_json::Value> {
        let a = &self.acquisition;
        let o = &self.options;
        let v = json!({"pvgrasp": {
            "generator": "pvgrasp render",
            "acquisition": {
                "centre": [a.centre.x, a.centre.y, a.centre.z],
                "radius": a.radius,
                "widest_height": a.widest_height,
                "attempts": a.attempts,
                "stations": o.layout.to_string(),
            },
            "seed": o.seed,
            "fov_deg": o.fov_deg,
            "silhouette_noise": o.silhouette_noise,
            "pose_noise_deg": o.pose_noise_deg,
        }});
        v.as_object().cloned().expect("an object")
    }

    /// Writes `transforms.json`, `images/` and `masks/` into `dir` (which must exist).
    pub fn write(&self, dir: &Path) -> std::io::Result<()> {
        let t = self.transforms();
        std::fs::create_dir_all(dir.join("images"))?;
        std::fs::create_dir_all(dir.join("masks"))?;
        let io = |e: image::ImageError| std::io::Error::other(e.to_string());
        for ((f, shot), mask) in t
            .frames
            .iter()
            .zip(&self.acquisition.shots)
            .zip(&self.masks)
        {
            let path = dir.join(&f.file_path);
            let file = std::io::BufWriter::new(std::fs::File::create(&path)?);
            match self.options.format {
                ImageFormat::Png => shot.image.write_with_encoder(fast_png(file)).map_err(io)?,
                ImageFormat::Jpeg(q) => shot
                    .image
                    .write_with_encoder(image::codecs::jpeg::JpegEncoder::new_with_quality(file, q))
                    .map_err(io)?,
            }
            let mpath = dir.join(f.mask_path.as_ref().expect("written with masks"));
            let mfile = std::io::BufWriter::new(std::fs::File::create(&mpath)?);
            mask.write_with_encoder(fast_png(mfile)).map_err(io)?;
        }
        let json = serde_json::to_string_pretty(&transforms_json(&t, self.metadata()))?;
        std::fs::write(dir.join("transforms.json"), json)
    }
}

/// A PNG encoder tuned for speed (fast compression, adaptive filtering).
pub fn fast_png<W: std::io::Write>(w: W) -> image::codecs::png::PngEncoder<W> {
    image::codecs::png::PngEncoder::new_with_quality(
        w,
        image::codecs::png::CompressionType::Fast,
        image::codecs::png::FilterType::Adaptive,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::Intrinsics;
    use crate::Vec3;

    #[test]
    fn pose_noise_turns_each_camera_by_the_angle_about_its_centre() {
        let i = Intrinsics::from_vertical_fov(320, 240, 0.7);
        let cam = Camera::look_at(i, Vec3::new(0.2, -0.1, 0.15), Vec3::zeros());
        let mut rng = SplitMix64::new(1);
        for _ in 0..20 {
            let p = perturb_pose(&cam, 0.5f64.to_radians(), &mut rng);
            let angle = p
                .world_to_camera
                .rotation
                .angle_to(&cam.world_to_camera.rotation);
            assert!((angle - 0.5f64.to_radians()).abs() < 1e-9);
            assert!((p.centre() - cam.centre()).norm() < 1e-12);
        }
    }

    #[test]
    fn silhouette_noise_moves_the_border_by_at_most_its_amplitude() {
        let mut mask = GrayImage::new(200, 160);
        for (u, v, p) in mask.enumerate_pixels_mut() {
            let (x, y) = (u as f64 - 100.0, v as f64 - 80.0);
            if x * x / 3600.0 + y * y / 1600.0 < 1.0 {
                p.0[0] = 255;
            }
        }
        let noisy = noisy_mask(&mask, 0.02, 3);
        assert_ne!(noisy, mask);
        let s = from_mask(&mask).unwrap();
        let b = s.bbox;
        let diag = (((b.umax - b.umin) as f64).powi(2) + ((b.vmax - b.vmin) as f64).powi(2)).sqrt();
        use imageproc::distance_transform::euclidean_squared_distance_transform as edt;
        let to_object = edt(&mask);
        let inverse = GrayImage::from_fn(200, 160, |u, v| Luma([255 - mask.get_pixel(u, v).0[0]]));
        let to_background = edt(&inverse);
        for (u, v, p) in noisy.enumerate_pixels() {
            if p.0[0] != mask.get_pixel(u, v).0[0] {
                let d = to_object.get_pixel(u, v).0[0]
                    .max(to_background.get_pixel(u, v).0[0])
                    .sqrt();
                assert!(d <= 0.02 * diag + 1.5, "pixel ({u}, {v}) moved {d} px");
            }
        }
    }
}
