//! The rapier3d scene: the table, the object (its true mesh as convex parts), the fingertip
//! spheres and, for the whole-hand option, the finger links as capsules.
//!
//! Each fingertip hangs from a kinematic body that the hand carries (its finger, `base`) by a
//! joint that keeps its orientation and lets it travel along the pressing direction, where a
//! spring-damper pushes it (`drive`: stiffness in N/m, damping in N s/m, an applied force): the
//! impedance law along the normal. Across that direction the fingertip sits on a stiff,
//! critically damped spring (`tangential_stiffness` K_t, the joint's position motors; 0 makes
//! it rigid, a prismatic joint), the compliance of a real fingertip's pad. With rigid
//! fingertips on rapier's soft default contacts the tangential contact forces — statically
//! indeterminate with three or more contacts — came out of the solver's history, not the loads:
//! four fingers round a puck held its weight with twice the friction the weight needs, each
//! contact halfway to the edge of its cone before the shake; with K_t = 1000 N/m each carried
//! its quarter of the weight (with the stiff contacts used now, rigid ones do too, but over
//! the corpus K_t = 1000 still holds the most grasps: `SimOptions::tangential_stiffness`).
//! The spring's rest point is how far past the base the fingertip should be (`depth`).
//! (Rapier's joint motor in place of the applied force let the fingertips sink millimetre by
//! millimetre into the object, the soft motor and contact constraints giving way to each
//! other, and the grip fell to half its set-point.)
//!
//! The object: a multi-part mesh is the union of its parts (objects README), each taken as its
//! convex hull; a single mesh is its hull when convex, else decomposed into convex parts by
//! parry3d's VHACD. One collider, its density set so that the object weighs `mass`.
//!
//! Collision groups: the object touches everything; the table the object and the fingertips;
//! the links only the object (they would otherwise fight the fingertips they carry).

use crate::path::Link;
use nalgebra::{Isometry3, Vector3};
use pvgrasp::mesh::Mesh;
use rapier3d_f64::parry::transformation::vhacd::VHACDParameters;
use rapier3d_f64::prelude::*;

const OBJECT: Group = Group::GROUP_1;
const TABLE: Group = Group::GROUP_2;
const TIPS: Group = Group::GROUP_3;
const LINKS: Group = Group::GROUP_4;

/// A single mesh whose convex hull is at most this much larger (by volume) is taken as convex.
const CONVEX_TOLERANCE: f64 = 1.02;

/// A nalgebra vector as rapier's.
pub fn vector(v: &Vector3<f64>) -> Vector {
    Vector::new(v.x, v.y, v.z)
}

/// A rapier vector as nalgebra's.
pub fn from_vector(v: Vector) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

/// A rapier pose as a nalgebra isometry.
pub fn from_pose(p: &Pose) -> Isometry3<f64> {
    let r = p.rotation;
    Isometry3::from_parts(
        nalgebra::Translation3::from(from_vector(p.translation)),
        nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(r.w, r.x, r.y, r.z)),
    )
}

/// A nalgebra isometry as a rapier pose.
fn pose(iso: &Isometry3<f64>) -> Pose {
    let q = iso.rotation.quaternion();
    Pose::from_parts(
        vector(&iso.translation.vector),
        Rotation::from_xyzw(q.i, q.j, q.k, q.w),
    )
}

/// The object's shape: its parts' convex hulls; a single mesh's hull when it is convex (within
/// 2% of volume), else its VHACD decomposition at `resolution` voxels along its longest side.
/// `None` when no part has a hull.
pub fn object_shape(mesh: &Mesh, resolution: u32) -> Option<SharedShape> {
    let point = |i: u32| vector(&mesh.vertices[i as usize]);
    if mesh.parts.len() > 1 {
        let parts: Vec<(Pose, SharedShape)> = mesh
            .parts
            .iter()
            .filter_map(|r| {
                let points: Vec<Vector> = mesh.triangles[r.clone()]
                    .iter()
                    .flatten()
                    .map(|&i| point(i))
                    .collect();
                SharedShape::convex_hull(&points).map(|s| (Pose::IDENTITY, s))
            })
            .collect();
        return (!parts.is_empty()).then(|| SharedShape::compound(parts));
    }
    let vertices: Vec<Vector> = mesh.vertices.iter().map(vector).collect();
    // a convex mesh is its own hull (VHACD's voxels would only roughen its faces)
    let volume = pvgrasp::mesh::measure::signed_volume_of_part(mesh, 0..mesh.triangles.len()).abs();
    if let Some(hull) = SharedShape::convex_hull(&vertices) {
        if hull.mass_properties(1.0).mass() <= CONVEX_TOLERANCE * volume {
            return Some(hull);
        }
    }
    let params = VHACDParameters {
        resolution,
        ..VHACDParameters::default()
    };
    Some(SharedShape::convex_decomposition_with_params(
        &vertices,
        &mesh.triangles,
        &params,
    ))
}

/// The handles of the scene's bodies and colliders.
pub struct Scene {
    pub world: PhysicsWorld,
    pub object: RigidBodyHandle,
    pub object_collider: ColliderHandle,
    pub table: Option<ColliderHandle>,
    pub tips: Vec<RigidBodyHandle>,
    pub tip_colliders: Vec<ColliderHandle>,
    /// Per fingertip, the kinematic body it hangs from.
    pub bases: Vec<RigidBodyHandle>,
    /// Per fingertip, its pressing direction at the start (unit, world frame) and the base's
    /// turn then (its x axis along it).
    start_press: Vec<(Vector3<f64>, nalgebra::UnitQuaternion<f64>)>,
    /// Per finger, its links' kinematic bodies.
    pub links: Vec<Vec<RigidBodyHandle>>,
}

/// What the scene is built from.
pub struct SceneSpec<'a> {
    pub shape: SharedShape,
    /// m (kg), μ, the time step (s).
    pub mass: f64,
    pub mu: f64,
    pub dt: f64,
    /// The fingertips' starting centres (m) and pressing directions (unit, world frame), radius
    /// (m) and mass (kg).
    pub tips: &'a [Vector3<f64>],
    pub press: &'a [Vector3<f64>],
    pub tip_radius: f64,
    pub tip_mass: f64,
    /// K_t (N/m): the fingertip's spring across its pressing direction (0: rigid).
    pub tangential_stiffness: f64,
    /// The natural frequency (Hz) of the contacts between moving bodies; twice it against the
    /// fixed table.
    pub contact_frequency: f64,
    /// Per finger, its links at the start (empty: fingertips only).
    pub links: &'a [Vec<Link>],
}

impl Scene {
    /// The scene of `spec` (see the module documentation); gravity 9.81 m/s² along −z.
    pub fn new(spec: &SceneSpec) -> Self {
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::new(0.0, 0.0, -pvgrasp::grip::GRAVITY);
        let p = &mut world.integration_parameters;
        p.dt = spec.dt;
        // hand-sized objects: rapier's tolerances in centimetres, and one friction constraint
        // per contact point (with the defaults, metres and one per manifold, a cylinder
        // standing on the table walked 16 mm in 3 s by itself)
        p.length_unit = 0.01;
        p.friction_model = FrictionModel::Coulomb;
        // stiff contacts: at rapier's 30 Hz a fingertip pressing a few newtons sank millimetres
        // into the object (`SimOptions::contact_frequency`)
        p.contact_softness.natural_frequency = spec.contact_frequency;
        p.static_contact_softness.natural_frequency = 2.0 * spec.contact_frequency;
        let groups = |member: Group, filter: Group| {
            InteractionGroups::new(member, filter, InteractionTestMode::And)
        };
        let ground = world.insert_body(RigidBodyBuilder::fixed());
        let table = world.insert_collider(
            ColliderBuilder::cuboid(1.0, 1.0, 0.05)
                .translation(Vector::new(0.0, 0.0, -0.05))
                .friction(spec.mu)
                .collision_groups(groups(TABLE, OBJECT | TIPS)),
            Some(ground),
        );
        let volume = spec.shape.mass_properties(1.0).mass().max(1e-12);
        // fixed until `release_object`
        let object = world.insert_body(RigidBodyBuilder::fixed().can_sleep(false));
        let object_collider = world.insert_collider(
            ColliderBuilder::new(spec.shape.clone())
                .density(spec.mass / volume)
                .friction(spec.mu)
                .collision_groups(groups(OBJECT, Group::ALL)),
            Some(object),
        );
        let ball = 4.0 / 3.0 * std::f64::consts::PI * spec.tip_radius.powi(3);
        let mut tips = Vec::new();
        let mut tip_colliders = Vec::new();
        let mut bases = Vec::new();
        let mut start_press = Vec::new();
        for (c, d) in spec.tips.iter().zip(spec.press) {
            let turn = x_to(d);
            start_press.push((*d, turn));
            let start = Isometry3::from_parts(nalgebra::Translation3::from(*c), turn);
            let base =
                world.insert_body(RigidBodyBuilder::kinematic_position_based().pose(pose(&start)));
            let body = world.insert_body(
                RigidBodyBuilder::dynamic()
                    .pose(pose(&start))
                    .gravity_scale(0.0)
                    .can_sleep(false),
            );
            let collider = world.insert_collider(
                ColliderBuilder::ball(spec.tip_radius)
                    .density(spec.tip_mass / ball)
                    .friction(spec.mu)
                    .collision_groups(groups(TIPS, OBJECT | TABLE)),
                Some(body),
            );
            let joint = if spec.tangential_stiffness > 0.0 {
                // critically damped across the pressing direction
                let (k, c) = (
                    spec.tangential_stiffness,
                    2.0 * (spec.tangential_stiffness * spec.tip_mass).sqrt(),
                );
                let mut j = GenericJointBuilder::new(JointAxesMask::ANG_AXES)
                    .limits(JointAxis::LinX, [-0.03, 0.05]);
                for axis in [JointAxis::LinY, JointAxis::LinZ] {
                    j = j
                        .motor_model(axis, MotorModel::ForceBased)
                        .motor_position(axis, 0.0, k, c);
                }
                j.build()
            } else {
                PrismaticJointBuilder::new(Vector::X)
                    .limits([-0.03, 0.05])
                    .build()
                    .into()
            };
            world.insert_impulse_joint(base, body, joint);
            tips.push(body);
            tip_colliders.push(collider);
            bases.push(base);
        }
        let mut links = Vec::new();
        for finger in spec.links {
            let mut bodies = Vec::new();
            for l in finger {
                let length = (l.b - l.a).norm();
                let body = world.insert_body(
                    RigidBodyBuilder::kinematic_position_based().pose(pose(&link_pose(l))),
                );
                world.insert_collider(
                    ColliderBuilder::capsule_z(0.5 * length, l.radius)
                        .friction(spec.mu)
                        .collision_groups(groups(LINKS, OBJECT)),
                    Some(body),
                );
                bodies.push(body);
            }
            links.push(bodies);
        }
        Scene {
            world,
            object,
            object_collider,
            table: Some(table),
            tips,
            tip_colliders,
            bases,
            start_press,
            links,
        }
    }

    /// Lets the object move (it stays where it rests until then).
    pub fn release_object(&mut self) {
        self.world.bodies[self.object].set_body_type(RigidBodyType::Dynamic, true);
    }

    /// Takes the table away (before the lift).
    pub fn remove_table(&mut self) {
        if let Some(t) = self.table.take() {
            self.world.remove_collider(t);
        }
    }

    /// Drives fingertip `i` over the next step: the spring's force from where it is now toward
    /// `depth` (m past its base), and its base to `center` (m) with pressing direction `press`
    /// (unit), both world frame.
    pub fn drive(
        &mut self,
        i: usize,
        center: &Vector3<f64>,
        press: &Vector3<f64>,
        depth: f64,
        stiffness: f64,
        damping: f64,
    ) {
        let base = &self.world.bodies[self.bases[i]];
        let (xb, vb) = (from_vector(base.translation()), from_vector(base.linvel()));
        let tip = &mut self.world.bodies[self.tips[i]];
        let (x, v) = (from_vector(tip.translation()), from_vector(tip.linvel()));
        let travel = (x - xb).dot(press);
        let speed = (v - vb).dot(press);
        let force = press * (stiffness * (depth - travel) - damping * speed);
        tip.reset_forces(true);
        tip.add_force(vector(&force), true);
        // the base turns from where it started by the least turn that takes the pressing
        // direction where it is now (the hand turns a few tens of degrees at most: a turn
        // recomputed from the x axis would flip about a pressing direction near −x)
        let (d0, turn0) = &self.start_press[i];
        let turn = nalgebra::UnitQuaternion::rotation_between(d0, press)
            .unwrap_or_else(nalgebra::UnitQuaternion::identity)
            * turn0;
        let p = Isometry3::from_parts(nalgebra::Translation3::from(*center), turn);
        self.world.bodies[self.bases[i]].set_next_kinematic_position(pose(&p));
    }

    /// Where fingertip `i` touches the object and the object's outward normal there (world
    /// frame): the surface point nearest the fingertip's centre; `None` when that centre is
    /// inside the object.
    pub fn tip_contact(&self, i: usize) -> Option<(Vector3<f64>, Vector3<f64>)> {
        let tip = self.tip(i);
        let collider = &self.world.colliders[self.object_collider];
        let proj = collider
            .shape()
            .project_point(collider.position(), vector(&tip), false);
        if proj.is_inside {
            return None;
        }
        let p = from_vector(proj.point);
        Some((p, (tip - p).try_normalize(1e-12)?))
    }

    /// The object's centre of mass (m, world frame).
    pub fn object_center_in_world(&self) -> Vector3<f64> {
        from_vector(self.world.bodies[self.object].center_of_mass())
    }

    /// Where fingertip `i` is (m, world frame).
    pub fn tip(&self, i: usize) -> Vector3<f64> {
        from_vector(self.world.bodies[self.tips[i]].translation())
    }

    /// Moves the links' kinematic bodies to `links` at the next step.
    pub fn move_links(&mut self, links: &[Vec<Link>]) {
        for (bodies, finger) in self.links.iter().zip(links) {
            for (body, l) in bodies.iter().zip(finger) {
                self.world.bodies[*body].set_next_kinematic_position(pose(&link_pose(l)));
            }
        }
    }

    /// The object's centre of mass in its own frame (m).
    pub fn object_center(&self) -> nalgebra::Point3<f64> {
        let c = self.world.bodies[self.object]
            .mass_properties()
            .local_mprops
            .local_com;
        nalgebra::Point3::new(c.x, c.y, c.z)
    }

    /// The object's pose (object → world).
    pub fn object_pose(&self) -> Isometry3<f64> {
        from_pose(self.world.bodies[self.object].position())
    }

    /// The force between fingertip `i` and the object over the last step (N): the contact
    /// impulses over the time step.
    pub fn tip_force(&self, i: usize) -> f64 {
        self.world
            .narrow_phase
            .contact_pair(self.tip_colliders[i], self.object_collider)
            .map_or(0.0, |p| p.total_impulse_magnitude())
            / self.world.integration_parameters.dt
    }

    /// How much of its friction fingertip `i` used over the last step: its contacts' tangential
    /// impulse over μ times their normal impulse (1 at the edge of the cone, sliding); `None`
    /// when it does not touch the object. Read from the contacts the solver saw.
    pub fn friction_use(&self, i: usize, mu: f64) -> Option<f64> {
        let pair = self
            .world
            .narrow_phase
            .contact_pair(self.tip_colliders[i], self.object_collider)?;
        let (mut normal, mut tangential) = (0.0, 0.0);
        for m in pair.solver_manifolds() {
            for c in &m.points {
                normal += c.data.impulse;
                tangential += c.data.tangent_impulse.norm();
            }
        }
        (normal > 0.0).then(|| tangential / (mu * normal))
    }
}

/// The least turn that takes the unit axis `from` to the direction `to`; a half turn about
/// `across` (a unit axis square to `from`) when `to` points the other way.
fn turn_taking(
    from: &Vector3<f64>,
    to: &Vector3<f64>,
    across: &nalgebra::Unit<Vector3<f64>>,
) -> nalgebra::UnitQuaternion<f64> {
    nalgebra::UnitQuaternion::rotation_between(from, to)
        .unwrap_or_else(|| nalgebra::UnitQuaternion::from_axis_angle(across, std::f64::consts::PI))
}

/// A turn that takes the x axis to the unit pressing direction `press`.
fn x_to(press: &Vector3<f64>) -> nalgebra::UnitQuaternion<f64> {
    turn_taking(&Vector3::x(), press, &Vector3::z_axis())
}

/// The pose of a link's capsule body: at the segment's middle, its z axis along the segment.
fn link_pose(l: &Link) -> Isometry3<f64> {
    let turn = turn_taking(&Vector3::z(), &(l.b - l.a), &Vector3::x_axis());
    Isometry3::from_parts(nalgebra::Translation3::from((l.a + l.b) * 0.5), turn)
}
