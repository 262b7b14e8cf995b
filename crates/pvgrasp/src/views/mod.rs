//! Posed views: `transforms.json` with its images and masks, read and validated.
//!
//! [`load`] reads a `transforms.json` (or the folder holding one), checks every frame (see
//! [`transforms::parse_transforms`]), and decodes the images (and masks, on request) in
//! parallel, checking that each has the size its intrinsics give. Every error names the file,
//! and the frame and field where there is one.

pub mod transforms;

pub use transforms::{parse_transforms, transforms_json, FieldError, FrameSpec, Transforms};

use image::{GrayImage, RgbImage};
use rayon::prelude::*;
use std::path::{Path, PathBuf};

/// A problem with a set of posed views: which file, and what is wrong with it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}: {detail}", file.display())]
pub struct ViewsError {
    /// The `transforms.json` (or the image or mask file) concerned.
    pub file: PathBuf,
    pub detail: String,
}

/// One view: its camera, its RGB image (unless only the masks were read) and, when loaded,
/// its mask (255 object, 0 background).
#[derive(Clone, Debug)]
pub struct Frame {
    pub spec: FrameSpec,
    pub image: Option<RgbImage>,
    pub mask: Option<GrayImage>,
}

/// A set of posed views.
#[derive(Clone, Debug)]
pub struct Views {
    /// The `transforms.json` they came from.
    pub source: PathBuf,
    pub frames: Vec<Frame>,
    /// The table plane [a, b, c, d] with unit upward normal, if the file gives one.
    pub table_plane: Option<[f64; 4]>,
}

/// What to read.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LoadOptions {
    /// Read each frame's `mask_path` (required in every frame when set).
    pub masks: bool,
    /// With `masks`: do not read (or decode) the images, which the masks stand in for.
    pub masks_only: bool,
}

/// The `transforms.json` a VIEWS argument names: the file itself or the one in a folder.
pub fn transforms_path(views: &Path) -> PathBuf {
    if views.is_dir() {
        views.join("transforms.json")
    } else {
        views.to_path_buf()
    }
}

fn read_image(path: &Path) -> Result<image::DynamicImage, String> {
    let reader = image::ImageReader::open(path)
        .map_err(|e| format!("cannot open: {e}"))?
        .with_guessed_format()
        .map_err(|e| format!("cannot read: {e}"))?;
    reader
        .decode()
        .map_err(|e| format!("cannot decode image: {e}"))
}

/// Reads and validates the views named by `views` (a `transforms.json` or its folder).
pub fn load(views: &Path, opts: LoadOptions) -> Result<Views, ViewsError> {
    let source = transforms_path(views);
    let fail = |detail: String| ViewsError {
        file: source.clone(),
        detail,
    };
    let text = std::fs::read_to_string(&source).map_err(|e| fail(format!("cannot read: {e}")))?;
    let parsed = parse_transforms(&text).map_err(|e| fail(e.to_string()))?;
    let root = source.parent().map(Path::to_path_buf).unwrap_or_default();
    let frames: Vec<Result<Frame, ViewsError>> = parsed
        .frames
        .into_par_iter()
        .enumerate()
        .map(|(i, spec)| {
            let at = |what: &str, detail: String| ViewsError {
                file: source.clone(),
                detail: format!("frame {i} ({}): {what}: {detail}", spec.file_path),
            };
            let (w, h) = (spec.camera.intrinsics.width, spec.camera.intrinsics.height);
            // reads `rel` as the frame's `what` and checks that it is w x h
            let read_sized = |what: &str, rel: &str| {
                let path = root.join(rel);
                let img =
                    read_image(&path).map_err(|e| at(what, format!("{}: {e}", path.display())))?;
                if (img.width(), img.height()) != (w, h) {
                    let size = format!("is {}x{}, but w x h is {w}x{h}", img.width(), img.height());
                    return Err(at(what, size));
                }
                Ok(img)
            };
            let image = if opts.masks && opts.masks_only {
                None
            } else {
                Some(read_sized("image", &spec.file_path)?.to_rgb8())
            };
            let mask = if opts.masks {
                let rel = spec
                    .mask_path
                    .as_ref()
                    .ok_or_else(|| at("mask_path", "is missing (masks were asked for)".into()))?;
                Some(read_sized("mask", rel)?.to_luma8())
            } else {
                None
            };
            Ok(Frame { spec, image, mask })
        })
        .collect();
    let frames = frames.into_iter().collect::<Result<Vec<_>, _>>()?;
    Ok(Views {
        source,
        frames,
        table_plane: parsed.table_plane,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::Intrinsics;
    use crate::stations::StationLayout;
    use crate::Vec3;

    fn sample() -> Transforms {
        let i = Intrinsics::from_vertical_fov(64, 48, 0.7);
        let frames = StationLayout::paper13()
            .cameras(i, Vec3::new(0.0, 0.0, 0.05), 0.3)
            .into_iter()
            .enumerate()
            .map(|(k, camera)| FrameSpec {
                file_path: format!("images/{k:03}.png"),
                mask_path: Some(format!("masks/{k:03}.png")),
                camera,
            })
            .collect();
        Transforms {
            frames,
            table_plane: Some([0.0, 0.0, 1.0, 0.0]),
        }
    }

    #[test]
    fn written_transforms_parse_back_to_the_same_cameras() {
        let t = sample();
        let text = transforms_json(&t, Default::default()).to_string();
        let back = parse_transforms(&text).unwrap();
        assert_eq!(back.frames.len(), 13);
        assert_eq!(back.table_plane, t.table_plane);
        let p = Vec3::new(0.01, 0.02, 0.03);
        for (a, b) in t.frames.iter().zip(&back.frames) {
            assert_eq!(a.file_path, b.file_path);
            assert!((a.camera.project(&p).unwrap() - b.camera.project(&p).unwrap()).norm() < 1e-9);
        }
    }

    fn reject(text: &str, needle: &str) {
        let e = parse_transforms(text).unwrap_err().to_string();
        assert!(e.contains(needle), "{e:?} lacks {needle:?}");
    }

    #[test]
    fn malformed_files_are_rejected_with_the_frame_and_field() {
        let good = transforms_json(&sample(), Default::default());
        let with = |f: &dyn Fn(&mut serde_json::Value)| {
            let mut v = good.clone();
            f(&mut v);
            v.to_string()
        };
        reject("{", "not valid JSON");
        reject("[]", "top level");
        reject(
            &with(&|v| v["fl_x"] = (-3.0).into()),
            "positive focal length",
        );
        reject(
            &with(&|v| v["frames"][4]["fl_y"] = 0.0.into()),
            "frame 4 (images/004.png): `fl_y`",
        );
        reject(
            &with(&|v| v["frames"][2]["transform_matrix"][0][0] = 2.0.into()),
            "frame 2 (images/002.png): `transform_matrix` is not rigid",
        );
        reject(
            &with(&|v| v["frames"][1]["transform_matrix"][1][1] = "x".into()),
            "entry [1][1]",
        );
        reject(
            &with(&|v| v["frames"][6] = v["frames"][3].clone()),
            "frame 6 (images/003.png): has the same pose as frame 3",
        );
        reject(
            &with(&|v| v["frames"].as_array_mut().unwrap().truncate(2)),
            "at least 3 views",
        );
        reject(
            &with(&|v| {
                v.as_object_mut().unwrap().remove("w");
            }),
            "`w`",
        );
        reject(&with(&|v| v["h"] = 10.5.into()), "whole number");
        reject(
            &with(&|v| v["camera_model"] = "OPENCV_FISHEYE".into()),
            "not supported",
        );
        reject(
            &with(&|v| v["table_plane"] = serde_json::json!([0, 0, 0, 1])),
            "zero normal",
        );
        reject(
            &with(&|v| {
                v["frames"][0].as_object_mut().unwrap().remove("file_path");
            }),
            "`file_path` is missing",
        );
    }

    #[test]
    fn instant_ngp_camera_angle_stands_in_for_the_focal_length() {
        let mut v = transforms_json(&sample(), Default::default());
        let o = v.as_object_mut().unwrap();
        o.remove("fl_x");
        o.remove("fl_y");
        o.insert(
            "camera_angle_x".into(),
            (2.0f64 * (32.0f64 / 100.0).atan()).into(),
        );
        let t = parse_transforms(&v.to_string()).unwrap();
        assert!((t.frames[0].camera.intrinsics.fx - 100.0).abs() < 1e-9);
    }
}
