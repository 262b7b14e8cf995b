//! Grasp quality (§VII-C): the three classic measures the paper compares its local result with,
//! exactly as INTERFACE.md defines them.
//!
//! With c the object's centre of mass (m), ρ its largest radius from c (m, the torque scale),
//! contact positions p_i (m) and outward unit normals n_i:
//! - the frictionless grasp matrix G (6 × n_f), column i = [−n_i ; (p_i − c) × (−n_i) / ρ];
//! - Q1 = its smallest singular value (Li and Sastry's max-min singular value);
//! - Q2 = the product of its singular values, sqrt(det(GᵀG)) (the volume of the wrench
//!   ellipsoid up to a constant); with more than 6 contacts both use the 6 singular values
//!   padded with zeros, so both are 0;
//! - Q3 = Ferrari and Canny's ε of the L1 grasp wrench space: each friction cone of
//!   coefficient μ linearised by m edges f_ij = −n_i + μ (cos(2πj/m) t1_i + sin(2πj/m) t2_i),
//!   t1_i = normalise(n_i × e) with e the world axis least aligned with n_i (x, y, z first on
//!   ties), t2_i = n_i × t1_i; the wrenches w_ij = [f_ij ; (p_i − c) × f_ij / ρ]; Q3 is the
//!   distance from the origin to the nearest facet of their 6-D convex hull ([`hull`]) when the
//!   origin is inside it by more than 1e-12, else 0 (also when they span fewer than 6
//!   dimensions).
//!
//! Because the cone edges are laid out from the world axes, Q3 is unchanged by translations
//! and by rotations that permute the axes (with signs), not by every rotation; Q1 and Q2 are
//! unchanged by every rigid motion.

mod gram;
pub mod hull;
mod memo;
mod support;
pub use memo::EpsilonMemo;
use support::dot6;
pub use support::{ContactSupport, Cuts};

use crate::rng::SplitMix64;
use crate::Vec3;
use nalgebra::DMatrix;

/// The friction model of Q3.
#[derive(Clone, Copy, Debug, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct QualityOptions {
    /// μ, the Coulomb friction coefficient (≥ 0).
    pub mu: f64,
    /// m, the edges of each linearised friction cone (≥ 3).
    pub cone_edges: usize,
}

impl Default for QualityOptions {
    fn default() -> Self {
        Self {
            mu: 0.5,
            cone_edges: 8,
        }
    }
}

/// Q1, Q2 and Q3 of a grasp (dimensionless: forces in units of the contact force, torques
/// divided by ρ).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Quality {
    pub q1: f64,
    pub q2: f64,
    pub q3: f64,
}

/// One of the three measures (which the global search maximises, or the planner's ascent
/// climbs).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Measure {
    Q1,
    Q2,
    Q3,
}

impl Measure {
    pub const ALL: [Measure; 3] = [Measure::Q1, Measure::Q2, Measure::Q3];

    pub fn name(&self) -> &'static str {
        match self {
            Measure::Q1 => "q1",
            Measure::Q2 => "q2",
            Measure::Q3 => "q3",
        }
    }

    /// This measure's value in `q`.
    pub fn of(&self, q: &Quality) -> f64 {
        match self {
            Measure::Q1 => q.q1,
            Measure::Q2 => q.q2,
            Measure::Q3 => q.q3,
        }
    }
}

impl Measure {
    /// This measure of the grasp with contacts at `positions` (m) and outward normals
    /// `normals` about `center` (m), torques scaled by `radius` = ρ (m); `None` where it is
    /// undefined. Q1 and Q2 skip the cone wrenches, Q3 the singular values.
    pub fn evaluate(
        &self,
        positions: &[Vec3],
        normals: &[Vec3],
        center: &Vec3,
        radius: f64,
        opts: &QualityOptions,
    ) -> Option<f64> {
        match self {
            Measure::Q1 | Measure::Q2 => {
                self.frictionless_above(positions, normals, center, radius, f64::NEG_INFINITY)
            }
            Measure::Q3 => cone_wrenches(positions, normals, center, radius, opts)
                .ok()
                .map(|w| epsilon(&w)),
        }
    }

    /// Q1 or Q2 as `evaluate`, or −∞ where it is certainly at or below `least` (the same
    /// decision as the value's, `gram`): a climb's trials measured only to keep those above the
    /// current value, without the singular values of those that are not. `None` for Q3, whose
    /// hull has a floor of its own (`epsilon_above`).
    pub fn frictionless_above(
        &self,
        positions: &[Vec3],
        normals: &[Vec3],
        center: &Vec3,
        radius: f64,
        least: f64,
    ) -> Option<f64> {
        let q1 = match self {
            Measure::Q1 => true,
            Measure::Q2 => false,
            Measure::Q3 => return None,
        };
        let c = Contacts::new(positions, normals, center, radius).ok()?;
        if gram::at_most(&c, q1, least) {
            return Some(f64::NEG_INFINITY);
        }
        let (q1_value, q2_value) = frictionless_of(&c);
        Some(if q1 { q1_value } else { q2_value })
    }
}

/// A grasp the measures are not defined for.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum QualityError {
    #[error("the grasp has no contacts")]
    NoContacts,
    #[error("{contacts} contacts but {normals} normals")]
    Mismatch { contacts: usize, normals: usize },
    #[error("contact {0}: a position or normal that is not finite")]
    NotFinite(usize),
    #[error("contact {0}: the normal has zero length")]
    ZeroNormal(usize),
    #[error("the centre of mass is not finite or the radius ρ = {0} is not positive")]
    BadObject(f64),
    #[error("μ = {0} must be finite and ≥ 0")]
    BadFriction(f64),
    #[error("{0} cone edges: at least 3 are needed")]
    TooFewEdges(usize),
}

/// A grasp's contacts prepared for the measures: unit normals, checked.
struct Contacts<'a> {
    positions: &'a [Vec3],
    normals: Vec<Vec3>,
    center: Vec3,
    radius: f64,
}

impl<'a> Contacts<'a> {
    fn new(
        positions: &'a [Vec3],
        normals: &[Vec3],
        center: &Vec3,
        radius: f64,
    ) -> Result<Self, QualityError> {
        if positions.is_empty() {
            return Err(QualityError::NoContacts);
        }
        if positions.len() != normals.len() {
            return Err(QualityError::Mismatch {
                contacts: positions.len(),
                normals: normals.len(),
            });
        }
        if !(center.iter().all(|v| v.is_finite()) && radius.is_finite() && radius > 0.0) {
            return Err(QualityError::BadObject(radius));
        }
        let mut unit = Vec::with_capacity(normals.len());
        for (i, (p, n)) in positions.iter().zip(normals).enumerate() {
            if !(p.iter().chain(n.iter()).all(|v| v.is_finite())) {
                return Err(QualityError::NotFinite(i));
            }
            unit.push(n.try_normalize(1e-12).ok_or(QualityError::ZeroNormal(i))?);
        }
        Ok(Self {
            positions,
            normals: unit,
            center: *center,
            radius,
        })
    }

    /// The wrench [f ; (p_i − c) × f / ρ] of force `f` (N per unit of contact force) at contact
    /// `i`.
    fn wrench(&self, i: usize, f: &Vec3) -> [f64; 6] {
        let torque = (self.positions[i] - self.center).cross(f) / self.radius;
        [f.x, f.y, f.z, torque.x, torque.y, torque.z]
    }

    /// Column i of the frictionless grasp matrix G: the wrench of a unit force along −n_i.
    fn frictionless_column(&self, i: usize) -> [f64; 6] {
        self.wrench(i, &(-self.normals[i]))
    }
}

/// The frictionless grasp matrix G (6 × n_f; see the module docs) of contacts at `positions`
/// (m) with outward normals `normals` (normalised here), about the centre of mass `center` (m)
/// with torque scale `radius` = ρ (m).
pub fn grasp_matrix(
    positions: &[Vec3],
    normals: &[Vec3],
    center: &Vec3,
    radius: f64,
) -> Result<DMatrix<f64>, QualityError> {
    let c = Contacts::new(positions, normals, center, radius)?;
    Ok(matrix_of(&c))
}

fn matrix_of(c: &Contacts) -> DMatrix<f64> {
    let n = c.normals.len();
    // column-major: column i is contact i's
    DMatrix::from_iterator(6, n, (0..n).flat_map(|i| c.frictionless_column(i)))
}

/// The wrenches w_ij of the linearised friction cones (see the module docs), contact by contact.
pub fn cone_wrenches(
    positions: &[Vec3],
    normals: &[Vec3],
    center: &Vec3,
    radius: f64,
    opts: &QualityOptions,
) -> Result<Vec<[f64; 6]>, QualityError> {
    let c = Contacts::new(positions, normals, center, radius)?;
    check_options(opts)?;
    Ok(wrenches_of(&c, opts))
}

fn check_options(opts: &QualityOptions) -> Result<(), QualityError> {
    if !(opts.mu.is_finite() && opts.mu >= 0.0) {
        return Err(QualityError::BadFriction(opts.mu));
    }
    if opts.cone_edges < 3 {
        return Err(QualityError::TooFewEdges(opts.cone_edges));
    }
    Ok(())
}

fn wrenches_of(c: &Contacts, opts: &QualityOptions) -> Vec<[f64; 6]> {
    let m = opts.cone_edges;
    let mut out = Vec::with_capacity(c.normals.len() * m);
    for (i, n) in c.normals.iter().enumerate() {
        let (t1, t2) = tangents(n);
        for j in 0..m {
            let a = std::f64::consts::TAU * j as f64 / m as f64;
            let f = -n + (t1 * a.cos() + t2 * a.sin()) * opts.mu;
            out.push(c.wrench(i, &f));
        }
    }
    out
}

/// t1 = normalise(n × e), e the world axis with the smallest |n · e| (x, y, z first on ties),
/// and t2 = n × t1.
pub fn tangents(n: &Vec3) -> (Vec3, Vec3) {
    let axes = [Vec3::x(), Vec3::y(), Vec3::z()];
    let mut e = axes[0];
    for a in &axes[1..] {
        if n.dot(a).abs() < n.dot(&e).abs() {
            e = *a;
        }
    }
    let t1 = n.cross(&e).normalize();
    (t1, n.cross(&t1))
}

/// Q3 of `wrenches`: the distance from the origin to the nearest facet of their convex hull
/// when the origin is inside by more than 1e-12, else 0.
pub fn epsilon(wrenches: &[[f64; 6]]) -> f64 {
    signed_epsilon(wrenches).map_or(0.0, epsilon_of_signed)
}

/// Q3 from a signed ε (`signed_epsilon`): itself when the origin is inside the hull by more
/// than 1e-12, else 0.
pub fn epsilon_of_signed(signed: f64) -> f64 {
    if signed > 1e-12 {
        signed
    } else {
        0.0
    }
}

/// The smallest offset of a facet of the wrenches' hull: ε when the origin is inside, and when
/// it is outside minus how far it lies beyond the farthest facet plane it is outside of — a
/// measure that goes on falling the farther a grasp is from force closure (Q3 is 0 for all of
/// them). `None` when the wrenches span fewer than 6 dimensions.
pub fn signed_epsilon(wrenches: &[[f64; 6]]) -> Option<f64> {
    epsilon_above(wrenches, f64::NEG_INFINITY)
}

/// `signed_epsilon` when it is above `floor`; `None` when it is not (or the wrenches span fewer
/// than 6 dimensions). Where the origin is inside the hull, the hull is built only as far as
/// shows its least offset, or one at or below the floor (`hull::least_offset_above`): most of
/// its facets are never made.
pub fn epsilon_above(wrenches: &[[f64; 6]], floor: f64) -> Option<f64> {
    hull::least_offset_above(wrenches, floor).ok()?.offset()
}

/// Q1, Q2 and Q3 of the grasp with contacts at `positions` (m) and outward normals `normals`,
/// about the centre of mass `center` (m), torques scaled by `radius` = ρ (m).
pub fn grasp_quality(
    positions: &[Vec3],
    normals: &[Vec3],
    center: &Vec3,
    radius: f64,
    opts: &QualityOptions,
) -> Result<Quality, QualityError> {
    let c = Contacts::new(positions, normals, center, radius)?;
    check_options(opts)?;
    let (q1, q2) = frictionless_of(&c);
    let q3 = epsilon(&wrenches_of(&c, opts));
    Ok(Quality { q1, q2, q3 })
}

/// Q1 and Q2 alone (the frictionless measures; see [`grasp_quality`]).
pub fn frictionless_quality(
    positions: &[Vec3],
    normals: &[Vec3],
    center: &Vec3,
    radius: f64,
) -> Result<(f64, f64), QualityError> {
    Ok(frictionless_of(&Contacts::new(
        positions, normals, center, radius,
    )?))
}

/// (Q1, Q2): G's smallest singular value and their product, both 0 past 6 contacts.
fn frictionless_of(c: &Contacts) -> (f64, f64) {
    if c.normals.len() > 6 {
        return (0.0, 0.0);
    }
    let s = matrix_of(c).singular_values();
    (s.min(), s.iter().product())
}

/// 62 unit directions in the wrench space: ±e_k and 50 fixed pseudo-random ones.
pub fn bound_directions() -> Vec<[f64; 6]> {
    let mut out = Vec::new();
    for k in 0..6 {
        for s in [1.0, -1.0] {
            let mut u = [0.0; 6];
            u[k] = s;
            out.push(u);
        }
    }
    let mut rng = SplitMix64::new(0xb0_0d);
    while out.len() < 62 {
        let v: [f64; 6] = std::array::from_fn(|_| rng.next_f64() * 2.0 - 1.0);
        let n = v.iter().map(|x| x * x).sum::<f64>().sqrt();
        if n > 1e-3 {
            out.push(v.map(|x| x / n));
        }
    }
    out
}

/// The support function of the wrenches' hull at its lowest over `directions` (unit 6-vectors):
/// min_u max_j u · w_j. Never below ε (Q3) when the origin is inside the hull; negative when a
/// direction shows the origin outside it, by how far the hull falls short along it.
pub fn support_bound(wrenches: &[[f64; 6]], directions: &[[f64; 6]]) -> f64 {
    directions
        .iter()
        .map(|u| {
            wrenches
                .iter()
                .map(|x| dot6(u, x))
                .fold(f64::NEG_INFINITY, f64::max)
        })
        .fold(f64::INFINITY, f64::min)
}
