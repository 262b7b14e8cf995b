//! Why a grasp was lost: what the contacts were doing when the object passed the success
//! thresholds, and which of the usual causes it shows (`Failure::cause`).
//!
//! - A finger that no longer touches (contact force below `TOUCHING`, N) lost contact.
//! - A contact at the edge of its friction cone (tangential over μ times normal force at least
//!   `SLIDING`) slides.
//! - When the axis the object turned about (relative to the hand) lies within `PIVOT_DEG` of
//!   the line through two touching contacts, the object pivoted about them: point contacts
//!   have no torsional friction, so only the other fingers' friction holds that turn.
//! - A finger whose surface normal where it touched (the true surface) lies farther from the
//!   planned one than the friction cone's half-angle atan μ pushes the object sideways
//!   whatever it presses with: the reconstruction's normal was wrong there.

use nalgebra::{UnitQuaternion, Vector3};

/// A contact force below this (N): the finger does not touch.
pub const TOUCHING: f64 = 0.05;

/// A friction use at least this: the contact slides.
pub const SLIDING: f64 = 0.95;

/// The object's turn axis within this (degrees) of the line through two contacts: a pivot.
pub const PIVOT_DEG: f64 = 15.0;

/// The contacts when the grasp was lost.
#[derive(Clone, Debug, PartialEq)]
pub struct Failure {
    /// When (s from the start of the simulation).
    pub time_s: f64,
    /// The planned contacts (m, world frame before the lift).
    pub contacts: Vec<Vector3<f64>>,
    /// Per finger, its contact force (N) and friction use (`None`: not touching).
    pub forces: Vec<f64>,
    pub friction_use: Vec<Option<f64>>,
    /// How the object turned relative to the hand (world frame before the lift), and how far
    /// it moved (m).
    pub turn: UnitQuaternion<f64>,
    pub drift_m: f64,
    /// Per finger, the angle between the planned normal and the true surface's where the
    /// finger first pressed (degrees; `None`: it did not touch).
    pub normal_error_deg: Vec<Option<f64>>,
    /// μ, the friction coefficient.
    pub mu: f64,
}

impl Failure {
    /// The axis the object turned about (unit; z for no turn) and how far (degrees).
    pub fn axis(&self) -> Vector3<f64> {
        self.turn.axis().map_or(Vector3::z(), |a| a.into_inner())
    }

    pub fn turn_deg(&self) -> f64 {
        self.turn.angle().to_degrees()
    }

    /// μ's cone half-angle atan μ (degrees).
    pub fn cone_deg(&self) -> f64 {
        self.mu.atan().to_degrees()
    }

    /// The two touching contacts whose line lies nearest the turn axis, within `PIVOT_DEG`:
    /// the object pivoted about them (see the module documentation).
    pub fn pivot(&self) -> Option<(usize, usize)> {
        let axis = self.axis();
        let touching = |i: usize| self.forces[i] >= TOUCHING;
        let c = &self.contacts;
        let mut pivot = None;
        let mut nearest = PIVOT_DEG;
        for a in 0..c.len() {
            for b in a + 1..c.len() {
                let Some(line) = (c[b] - c[a]).try_normalize(1e-9) else {
                    continue;
                };
                let angle = line.angle(&axis).to_degrees();
                let angle = angle.min(180.0 - angle);
                if touching(a) && touching(b) && angle <= nearest {
                    nearest = angle;
                    pivot = Some((a, b));
                }
            }
        }
        pivot
    }

    /// The fingers that no longer touch.
    pub fn lost_contact(&self) -> Vec<usize> {
        (0..self.forces.len())
            .filter(|&i| self.forces[i] < TOUCHING)
            .collect()
    }

    /// The touching fingers at the edge of their friction cones.
    pub fn sliding(&self) -> Vec<usize> {
        (0..self.forces.len())
            .filter(|&i| self.forces[i] >= TOUCHING && self.friction_use[i] >= Some(SLIDING))
            .collect()
    }

    /// The fingers whose true surface normal lay outside the friction cone about the planned
    /// one.
    pub fn misjudged_normals(&self) -> Vec<usize> {
        (0..self.normal_error_deg.len())
            .filter(|&i| self.normal_error_deg[i].is_some_and(|e| e > self.cone_deg()))
            .collect()
    }

    /// One line: how the object moved, and the causes seen (see the module documentation),
    /// e.g. "turned 15.3° about the line through contacts 0 and 1; fingers 2, 3 lost contact;
    /// finger 0 slides; finger 3's true normal 42.0° off the planned one (cone 26.6°)".
    pub fn cause(&self) -> String {
        let list = |v: &[usize]| {
            v.iter()
                .map(|i| i.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        };
        let fingers = |v: &[usize]| if v.len() == 1 { "finger" } else { "fingers" };
        let mut parts = vec![match self.pivot() {
            Some((a, b)) => format!(
                "turned {:.1}° about the line through contacts {a} and {b}",
                self.turn_deg()
            ),
            None => format!(
                "moved {:.1} mm and turned {:.1}°",
                self.drift_m * 1e3,
                self.turn_deg()
            ),
        }];
        let lost = self.lost_contact();
        if !lost.is_empty() {
            parts.push(format!("{} {} lost contact", fingers(&lost), list(&lost)));
        }
        let sliding = self.sliding();
        if !sliding.is_empty() {
            let verb = if sliding.len() == 1 {
                "slides"
            } else {
                "slide"
            };
            parts.push(format!("{} {} {verb}", fingers(&sliding), list(&sliding)));
        }
        for i in self.misjudged_normals() {
            if let Some(e) = self.normal_error_deg[i] {
                parts.push(format!(
                    "finger {i}'s true normal {e:.1}° off the planned one (cone {:.1}°)",
                    self.cone_deg()
                ));
            }
        }
        parts.join("; ")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Four contacts round the z axis; the object turned 16° about x, the line through
    /// contacts 0 and 2, and fingers 1 and 3 no longer touch.
    #[test]
    fn a_turn_about_two_contacts_is_a_pivot_and_the_causes_are_named() {
        let contacts: Vec<Vector3<f64>> = (0..4)
            .map(|k| {
                let a = std::f64::consts::FRAC_PI_2 * k as f64;
                Vector3::new(a.cos(), a.sin(), 0.0) * 0.04
            })
            .collect();
        let f = Failure {
            time_s: 1.5,
            contacts: contacts.clone(),
            forces: vec![5.0, 0.0, 4.0, 0.01],
            friction_use: vec![Some(0.97), None, Some(0.4), None],
            turn: UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 16f64.to_radians()),
            drift_m: 0.004,
            normal_error_deg: vec![Some(5.0), Some(40.0), Some(10.0), None],
            mu: 0.5,
        };
        assert_eq!(f.pivot(), Some((0, 2)));
        assert_eq!(f.lost_contact(), vec![1, 3]);
        assert_eq!(f.sliding(), vec![0]);
        assert_eq!(f.misjudged_normals(), vec![1]);
        assert_eq!(
            f.cause(),
            "turned 16.0° about the line through contacts 0 and 2; fingers 1, 3 lost contact; \
             finger 0 slides; finger 1's true normal 40.0° off the planned one (cone 26.6°)"
        );
        // a turn about z passes near no contact line: no pivot
        let g = Failure {
            time_s: 1.5,
            contacts,
            forces: vec![5.0; 4],
            friction_use: vec![Some(0.2); 4],
            turn: UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.3),
            drift_m: 0.012,
            normal_error_deg: vec![None; 4],
            mu: 0.5,
        };
        assert_eq!(g.pivot(), None);
        assert!(
            g.cause().starts_with("moved 12.0 mm and turned 17.2°"),
            "{}",
            g.cause()
        );
    }
}
