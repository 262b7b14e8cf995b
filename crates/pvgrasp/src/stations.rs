//! Camera station layouts on the acquisition sphere (§III-A, Fig. 3).
//!
//! The camera moves on a sphere of radius r centred at the object's estimated centroid P and
//! stops at stations: optionally one top view looking straight down, then rings of equally
//! spaced stations at a fixed elevation, every one looking at P.
//!
//! Grammar of a layout SPEC (`--stations`): parts joined by `+`, each `top` or
//! `ring:N@ELEV[/AZ]` — N stations at elevation ELEV degrees, the first at azimuth AZ degrees
//! (default 0), measured from +x toward +y. `paper13` is `top+ring:6@60+ring:6@20/30`: the
//! paper's n_img = 13 views (§VII-A), the second ring turned by 30° against the first.

use crate::camera::{Camera, Intrinsics};
use crate::Vec3;
use std::fmt;
use std::str::FromStr;

/// One part of a station layout.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StationPart {
    /// One view from straight above P.
    Top,
    /// `count` views equally spaced in azimuth at `elevation_deg` above the horizontal, the
    /// first at `azimuth_deg`.
    Ring {
        count: u32,
        elevation_deg: f64,
        azimuth_deg: f64,
    },
}

/// A layout of camera stations: the parts in order.
#[derive(Clone, Debug, PartialEq)]
pub struct StationLayout {
    pub parts: Vec<StationPart>,
}

/// A station as a direction on the unit sphere around P.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Station {
    /// Azimuth from +x toward +y (radians).
    pub azimuth: f64,
    /// Elevation above the horizontal (radians); π/2 is the top view.
    pub elevation: f64,
}

impl Station {
    /// The unit vector from P toward the station.
    pub fn direction(&self) -> Vec3 {
        let (se, ce) = self.elevation.sin_cos();
        let (sa, ca) = self.azimuth.sin_cos();
        Vec3::new(ce * ca, ce * sa, se)
    }
}

impl StationLayout {
    /// The paper's 13-view layout.
    pub fn paper13() -> Self {
        "top+ring:6@60+ring:6@20/30"
            .parse()
            .expect("the built-in layout parses")
    }

    /// Every station in order.
    pub fn stations(&self) -> Vec<Station> {
        let mut out = Vec::new();
        for part in &self.parts {
            match *part {
                StationPart::Top => out.push(Station {
                    azimuth: 0.0,
                    elevation: std::f64::consts::FRAC_PI_2,
                }),
                StationPart::Ring {
                    count,
                    elevation_deg,
                    azimuth_deg,
                } => {
                    for k in 0..count {
                        let az = azimuth_deg + 360.0 * k as f64 / count as f64;
                        out.push(Station {
                            azimuth: az.to_radians(),
                            elevation: elevation_deg.to_radians(),
                        });
                    }
                }
            }
        }
        out
    }

    /// The cameras at every station on the sphere of `radius` (m) about `centre`, each looking
    /// at the centre.
    pub fn cameras(&self, intrinsics: Intrinsics, centre: Vec3, radius: f64) -> Vec<Camera> {
        self.stations()
            .iter()
            .map(|s| Camera::look_at(intrinsics, centre + radius * s.direction(), centre))
            .collect()
    }
}

/// Why a station SPEC does not parse.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("invalid station layout {spec:?}: {reason} (expected e.g. `paper13` or `top+ring:6@60+ring:6@20/30`)")]
pub struct StationsError {
    pub spec: String,
    pub reason: String,
}

impl FromStr for StationLayout {
    type Err = StationsError;

    fn from_str(spec: &str) -> Result<Self, Self::Err> {
        let err = |reason: String| StationsError {
            spec: spec.to_string(),
            reason,
        };
        if spec.trim() == "paper13" {
            return Ok(Self::paper13());
        }
        let mut parts = Vec::new();
        for raw in spec.split('+') {
            let p = raw.trim();
            if p == "top" {
                parts.push(StationPart::Top);
                continue;
            }
            let body = p
                .strip_prefix("ring:")
                .ok_or_else(|| err(format!("unknown part {p:?}")))?;
            let (count, rest) = body
                .split_once('@')
                .ok_or_else(|| err(format!("{p:?} lacks `@ELEV`")))?;
            let (elev, az) = match rest.split_once('/') {
                Some((e, a)) => (e, Some(a)),
                None => (rest, None),
            };
            let count: u32 = count
                .parse()
                .map_err(|_| err(format!("{count:?} is not a station count")))?;
            let elevation_deg: f64 = elev
                .parse()
                .map_err(|_| err(format!("{elev:?} is not an elevation in degrees")))?;
            let azimuth_deg: f64 = match az {
                Some(a) => a
                    .parse()
                    .map_err(|_| err(format!("{a:?} is not an azimuth")))?,
                None => 0.0,
            };
            if count == 0 || count > 360 {
                return Err(err(format!("a ring needs 1 to 360 stations, not {count}")));
            }
            if !(elevation_deg > 0.0 && elevation_deg < 90.0) {
                return Err(err(format!(
                    "ring elevation {elevation_deg}° must lie strictly between 0 and 90 (use `top` for 90)"
                )));
            }
            if !azimuth_deg.is_finite() {
                return Err(err("the azimuth must be finite".into()));
            }
            parts.push(StationPart::Ring {
                count,
                elevation_deg,
                azimuth_deg,
            });
        }
        let layout = Self { parts };
        if layout.stations().len() < 3 {
            return Err(err("at least 3 stations are needed".into()));
        }
        Ok(layout)
    }
}

impl fmt::Display for StationLayout {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let s: Vec<String> = self
            .parts
            .iter()
            .map(|p| match *p {
                StationPart::Top => "top".to_string(),
                StationPart::Ring {
                    count,
                    elevation_deg,
                    azimuth_deg,
                } => {
                    if azimuth_deg == 0.0 {
                        format!("ring:{count}@{elevation_deg}")
                    } else {
                        format!("ring:{count}@{elevation_deg}/{azimuth_deg}")
                    }
                }
            })
            .collect();
        f.write_str(&s.join("+"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper13_has_a_top_view_and_two_turned_rings() {
        let s = StationLayout::paper13().stations();
        assert_eq!(s.len(), 13);
        assert!((s[0].elevation - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        assert!(s[1..7]
            .iter()
            .all(|x| (x.elevation.to_degrees() - 60.0).abs() < 1e-9));
        assert!(s[7..]
            .iter()
            .all(|x| (x.elevation.to_degrees() - 20.0).abs() < 1e-9));
        assert!((s[7].azimuth.to_degrees() - 30.0).abs() < 1e-9);
        assert!((s[2].azimuth.to_degrees() - 60.0).abs() < 1e-9);
    }

    #[test]
    fn specs_parse_print_and_reject() {
        let l: StationLayout = "top+ring:8@45+ring:8@15/22.5".parse().unwrap();
        assert_eq!(l.stations().len(), 17);
        assert_eq!(l.to_string().parse::<StationLayout>().unwrap(), l);
        for bad in [
            "",
            "ring:0@30",
            "ring:4@90",
            "ring:4",
            "top+ring:x@10",
            "side",
            "top",
            "ring:2@10",
        ] {
            assert!(bad.parse::<StationLayout>().is_err(), "{bad:?} accepted");
        }
    }

    #[test]
    fn every_camera_looks_at_the_centre_from_the_sphere() {
        let i = Intrinsics::from_vertical_fov(640, 480, 0.7);
        let c = Vec3::new(0.01, -0.02, 0.05);
        for cam in StationLayout::paper13().cameras(i, c, 0.3) {
            assert!(((cam.centre() - c).norm() - 0.3).abs() < 1e-12);
            let p = cam.project(&c).unwrap();
            assert!((p.x - 320.0).abs() < 1e-9 && (p.y - 240.0).abs() < 1e-9);
        }
    }
}
