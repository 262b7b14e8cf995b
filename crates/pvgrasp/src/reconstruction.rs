//! Reconstruction (§III-B, §IV): from posed silhouettes to the closed surface of the object.
//!
//! Preshaping gives the ellipsoid, the silhouettes give the visual hull, and the membrane laid
//! on the ellipsoid shrinks onto the hull. The final surface's enclosed volume and volume
//! centroid are the object's volume and centre-of-mass estimate c_m (uniform density).

use crate::camera::Camera;
use crate::membrane::{Membrane, MembraneParams, Outcome};
use crate::mesh::{measure, Mesh};
use crate::preshape::{preshape, Preshape, PreshapeError};
use crate::silhouette::Silhouette;
use crate::visual_hull::VisualHull;
use crate::Vec3;
use std::time::Instant;

/// Parameters of the reconstruction. (As a configuration table, without `membrane`: that is
/// a table of its own.)
#[derive(Clone, Debug, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct ReconstructionOptions {
    #[serde(skip)]
    pub membrane: MembraneParams,
    /// How much the preshape ellipsoid is enlarged beyond the farthest vertex of P (fraction).
    pub ellipsoid_margin: f64,
}

impl Default for ReconstructionOptions {
    fn default() -> Self {
        Self {
            membrane: MembraneParams::default(),
            ellipsoid_margin: 0.05,
        }
    }
}

/// The reconstructed object.
pub struct Reconstruction {
    pub preshape: Preshape,
    pub membrane: Membrane,
    pub outcome: Outcome,
    /// The final closed surface (m).
    pub surface: Mesh,
    /// Enclosed volume (m³).
    pub volume: f64,
    /// Volume centroid c_m (m).
    pub center_of_mass: Vec3,
    /// Largest distance from c_m to a surface point (m).
    pub max_radius: f64,
    /// Wall time of preshaping, of building the hull and of the membrane's evolution (ms).
    pub timing_ms: [f64; 3],
}

/// Something that follows a reconstruction as it runs: the grasp planner of §V.
pub trait Observer {
    /// Called once, with the preshape and the membrane on its ellipsoid, before the first step.
    fn start(&mut self, preshape: &Preshape, membrane: &Membrane);
    /// Called after every membrane step; false stops the membrane there (a cancelled run).
    fn step(&mut self, membrane: &Membrane) -> bool;
}

/// An [`Observer`] that only watches the steps.
struct Steps<F>(F);

impl<F: FnMut(&Membrane)> Observer for Steps<F> {
    fn start(&mut self, _: &Preshape, _: &Membrane) {}
    fn step(&mut self, membrane: &Membrane) -> bool {
        (self.0)(membrane);
        true
    }
}

/// Reconstructs the object seen in `views` (camera and silhouette per view), above
/// `table_plane` when given; `on_step` sees the membrane after every step.
pub fn reconstruct(
    views: &[(Camera, Silhouette)],
    table_plane: Option<[f64; 4]>,
    opts: &ReconstructionOptions,
    on_step: impl FnMut(&Membrane),
) -> Result<Reconstruction, PreshapeError> {
    reconstruct_observed(views, table_plane, opts, &mut Steps(on_step))
}

/// [`reconstruct`], with `observer` told of the start and of every step.
pub fn reconstruct_observed(
    views: &[(Camera, Silhouette)],
    table_plane: Option<[f64; 4]>,
    opts: &ReconstructionOptions,
    observer: &mut impl Observer,
) -> Result<Reconstruction, PreshapeError> {
    let t0 = Instant::now();
    let boxes: Vec<_> = views.iter().map(|(c, s)| (*c, s.bbox)).collect();
    let pre = preshape(&boxes, table_plane, opts.ellipsoid_margin)?;
    let t1 = Instant::now();
    let hull = VisualHull::from_silhouettes(views, table_plane);
    let t2 = Instant::now();
    let mut membrane = Membrane::on_ellipsoid(&pre.ellipsoid, opts.membrane.clone());
    observer.start(&pre, &membrane);
    let outcome = membrane.run_while(&hull, |m| observer.step(m));
    let t3 = Instant::now();
    let surface = membrane.mesh();
    let (volume, center_of_mass) =
        measure::closed_surface_volume_centroid(&surface, 0..surface.triangles.len());
    let max_radius = surface
        .vertices
        .iter()
        .map(|v| (v - center_of_mass).norm())
        .fold(0.0, f64::max);
    let ms = |a: Instant, b: Instant| (b - a).as_secs_f64() * 1e3;
    Ok(Reconstruction {
        preshape: pre,
        membrane,
        outcome,
        surface,
        volume,
        center_of_mass,
        max_radius,
        timing_ms: [ms(t0, t1), ms(t1, t2), ms(t2, t3)],
    })
}
