//! pvgrasp-sim: executes a planned grasp in a physics engine (rapier3d), as the paper executes
//! it on a real hand (§VI–VII): the fingertips follow the planned approach and closing, press
//! on the object under force control (§VI's interaction control), then the table is taken
//! away and the hand lifts the object 10 cm and shakes it. The grasp holds when, at the end,
//! the object has moved relative to the hand by less than 1 cm and 15°.
//!
//! The fingertips are spheres of the hand's fingertip radius (dynamic bodies of `tip_mass`,
//! without gravity), each hanging from its finger — a kinematic body the hand carries — by a
//! joint that lets it travel along its contact's pressing direction −n (and, on a stiff spring
//! K_t, a little across it: a fingertip pad's compliance, see `scene`), pushed along it by the
//! impedance law F = K (depth − s) − D ṡ (s the fingertip's travel past its finger,
//! `stiffness` K, `damping` D; an applied force, see `scene`): the normal force is regulated, the finger holds its place across it (an
//! isotropic spring toward a point inside the object let the fingertips slide round it when
//! the hand turned). Up to the closed grasp the fingers follow the planned fingertip centres
//! with depth 0; then (squeeze, lift, shake) they stay at the contacts, carried by the hand's
//! motion M(t) (`motion`), and press with about K · depth. While they squeeze, `depth` follows
//! the measured contact force toward the force set-point (an integral force loop with time
//! constant `force_time`), so that the normal force settles at the set-point even though the
//! true surface lies inside the reconstructed one the contact was planned on; then it stays
//! (a force loop left running has no stiffness left against a load that pushes the object
//! between opposed fingers: the object walked out of the grasp in the shake).
//!
//! A finger that has not met the object when the closing ends (the true surface lies inside the
//! reconstructed one there) goes on toward it, the object still held where it rests, until every
//! finger touches (at most `touch_time`): released with a finger short of it, the others pushed
//! the object away before it arrived (over the corpus, 640x480, 3 and 4 fingers: 92 of 104
//! grasps held with the touch, 89 without).
//!
//! The object stays where it rests until the fingers have closed on it (then it is free): the
//! corpus's meshes rest on z = 0 but not all in a stable pose (the built-in teddy stands on
//! its two feet and falls over by itself), and the plan was made for the pose they rest in.
//!
//! The optional whole-hand mode adds the finger links as kinematic capsules following the
//! planned joints (then M(t)), so that a link that hits the object counts.
//!
//! Fixed time step, one thread: the outcome does not depend on the machine's load. (Not
//! rapier's `enhanced-determinism` feature: it turns on libm arithmetic in parry3d-f64 for the
//! whole build, which moved the planner's surface queries enough to change a corpus grasp.)

pub mod failure;
pub mod motion;
pub mod path;
pub mod scene;

use failure::Failure;
use motion::{HandMotion, Shake};
use nalgebra::Vector3;
use path::HandPath;
use path::Link;
use pvgrasp::grasp::GraspPlan;
use pvgrasp::hand::Hand;
use pvgrasp::mesh::Mesh;
use scene::{object_shape, Scene, SceneSpec};

/// The simulation's parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct SimOptions {
    /// The object's mass (kg) and the friction coefficient μ of every contact.
    pub mass: f64,
    pub mu: f64,
    /// The time step (s).
    pub dt: f64,
    /// K (N/m) and D (N s/m) of the impedance law along the pressing direction, and the
    /// fingertips' mass (kg). The law is applied as a force and integrated explicitly, so
    /// D dt / m must stay below 2 (`simulate` refuses more; 20 N s/m at 240 Hz with 50 g
    /// fingertips is 1.67; over the corpus at 640x480, 92 of 104 grasps held with it, 91 with
    /// 10, none with 40).
    pub stiffness: f64,
    pub damping: f64,
    pub tip_mass: f64,
    /// K_t (N/m): the fingertips' stiffness across the pressing direction (see `scene`; 0: rigid,
    /// as before). Over the corpus (640x480, 3 and 4 fingers, 240 Hz contacts): 81 of 104
    /// grasps held with 1000, 80 with 500, 77 with 2000, 74 rigid.
    pub tangential_stiffness: f64,
    /// The natural frequency (Hz) of rapier's soft contacts between moving bodies (twice this
    /// against the fixed table, rapier's own ratio; see `scene`). Rapier's default, 30 Hz, is
    /// a spring about as soft as the fingers' impedance against a fingertip's mass: pressing
    /// 2.5–7 N the fingertips sank 2–18 mm into the object (the cube and the duck), and over
    /// the corpus (640x480, 3 and 4 fingers) 62 of 104 grasps held; at 240 Hz they sink
    /// 0.04–0.25 mm, and 81 held (81 with 480 and 1000 Hz too, 73 with 60, 80 with 120).
    pub contact_frequency: f64,
    /// The force loop's time constant (s) during the squeeze. Over the corpus (as above): 92 of
    /// 104 grasps held with 0.1 s, 91 with 0.075 and 0.15, 90 with 0.05, 89 with 0.025 (a faster
    /// loop presses the fingers in faster than the object settles between them).
    pub force_time: f64,
    /// The planned approach and closing are compressed to at most these (s).
    pub approach_time: f64,
    pub closing_time: f64,
    /// How long a finger that has not met the object at the end of the closing may go on
    /// toward it, the object still where it rests (s).
    pub touch_time: f64,
    /// How long the fingers press before the lift (s).
    pub squeeze_time: f64,
    /// Lift height (m) and time (s), the shake, and the hold after it (s).
    pub lift_height: f64,
    pub lift_time: f64,
    pub shake: Shake,
    pub hold_time: f64,
    /// Simulate the finger links too (kinematic capsules).
    pub whole_hand: bool,
    /// Once the fingers touch, recompute the set-points for the contacts they touch (on the
    /// true surface, which the plan's reconstructed one only approximates) and press again.
    /// Off by default: over the corpus (640x480, 3 and 4 fingers) 42 of 104 grasps held with
    /// it, 48 without.
    pub regrip: bool,
    /// VHACD's voxel resolution for single meshes.
    pub vhacd_resolution: u32,
    /// The success thresholds: the object's motion relative to the hand (m, degrees).
    pub max_drift: f64,
    pub max_rotation_deg: f64,
}

impl Default for SimOptions {
    fn default() -> Self {
        Self {
            mass: 0.1,
            mu: 0.5,
            dt: 1.0 / 240.0,
            stiffness: 1000.0,
            damping: 20.0,
            tip_mass: 0.05,
            tangential_stiffness: 1000.0,
            contact_frequency: 240.0,
            force_time: 0.1,
            approach_time: 2.0,
            closing_time: 2.0,
            touch_time: 0.5,
            squeeze_time: 0.5,
            lift_height: 0.1,
            lift_time: 1.0,
            shake: Shake::default(),
            hold_time: 0.5,
            whole_hand: false,
            regrip: false,
            vhacd_resolution: 32,
            max_drift: 0.01,
            max_rotation_deg: 15.0,
        }
    }
}

/// The closed grasp the fingers press at: per finger, its contact (m), outward unit normal and
/// normal-force set-point (N), world frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Closure {
    pub contacts: Vec<Vector3<f64>>,
    pub normals: Vec<Vector3<f64>>,
    pub set_points: Vec<f64>,
}

/// Where a simulation ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    /// The grasp held to the end.
    Held,
    /// The object slipped or was pushed away while the fingers closed and pressed.
    Closing,
    /// It was dropped while the hand lifted.
    Lift,
    /// It was lost during the shake (or the hold after it).
    Shake,
}

impl Phase {
    /// The name in grasp.json (`held`, `closing`, `lift`, `shake`).
    pub fn name(&self) -> &'static str {
        match self {
            Phase::Held => "held",
            Phase::Closing => "closing",
            Phase::Lift => "lift",
            Phase::Shake => "shake",
        }
    }
}

/// What happened.
#[derive(Clone, Debug, PartialEq)]
pub struct SimOutcome {
    pub success: bool,
    pub phase: Phase,
    /// The object's motion relative to the hand from the lift's start to the end, or to where
    /// it failed (m, degrees).
    pub drift_m: f64,
    pub rotation_deg: f64,
    /// The largest force between a fingertip and the object (N).
    pub peak_force_n: f64,
    /// Per finger, the force set-point it pressed with at the end (N: the plan's, or the
    /// regrip's) and its mean contact force over the last 0.1 s of the squeeze (N).
    pub set_points: Vec<f64>,
    pub squeeze_forces: Vec<f64>,
    /// Per finger, the share of its friction cone its contact used (tangential force over μ
    /// times the normal force) on average over the last 0.1 s before the shake, the object
    /// held still in the air; 0 for a finger not touching, empty when it did not get there.
    pub friction_use: Vec<f64>,
    /// Per finger, the angle between its planned normal and the true surface's where it first
    /// pressed (degrees; `None`: it did not touch): how wrong the reconstruction's normal was.
    pub normal_error_deg: Vec<Option<f64>>,
    /// What the contacts were doing when the grasp was lost (`None` when it held).
    pub failure: Option<Failure>,
    /// Steps taken and simulated time (s).
    pub steps: usize,
    pub time_s: f64,
}

/// Why a simulation could not run.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    #[error("simulation: the object mesh has no convex part")]
    NoShape,
    #[error("simulation: {0}")]
    Invalid(String),
}

/// Executes `closure` on `object` (its true mesh, m, +z up, resting on z = 0), the fingertips
/// following `path` (see the crate documentation).
pub fn simulate(
    object: &Mesh,
    path: &HandPath,
    closure: &Closure,
    opts: &SimOptions,
) -> Result<SimOutcome, SimError> {
    let n = closure.contacts.len();
    if path.times.is_empty()
        || path.fingertips.iter().any(|f| f.len() != n)
        || closure.normals.len() != n
        || closure.set_points.len() != n
    {
        return Err(SimError::Invalid(
            "the path, contacts, normals and set-points disagree on the fingers".to_string(),
        ));
    }
    // the impedance law is applied as a force, integrated explicitly: its damping diverges
    // once D dt / m reaches 2 (D = 40 N s/m at 240 Hz with 50 g fingertips held nothing)
    let damping_step = opts.damping * opts.dt / opts.tip_mass;
    if !(opts.dt > 0.0 && opts.tip_mass > 0.0 && (0.0..2.0).contains(&damping_step)) {
        return Err(SimError::Invalid(format!(
            "the fingertips' damping D dt / m = {damping_step:.2} (D = {} N s/m, dt = {} s, \
             m = {} kg) must lie in [0, 2): the impedance law would diverge",
            opts.damping, opts.dt, opts.tip_mass
        )));
    }
    let shape = object_shape(object, opts.vhacd_resolution).ok_or(SimError::NoShape)?;
    let no_links: Vec<Vec<Link>> = Vec::new();
    let start_links = path.links_at(0.0);
    // each finger presses along −n of its contact, from the start
    let press: Vec<Vector3<f64>> = closure.normals.iter().map(|v| -v.normalize()).collect();
    let mut scene = Scene::new(&SceneSpec {
        shape,
        mass: opts.mass,
        mu: opts.mu,
        dt: opts.dt,
        tips: &path.fingertips[0],
        press: &press,
        tip_radius: path.fingertip_radius,
        tip_mass: opts.tip_mass,
        tangential_stiffness: opts.tangential_stiffness,
        contact_frequency: opts.contact_frequency,
        links: if opts.whole_hand {
            &start_links
        } else {
            &no_links
        },
    });
    let mut run = Run {
        opts,
        set_points: closure.set_points.clone(),
        steps: 0,
        peak: 0.0,
        friction_use: Vec::new(),
        normal_error_deg: Vec::new(),
    };
    let initial = scene.object_pose();
    let center = scene.object_center();
    // approach and closing along the plan, the springs holding the fingertips at their bases;
    // from the closing on, a finger that meets the object before its contact (the true
    // surface lies inside the reconstructed one there, or its normal differs) holds back so
    // as to press no harder than its set-point (a guarded move)
    let t_close = path.duration();
    let mut depth = vec![0.0; n];
    let mut forces = vec![0.0; n];
    while (run.steps as f64) * opts.dt < t_close {
        let t = (run.steps + 1) as f64 * opts.dt;
        let links = opts.whole_hand.then(|| path.links_at(t));
        forces = run.step(
            &mut scene,
            &path.fingertips_at(t),
            &press,
            &depth,
            links.as_deref(),
        );
        if t >= path.closing_start {
            for (i, d) in depth.iter_mut().enumerate() {
                track_force(d, forces[i], closure.set_points[i], opts);
                *d = d.min(0.0);
            }
        }
    }
    let closed_links = path.links_at(t_close);
    let bases: Vec<Vector3<f64>> = (0..n)
        .map(|i| closure.contacts[i] + closure.normals[i] * path.fingertip_radius)
        .collect();
    // touch: the object still where it rests, a finger that has not met it (the true surface
    // lies inside the reconstructed one there) goes on along its pressing direction, its depth
    // following its set-point, until every finger touches or `touch_time` has passed
    let links = opts.whole_hand.then_some(&closed_links[..]);
    let touch_steps = (opts.touch_time / opts.dt).round() as usize;
    for _ in 0..touch_steps {
        if forces.iter().all(|&f| f > 0.0) {
            break;
        }
        forces = run.step(&mut scene, &bases, &press, &depth, links);
        for (i, d) in depth.iter_mut().enumerate() {
            track_force(d, forces[i], closure.set_points[i], opts);
        }
    }
    run.normal_error_deg = (0..n)
        .map(|i| {
            let (_, v) = scene.tip_contact(i).filter(|_| forces[i] > 0.0)?;
            Some(v.angle(&-press[i]).to_degrees())
        })
        .collect();
    // squeeze: the springs press past the contacts, the depth following the force set-points;
    // the object is free from now on
    scene.release_object();
    for (d, f) in depth.iter_mut().zip(&closure.set_points) {
        // a finger not yet touching starts pressing as if its contact were where planned
        if *d == 0.0 {
            *d = f / opts.stiffness;
        }
    }
    let mut fingers = Fingers {
        bases: &bases,
        press: &press,
        links,
        depth,
    };
    let mut set_points = closure.set_points.clone();
    let mut squeeze_forces = fingers.squeeze(&mut scene, &mut run, &set_points);
    if opts.regrip {
        if let Some(measured) = regrip(&scene, opts) {
            // never less than planned: the plan's margin stays
            for (s, m) in set_points.iter_mut().zip(measured) {
                *s = s.max(m);
            }
            squeeze_forces = fingers.squeeze(&mut scene, &mut run, &set_points);
        }
    }
    run.set_points = set_points;
    let depth = fingers.depth;
    let grasped = scene.object_pose();
    let (moved, turned) = motion_between(&initial, &grasped, &center);
    if moved > opts.max_drift || turned > opts.max_rotation_deg {
        let turn = grasped.rotation * initial.rotation.inverse();
        let failure = run.failure(&scene, &closure.contacts, &turn, moved);
        return Ok(run.outcome(Phase::Closing, moved, turned, squeeze_forces, Some(failure)));
    }
    // lift, shake, hold: the hand carries the bases and links by M(t)
    scene.remove_table();
    let motion = HandMotion {
        lift_height: opts.lift_height,
        lift_time: opts.lift_time,
        shake: opts.shake,
        hold_time: opts.hold_time,
        center: closure.contacts.iter().sum::<Vector3<f64>>() / n as f64,
    };
    let lift_steps = (motion.end() / opts.dt).round() as usize;
    let mut worst = (0.0, 0.0);
    // friction_use averages the steps of the last 0.1 s before the shake
    let tail = (0.1 / opts.dt).round().max(1.0);
    for k in 0..lift_steps {
        let t = (k + 1) as f64 * opts.dt;
        let m = motion.at(t);
        let point = |v: &Vector3<f64>| (m * nalgebra::Point3::from(*v)).coords;
        let carried: Vec<Vector3<f64>> = bases.iter().map(point).collect();
        let pressing: Vec<Vector3<f64>> = press.iter().map(|v| m * v).collect();
        let links: Option<Vec<Vec<Link>>> = opts.whole_hand.then(|| {
            closed_links
                .iter()
                .map(|f| {
                    f.iter()
                        .map(|l| Link {
                            a: point(&l.a),
                            b: point(&l.b),
                            radius: l.radius,
                        })
                        .collect()
                })
                .collect()
        });
        run.step(&mut scene, &carried, &pressing, &depth, links.as_deref());
        let before_shake = motion.shake_start() - t;
        if (0.0..0.1).contains(&before_shake) {
            run.friction_use.resize(n, 0.0);
            for (i, u) in run.friction_use.iter_mut().enumerate() {
                *u += scene.friction_use(i, opts.mu).unwrap_or(0.0) / tail;
            }
        }
        let relative = m.inverse() * scene.object_pose();
        worst = motion_between(&grasped, &relative, &center);
        if worst.0 > opts.max_drift || worst.1 > opts.max_rotation_deg {
            let phase = if t <= motion.shake_start() {
                Phase::Lift
            } else {
                Phase::Shake
            };
            let turn = relative.rotation * grasped.rotation.inverse();
            let failure = run.failure(&scene, &closure.contacts, &turn, worst.0);
            return Ok(run.outcome(phase, worst.0, worst.1, squeeze_forces, Some(failure)));
        }
    }
    Ok(run.outcome(Phase::Held, worst.0, worst.1, squeeze_forces, None))
}

/// The fingers at the closed grasp: their bases (m), pressing directions and links (world
/// frame, before the lift) and the springs' depths (m).
struct Fingers<'a> {
    bases: &'a [Vector3<f64>],
    press: &'a [Vector3<f64>],
    links: Option<&'a [Vec<Link>]>,
    depth: Vec<f64>,
}

impl Fingers<'_> {
    /// Presses for `squeeze_time`, the force loop bringing each normal force to its
    /// set-point (N); returns the mean forces over the last 0.1 s (N).
    fn squeeze(&mut self, scene: &mut Scene, run: &mut Run, set_points: &[f64]) -> Vec<f64> {
        let opts = run.opts;
        let steps = (opts.squeeze_time / opts.dt).round() as usize;
        let tail = (0.1 / opts.dt).round().max(1.0) as usize;
        let mut mean = vec![0.0; set_points.len()];
        for k in 0..steps {
            let forces = run.step(scene, self.bases, self.press, &self.depth, self.links);
            for (i, d) in self.depth.iter_mut().enumerate() {
                let f = forces[i];
                track_force(d, f, set_points[i], opts);
                if k + tail >= steps {
                    mean[i] += f / tail as f64;
                }
            }
        }
        mean
    }
}

/// The set-points of the grip-force program (`pvgrasp::grip`) for the contacts the fingers
/// touch now, on the true surface (the fingers' touch, as tactile sensing would give it),
/// about the object's true centre of mass; `None` when a finger touches nothing or no
/// forces hold.
fn regrip(scene: &Scene, opts: &SimOptions) -> Option<Vec<f64>> {
    let (mut points, mut normals) = (Vec::new(), Vec::new());
    for i in 0..scene.tips.len() {
        if scene.tip_force(i) <= 0.0 {
            return None;
        }
        let (p, v) = scene.tip_contact(i)?;
        points.push(p);
        normals.push(v);
    }
    let c = scene.object_center_in_world();
    let radius = points.iter().map(|p| (p - c).norm()).fold(0.0, f64::max);
    let grip = pvgrasp::grip::GripOptions {
        mass: opts.mass,
        mu: opts.mu,
        ..pvgrasp::grip::GripOptions::default()
    };
    pvgrasp::grip::grip_forces(&points, &normals, &c, radius, &grip)
        .ok()
        .map(|g| g.set_points)
}

/// How far the object's centre of mass `local` (m, object frame) moved (m) and how far the
/// object turned (degrees) from pose `a` to pose `b` (object → world, or object → hand).
fn motion_between(
    a: &nalgebra::Isometry3<f64>,
    b: &nalgebra::Isometry3<f64>,
    local: &nalgebra::Point3<f64>,
) -> (f64, f64) {
    (
        (b * local - a * local).norm(),
        a.rotation.angle_to(&b.rotation).to_degrees(),
    )
}

/// The force loop: `depth` (m) moves by (set-point − measured) / K over `force_time`, within
/// ±3 cm.
fn track_force(depth: &mut f64, measured: f64, set_point: f64, opts: &SimOptions) {
    *depth += (set_point - measured) / opts.stiffness * (opts.dt / opts.force_time);
    *depth = depth.clamp(-0.03, 0.03);
}

/// The stepping state shared by the phases.
struct Run<'a> {
    opts: &'a SimOptions,
    set_points: Vec<f64>,
    steps: usize,
    peak: f64,
    friction_use: Vec<f64>,
    normal_error_deg: Vec<Option<f64>>,
}

impl Run<'_> {
    /// One step, the fingers' bases moved to `bases` with pressing directions `press` and
    /// spring depths `depth` (m) for its end, the links (if any) to `links`; returns each
    /// fingertip's force on the object over the step (N).
    fn step(
        &mut self,
        scene: &mut Scene,
        bases: &[Vector3<f64>],
        press: &[Vector3<f64>],
        depth: &[f64],
        links: Option<&[Vec<Link>]>,
    ) -> Vec<f64> {
        let o = self.opts;
        for i in 0..bases.len() {
            scene.drive(i, &bases[i], &press[i], depth[i], o.stiffness, o.damping);
        }
        if let Some(l) = links {
            scene.move_links(l);
        }
        scene.world.step();
        self.steps += 1;
        let forces: Vec<f64> = (0..scene.tips.len()).map(|i| scene.tip_force(i)).collect();
        self.peak = forces.iter().fold(self.peak, |a, &b| a.max(b));
        forces
    }

    /// The contacts now, the object having turned by `turn` (world frame before the lift) and
    /// moved `drift` (m) relative to the hand.
    fn failure(
        &self,
        scene: &Scene,
        contacts: &[Vector3<f64>],
        turn: &nalgebra::UnitQuaternion<f64>,
        drift: f64,
    ) -> Failure {
        let n = contacts.len();
        Failure {
            time_s: self.steps as f64 * self.opts.dt,
            contacts: contacts.to_vec(),
            forces: (0..n).map(|i| scene.tip_force(i)).collect(),
            friction_use: (0..n)
                .map(|i| scene.friction_use(i, self.opts.mu))
                .collect(),
            turn: *turn,
            drift_m: drift,
            normal_error_deg: self.normal_error_deg.clone(),
            mu: self.opts.mu,
        }
    }

    fn outcome(
        &self,
        phase: Phase,
        drift: f64,
        rotation: f64,
        squeeze: Vec<f64>,
        failure: Option<Failure>,
    ) -> SimOutcome {
        SimOutcome {
            success: phase == Phase::Held,
            phase,
            drift_m: drift,
            rotation_deg: rotation,
            peak_force_n: self.peak,
            squeeze_forces: squeeze,
            friction_use: self.friction_use.clone(),
            normal_error_deg: self.normal_error_deg.clone(),
            failure,
            set_points: self.set_points.clone(),
            steps: self.steps,
            time_s: self.steps as f64 * self.opts.dt,
        }
    }
}

/// Executes `plan` (planned with `hand`) on `object`, its true mesh: the fingertips follow the
/// plan's trajectory and press at its final contacts with `set_points` (N, one per contact).
pub fn simulate_plan(
    object: &Mesh,
    plan: &GraspPlan,
    hand: &Hand,
    set_points: &[f64],
    opts: &SimOptions,
) -> Result<SimOutcome, SimError> {
    let path = HandPath::from_trajectory(
        &plan.trajectory,
        hand,
        opts.approach_time,
        opts.closing_time,
    );
    let closure = Closure {
        contacts: plan.grasp.contacts.clone(),
        normals: plan.grasp.normals.clone(),
        set_points: set_points.to_vec(),
    };
    simulate(object, &path, &closure, opts)
}
