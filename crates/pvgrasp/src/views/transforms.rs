//! The `transforms.json` format (nerfstudio / instant-ngp): parsing with precise errors, and
//! writing.
//!
//! Intrinsics (`fl_x`, `fl_y`, `cx`, `cy`, `w`, `h`, `k1`, `k2`, `k3`, `p1`, `p2`) are read at the
//! top level and may be overridden inside each frame. `fl_y` defaults to `fl_x`, `cx`/`cy` to
//! the image centre, distortion to zero; instant-ngp's `camera_angle_x` (horizontal field of
//! view, radians) stands in for a missing `fl_x`. `transform_matrix` is camera-to-world in the
//! OpenGL camera convention, 4 × 4 (or 3 × 4, completed by [0, 0, 0, 1]). The pvgrasp extension
//! `table_plane` = [a, b, c, d] (a x + b y + c z + d = 0, unit normal pointing up) is optional.
//! Unknown keys are ignored, as nerfstudio does.

use crate::camera::{Camera, Distortion, Intrinsics};
use nalgebra::Matrix4;
use serde_json::{json, Map, Value};

/// One frame of a `transforms.json`: where its image and mask are, and its camera.
#[derive(Clone, Debug, PartialEq)]
pub struct FrameSpec {
    /// Image path, relative to the folder of `transforms.json`.
    pub file_path: String,
    /// Mask path, relative likewise, if given.
    pub mask_path: Option<String>,
    pub camera: Camera,
}

/// The content of a `transforms.json` that pvgrasp uses.
#[derive(Clone, Debug, PartialEq)]
pub struct Transforms {
    pub frames: Vec<FrameSpec>,
    /// The table plane [a, b, c, d], normalised so that (a, b, c) is a unit vector.
    pub table_plane: Option<[f64; 4]>,
}

/// A problem in a `transforms.json`, located by frame (index and `file_path`) and field.
#[derive(Debug, Clone, PartialEq)]
pub struct FieldError {
    pub frame: Option<(usize, String)>,
    pub message: String,
}

impl std::fmt::Display for FieldError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.frame {
            Some((i, p)) if !p.is_empty() => write!(f, "frame {i} ({p}): {}", self.message),
            Some((i, _)) => write!(f, "frame {i}: {}", self.message),
            None => f.write_str(&self.message),
        }
    }
}

fn err(message: impl Into<String>) -> FieldError {
    FieldError {
        frame: None,
        message: message.into(),
    }
}

fn number(obj: &Map<String, Value>, key: &str) -> Result<Option<f64>, FieldError> {
    match obj.get(key) {
        None | Some(Value::Null) => Ok(None),
        Some(Value::Number(n)) => {
            let x = n
                .as_f64()
                .ok_or_else(|| err(format!("`{key}` is not a number")))?;
            if !x.is_finite() {
                return Err(err(format!("`{key}` is not finite")));
            }
            Ok(Some(x))
        }
        Some(other) => Err(err(format!(
            "`{key}` must be a number, not {}",
            kind(other)
        ))),
    }
}

fn kind(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}

/// Intrinsic values as read so far (top level, then a frame's overrides).
#[derive(Clone, Copy, Default)]
struct PartialIntrinsics {
    values: [Option<f64>; 12],
}

const KEYS: [&str; 12] = [
    "fl_x",
    "fl_y",
    "cx",
    "cy",
    "w",
    "h",
    "k1",
    "k2",
    "k3",
    "p1",
    "p2",
    "camera_angle_x",
];

impl PartialIntrinsics {
    fn read(mut self, obj: &Map<String, Value>) -> Result<Self, FieldError> {
        for (slot, key) in self.values.iter_mut().zip(KEYS) {
            if let Some(x) = number(obj, key)? {
                *slot = Some(x);
            }
        }
        Ok(self)
    }

    fn resolve(&self) -> Result<Intrinsics, FieldError> {
        let [fl_x, fl_y, cx, cy, w, h, k1, k2, k3, p1, p2, angle_x] = self.values;
        let dim = |v: Option<f64>, key: &str| -> Result<u32, FieldError> {
            let x = v.ok_or_else(|| err(format!("`{key}` (image size in pixels) is missing")))?;
            if !(1.0..=65535.0).contains(&x) || x.fract() != 0.0 {
                return Err(err(format!(
                    "`{key}` = {x} is not a positive whole number of pixels"
                )));
            }
            Ok(x as u32)
        };
        let (width, height) = (dim(w, "w")?, dim(h, "h")?);
        let fx = match (fl_x, angle_x) {
            (Some(f), _) => f,
            (None, Some(a)) if a > 0.0 && a < std::f64::consts::PI => {
                0.5 * width as f64 / (0.5 * a).tan()
            }
            (None, Some(a)) => return Err(err(format!("`camera_angle_x` = {a} is not in (0, π)"))),
            (None, None) => return Err(err("`fl_x` (focal length in pixels) is missing")),
        };
        let fy = fl_y.unwrap_or(fx);
        for (key, f) in [("fl_x", fx), ("fl_y", fy)] {
            if f <= 0.0 {
                return Err(err(format!("`{key}` = {f} is not a positive focal length")));
            }
        }
        Ok(Intrinsics {
            fx,
            fy,
            cx: cx.unwrap_or(0.5 * width as f64),
            cy: cy.unwrap_or(0.5 * height as f64),
            width,
            height,
            distortion: Distortion {
                k1: k1.unwrap_or(0.0),
                k2: k2.unwrap_or(0.0),
                k3: k3.unwrap_or(0.0),
                p1: p1.unwrap_or(0.0),
                p2: p2.unwrap_or(0.0),
            },
        })
    }
}

const CAMERA_MODELS: [&str; 5] = [
    "OPENCV",
    "PINHOLE",
    "SIMPLE_PINHOLE",
    "SIMPLE_RADIAL",
    "RADIAL",
];

fn check_camera_model(obj: &Map<String, Value>) -> Result<(), FieldError> {
    match obj.get("camera_model") {
        None => Ok(()),
        Some(Value::String(m)) if CAMERA_MODELS.contains(&m.as_str()) => Ok(()),
        Some(Value::String(m)) => Err(err(format!(
            "camera_model {m:?} is not supported (supported: {})",
            CAMERA_MODELS.join(", ")
        ))),
        Some(other) => Err(err(format!(
            "`camera_model` must be a string, not {}",
            kind(other)
        ))),
    }
}

fn matrix(v: Option<&Value>) -> Result<Matrix4<f64>, FieldError> {
    let rows = match v {
        None => return Err(err("`transform_matrix` is missing")),
        Some(Value::Array(rows)) => rows,
        Some(other) => {
            return Err(err(format!(
                "`transform_matrix` must be an array, not {}",
                kind(other)
            )))
        }
    };
    if rows.len() != 4 && rows.len() != 3 {
        return Err(err(format!(
            "`transform_matrix` has {} rows, not 4",
            rows.len()
        )));
    }
    let mut m = Matrix4::identity();
    for (i, row) in rows.iter().enumerate() {
        let row = row.as_array().filter(|r| r.len() == 4).ok_or_else(|| {
            err(format!(
                "`transform_matrix` row {i} is not an array of 4 numbers"
            ))
        })?;
        for (j, x) in row.iter().enumerate() {
            m[(i, j)] = x.as_f64().ok_or_else(|| {
                err(format!(
                    "`transform_matrix` entry [{i}][{j}] is not a number"
                ))
            })?;
        }
    }
    Ok(m)
}

fn path_field(obj: &Map<String, Value>, key: &str) -> Result<Option<String>, FieldError> {
    match obj.get(key) {
        None | Some(Value::Null) => Ok(None),
        Some(Value::String(s)) if !s.is_empty() => Ok(Some(s.clone())),
        Some(Value::String(_)) => Err(err(format!("`{key}` is empty"))),
        Some(other) => Err(err(format!(
            "`{key}` must be a string, not {}",
            kind(other)
        ))),
    }
}

/// Parses the text of a `transforms.json`: structure, intrinsics (positive focal lengths,
/// whole image sizes), rigid poses, at least 3 frames, no two frames at the same pose.
pub fn parse_transforms(text: &str) -> Result<Transforms, FieldError> {
    let root: Value =
        serde_json::from_str(text).map_err(|e| err(format!("not valid JSON: {e}")))?;
    let top = root
        .as_object()
        .ok_or_else(|| err("the top level must be a JSON object"))?;
    check_camera_model(top)?;
    let base = PartialIntrinsics::default().read(top)?;
    let frames = match top.get("frames") {
        Some(Value::Array(f)) => f,
        None => return Err(err("`frames` is missing")),
        Some(other) => {
            return Err(err(format!(
                "`frames` must be an array, not {}",
                kind(other)
            )))
        }
    };
    let mut out = Vec::with_capacity(frames.len());
    for (i, f) in frames.iter().enumerate() {
        let name = f
            .get("file_path")
            .and_then(Value::as_str)
            .unwrap_or("")
            .to_string();
        let at = |e: FieldError| FieldError {
            frame: Some((i, name.clone())),
            message: e.message,
        };
        let obj = f
            .as_object()
            .ok_or_else(|| at(err("a frame must be a JSON object")))?;
        check_camera_model(obj).map_err(at)?;
        let intrinsics = base.read(obj).and_then(|p| p.resolve()).map_err(at)?;
        let file_path = path_field(obj, "file_path")
            .map_err(at)?
            .ok_or_else(|| at(err("`file_path` is missing")))?;
        let mask_path = path_field(obj, "mask_path").map_err(at)?;
        let m = matrix(obj.get("transform_matrix")).map_err(at)?;
        let camera = Camera::from_opengl_camera_to_world(intrinsics, &m)
            .map_err(|e| at(err(format!("`transform_matrix` {e}"))))?;
        out.push(FrameSpec {
            file_path,
            mask_path,
            camera,
        });
    }
    if out.len() < 3 {
        return Err(err(format!(
            "{} frames given: at least 3 views are needed",
            out.len()
        )));
    }
    for i in 0..out.len() {
        for j in i + 1..out.len() {
            let (a, b) = (&out[i].camera, &out[j].camera);
            let dc = (a.centre() - b.centre()).norm();
            let da = a
                .world_to_camera
                .rotation
                .angle_to(&b.world_to_camera.rotation);
            if dc < 1e-6 && da < 1e-6 {
                return Err(FieldError {
                    frame: Some((j, out[j].file_path.clone())),
                    message: format!("has the same pose as frame {i} ({})", out[i].file_path),
                });
            }
        }
    }
    let table_plane = match top.get("table_plane") {
        None | Some(Value::Null) => None,
        Some(v) => Some(plane(v)?),
    };
    Ok(Transforms {
        frames: out,
        table_plane,
    })
}

fn plane(v: &Value) -> Result<[f64; 4], FieldError> {
    let bad = || err("`table_plane` must be an array of 4 finite numbers [a, b, c, d]");
    let a = v.as_array().filter(|a| a.len() == 4).ok_or_else(bad)?;
    let p: Vec<f64> = a
        .iter()
        .map(|x| x.as_f64().filter(|x| x.is_finite()).ok_or_else(bad))
        .collect::<Result<_, _>>()?;
    let n = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
    if n < 1e-9 {
        return Err(err("`table_plane` has a zero normal (a, b, c)"));
    }
    Ok([p[0] / n, p[1] / n, p[2] / n, p[3] / n])
}

fn intrinsics_json(i: &Intrinsics) -> Map<String, Value> {
    let d = &i.distortion;
    let v = json!({
        "camera_model": "OPENCV",
        "fl_x": i.fx, "fl_y": i.fy, "cx": i.cx, "cy": i.cy, "w": i.width, "h": i.height,
        "k1": d.k1, "k2": d.k2, "k3": d.k3, "p1": d.p1, "p2": d.p2,
    });
    v.as_object().cloned().expect("an object")
}

/// The JSON of `t`: shared intrinsics at the top level when every frame has the same ones
/// (else in each frame), frames in order, the table plane, and `extra` top-level keys.
pub fn transforms_json(t: &Transforms, extra: Map<String, Value>) -> Value {
    let shared = t
        .frames
        .first()
        .map(|f| f.camera.intrinsics)
        .filter(|i| t.frames.iter().all(|f| f.camera.intrinsics == *i));
    let mut top = shared.as_ref().map(intrinsics_json).unwrap_or_default();
    let frames: Vec<Value> = t
        .frames
        .iter()
        .map(|f| {
            let mut o = if shared.is_some() {
                Map::new()
            } else {
                intrinsics_json(&f.camera.intrinsics)
            };
            o.insert("file_path".into(), json!(f.file_path));
            if let Some(m) = &f.mask_path {
                o.insert("mask_path".into(), json!(m));
            }
            let m = f.camera.opengl_camera_to_world();
            let rows: Vec<Vec<f64>> = (0..4)
                .map(|i| (0..4).map(|j| m[(i, j)]).collect())
                .collect();
            o.insert("transform_matrix".into(), json!(rows));
            Value::Object(o)
        })
        .collect();
    top.insert("frames".into(), Value::Array(frames));
    if let Some(p) = t.table_plane {
        top.insert("table_plane".into(), json!(p));
    }
    top.extend(extra);
    Value::Object(top)
}
