//! The acquisition procedure of §III: detect the object, centre the camera sphere on it, and
//! take the views from the stations.
//!
//! As the robot would, with only the images it takes:
//! 1. From a home pose straight above the workspace origin (`home_height` above the table,
//!    optical axis perpendicular to the table), detect the object by blob analysis (the
//!    silhouette's largest component) and estimate its centroid on the table: the ray through
//!    the blob's centroid, cut with the table plane.
//! 2. Move the camera over that point, keeping the optical axis perpendicular to the table
//!    (§III: "the camera is moved until the optical axis intercepts the estimated centroid P"),
//!    and take a second top view lower down. The blob's apparent size s grows as 1/(h − z) with
//!    the camera height h, so two heights give the height z_w of the object's widest section:
//!    z_w = (s₂h₂ − s₁h₁)/(s₂ − s₁). P is placed at that height over the refined centroid.
//! 3. Choose the sphere radius r so that a sphere of radius R (the blob's half-diagonal on the
//!    table plane, and z_w above it) about P fits the narrower field of view with a 15 % margin.
//! 4. Take the views from every station on the sphere. If any silhouette comes within
//!    `min_margin_px` of the image border, the object is not safely in view: enlarge r by 25 %
//!    and take the views again (up to `max_attempts` times).

use crate::camera::{Camera, Intrinsics};
use crate::silhouette::{segment, SegmentOptions, Silhouette, SilhouetteError};
use crate::stations::StationLayout;
use crate::Vec3;
use image::RgbImage;
use rayon::prelude::*;

/// A camera that can be placed at a pose and take a picture: the robot arm with its camera,
/// or a renderer.
pub trait Imager: Sync {
    /// What a capture yields (at least an RGB image).
    type Shot: Send + Sync;
    /// Takes a picture from `camera`; `shot` numbers the pictures of one acquisition.
    fn capture(&self, camera: &Camera, shot: u64) -> Self::Shot;
    /// The RGB image of a shot.
    fn image(shot: &Self::Shot) -> &RgbImage;
}

/// Parameters of the procedure.
#[derive(Clone, Debug, PartialEq)]
pub struct AcquisitionOptions {
    pub intrinsics: Intrinsics,
    pub layout: StationLayout,
    /// Height of the home pose above the table (m).
    pub home_height: f64,
    /// Smallest distance from a silhouette to the image border (px).
    pub min_margin_px: u32,
    /// How many times the stations may be visited.
    pub max_attempts: u32,
    pub segment: SegmentOptions,
}

impl AcquisitionOptions {
    /// The paper's layout (13 views) with `intrinsics` and default settings.
    pub fn new(intrinsics: Intrinsics) -> Self {
        Self {
            intrinsics,
            layout: StationLayout::paper13(),
            home_height: 0.6,
            min_margin_px: 16,
            max_attempts: 6,
            segment: SegmentOptions::default(),
        }
    }
}

/// What the procedure chose and took.
#[derive(Clone, Debug)]
pub struct Acquisition<S> {
    /// The estimated centroid P (m), centre of the camera sphere.
    pub centre: Vec3,
    /// The sphere radius r (m).
    pub radius: f64,
    /// The estimated height of the object's widest section (m).
    pub widest_height: f64,
    /// One camera per station, in layout order.
    pub cameras: Vec<Camera>,
    /// The shots taken from `cameras`.
    pub shots: Vec<S>,
    /// The silhouettes the procedure found in the shots.
    pub silhouettes: Vec<Silhouette>,
    /// How many times the stations were visited.
    pub attempts: u32,
}

/// Why the procedure could not take the views.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AcquisitionError {
    #[error("no object detected in the top-down view from {height} m: {source}")]
    NotDetected {
        height: f64,
        source: SilhouetteError,
    },
    #[error("station view {frame} on the sphere of radius {radius:.3} m: {source}")]
    Station {
        frame: usize,
        radius: f64,
        source: SilhouetteError,
    },
    #[error("the object did not fit every view after {0} enlargements of the camera sphere")]
    DoesNotFit(u32),
}

fn top_view(intrinsics: Intrinsics, xy: [f64; 2], height: f64) -> Camera {
    Camera::look_at(
        intrinsics,
        Vec3::new(xy[0], xy[1], height),
        Vec3::new(xy[0], xy[1], 0.0),
    )
}

/// The mean pixel centre of the silhouette's object pixels.
fn blob_centroid(s: &Silhouette) -> (f64, f64) {
    let (mut su, mut sv) = (0.0, 0.0);
    for (u, v, p) in s.mask.enumerate_pixels() {
        if p.0[0] == 255 {
            su += u as f64 + 0.5;
            sv += v as f64 + 0.5;
        }
    }
    (su / s.area as f64, sv / s.area as f64)
}

/// Where the ray through pixel (u, v) of `camera` meets the horizontal plane z = `z`.
fn on_plane(camera: &Camera, (u, v): (f64, f64), z: f64) -> Option<Vec3> {
    let ray = camera.pixel_ray(u, v)?;
    if ray.direction.z.abs() < 1e-9 {
        return None;
    }
    let t = (z - ray.origin.z) / ray.direction.z;
    (t > 0.0).then(|| ray.origin + t * ray.direction)
}

/// Runs the procedure with `imager` (see the module documentation).
pub fn acquire<I: Imager>(
    imager: &I,
    opts: &AcquisitionOptions,
) -> Result<Acquisition<I::Shot>, AcquisitionError> {
    let intr = opts.intrinsics;
    let mut shot_no = 1_000_000u64;
    let mut look = |camera: &Camera, height: f64| {
        shot_no += 1;
        let shot = imager.capture(camera, shot_no);
        segment(I::image(&shot), &opts.segment)
            .map_err(|source| AcquisitionError::NotDetected { height, source })
    };
    let (h0, h1) = (opts.home_height, 0.7 * opts.home_height);
    let home = top_view(intr, [0.0, 0.0], h0);
    let s = look(&home, h0)?;
    let p = on_plane(&home, blob_centroid(&s), 0.0).unwrap_or_else(Vec3::zeros);
    let cam_a = top_view(intr, [p.x, p.y], h0);
    let sa = look(&cam_a, h0)?;
    let p = on_plane(&cam_a, blob_centroid(&sa), 0.0).unwrap_or(p);
    let cam_b = top_view(intr, [p.x, p.y], h1);
    let sb = look(&cam_b, h1)?;
    let (size_a, size_b) = ((sa.area as f64).sqrt(), (sb.area as f64).sqrt());
    let widest = if size_b > size_a * 1.0001 {
        ((size_b * h1 - size_a * h0) / (size_b - size_a)).clamp(0.0, 0.5 * h1)
    } else {
        0.0
    };
    let c = on_plane(&cam_b, blob_centroid(&sb), widest).unwrap_or(p);
    let depth = h1 - widest;
    let bw = (sb.bbox.umax - sb.bbox.umin + 1) as f64 * depth / intr.fx;
    let bh = (sb.bbox.vmax - sb.bbox.vmin + 1) as f64 * depth / intr.fy;
    let half_diagonal = 0.5 * (bw * bw + bh * bh).sqrt();
    let centre = Vec3::new(c.x, c.y, widest);
    let bounding = (half_diagonal.powi(2) + widest.powi(2)).sqrt();
    let half_fov = (0.5 * intr.height as f64 / intr.fy)
        .atan()
        .min((0.5 * intr.width as f64 / intr.fx).atan());
    let mut radius = (1.15 * bounding / half_fov.sin()).max(2.0 * bounding);
    for attempt in 1..=opts.max_attempts {
        let cameras = opts.layout.cameras(intr, centre, radius);
        let shots: Vec<I::Shot> = cameras
            .par_iter()
            .enumerate()
            .map(|(k, cam)| imager.capture(cam, k as u64))
            .collect();
        let silhouettes: Vec<Result<Silhouette, SilhouetteError>> = shots
            .par_iter()
            .map(|s| segment(I::image(s), &opts.segment))
            .collect();
        let mut fits = true;
        for (frame, s) in silhouettes.iter().enumerate() {
            match s {
                Ok(s) if s.bbox.margin(intr.width, intr.height) >= opts.min_margin_px => {}
                Ok(_) | Err(SilhouetteError::TouchesBorder(_)) => fits = false,
                Err(e) => {
                    return Err(AcquisitionError::Station {
                        frame,
                        radius,
                        source: e.clone(),
                    })
                }
            }
        }
        if fits {
            let silhouettes = silhouettes
                .into_iter()
                .map(|s| s.expect("checked"))
                .collect();
            return Ok(Acquisition {
                centre,
                radius,
                widest_height: widest,
                cameras,
                shots,
                silhouettes,
                attempts: attempt,
            });
        }
        radius *= 1.25;
    }
    Err(AcquisitionError::DoesNotFit(opts.max_attempts))
}
