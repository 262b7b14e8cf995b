//! The `pvgrasp` command end to end: outputs, determinism, and clear errors (exit status 2,
//! one `error:` line naming the file, frame and field, no output left behind) for bad input.

mod common;

use common::{fails, plan, plan_fails, pvgrasp, s, small_views, temp};
use std::path::Path;

#[test]
fn render_is_bit_identical_for_a_seed_and_segment_writes_masks_and_boxes() {
    let dir = temp("render");
    let views = small_views(&dir);
    let t: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(views.join("transforms.json")).unwrap())
            .unwrap();
    assert_eq!(t["frames"].as_array().unwrap().len(), 13);
    assert_eq!(t["table_plane"], serde_json::json!([0.0, 0.0, 1.0, 0.0]));
    let again = dir.join("again");
    assert_eq!(
        pvgrasp(&[
            "render",
            "builtin:box",
            "--out",
            s(&again),
            "--size",
            "400x300"
        ])
        .0,
        0
    );
    for f in ["transforms.json", "images/004.png", "masks/011.png"] {
        assert_eq!(
            std::fs::read(views.join(f)).unwrap(),
            std::fs::read(again.join(f)).unwrap(),
            "{f}"
        );
    }
    let other = dir.join("other");
    let args = [
        "render",
        "builtin:box",
        "--out",
        s(&other),
        "--size",
        "400x300",
        "--seed",
        "9",
    ];
    assert_eq!(pvgrasp(&args).0, 0);
    assert_ne!(
        std::fs::read(views.join("images/004.png")).unwrap(),
        std::fs::read(other.join("images/004.png")).unwrap()
    );

    let seg = dir.join("seg");
    let (code, _, err) = pvgrasp(&["segment", s(&views), "--out", s(&seg)]);
    assert_eq!(code, 0, "{err}");
    let boxes: Vec<[u32; 4]> =
        serde_json::from_str(&std::fs::read_to_string(seg.join("boxes.json")).unwrap()).unwrap();
    assert_eq!(boxes.len(), 13);
    let given = dir.join("given");
    assert_eq!(
        pvgrasp(&[
            "segment",
            s(&views.join("transforms.json")),
            "--out",
            s(&given),
            "--use-masks"
        ])
        .0,
        0
    );
    let exact: Vec<[u32; 4]> =
        serde_json::from_str(&std::fs::read_to_string(given.join("boxes.json")).unwrap()).unwrap();
    for (a, b) in boxes.iter().zip(&exact) {
        for k in 0..4 {
            assert!((a[k] as i64 - b[k] as i64).abs() <= 4, "{a:?} vs {b:?}");
        }
        assert!(a[0] < a[2] && a[1] < a[3]);
    }
    for k in 0..13 {
        assert!(seg.join(format!("masks/{k:03}.png")).exists());
    }
    std::fs::remove_dir_all(&dir).ok();
}

fn edit(views: &Path, f: impl Fn(&mut serde_json::Value)) {
    let p = views.join("transforms.json");
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap();
    f(&mut v);
    std::fs::write(&p, v.to_string()).unwrap();
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        if e.file_type().unwrap().is_dir() {
            copy_dir(&e.path(), &to.join(e.file_name()));
        } else {
            std::fs::copy(e.path(), to.join(e.file_name())).unwrap();
        }
    }
}

#[test]
fn bad_views_give_one_clear_error_and_no_output() {
    let dir = temp("bad");
    let good = small_views(&dir);
    let out = dir.join("out");
    let case = |name: &str, change: &dyn Fn(&Path), extra: &[&str], needle: &str| {
        let v = dir.join(name);
        copy_dir(&good, &v);
        change(&v);
        let mut args = vec!["segment", s(&v), "--out", s(&out)];
        args.extend_from_slice(extra);
        let line = fails(&args, &out, needle);
        assert!(line.contains("transforms.json"), "{line}");
    };
    case(
        "missing",
        &|v| std::fs::remove_file(v.join("images/003.png")).unwrap(),
        &[],
        "frame 3 (images/003.png): image",
    );
    case(
        "truncated",
        &|v| {
            let p = v.join("images/005.png");
            let b = std::fs::read(&p).unwrap();
            std::fs::write(&p, &b[..b.len() / 2]).unwrap();
        },
        &[],
        "frame 5 (images/005.png): image",
    );
    case(
        "corrupt",
        &|v| std::fs::write(v.join("images/001.png"), b"not an image at all").unwrap(),
        &[],
        "frame 1 (images/001.png)",
    );
    case(
        "size",
        &|v| edit(v, |t| t["w"] = 640.into()),
        &[],
        "frame 0 (images/000.png): image: is 400x300, but w x h is 640x300",
    );
    case(
        "rigid",
        &|v| edit(v, |t| t["frames"][2]["transform_matrix"][0][1] = 0.5.into()),
        &[],
        "frame 2 (images/002.png): `transform_matrix` is not rigid",
    );
    case(
        "focal",
        &|v| edit(v, |t| t["frames"][4]["fl_x"] = 0.0.into()),
        &[],
        "frame 4 (images/004.png): `fl_x` = 0 is not a positive focal length",
    );
    case(
        "few",
        &|v| {
            edit(v, |t| {
                t["frames"].as_array_mut().unwrap().truncate(2);
            })
        },
        &[],
        "at least 3 views",
    );
    case(
        "same",
        &|v| {
            edit(v, |t| {
                t["frames"][9]["transform_matrix"] = t["frames"][8]["transform_matrix"].clone()
            })
        },
        &[],
        "frame 9 (images/009.png): has the same pose as frame 8",
    );
    case(
        "json",
        &|v| std::fs::write(v.join("transforms.json"), "{\"frames\": [").unwrap(),
        &[],
        "not valid JSON",
    );
    case(
        "nomask",
        &|v| std::fs::remove_file(v.join("masks/007.png")).unwrap(),
        &["--use-masks"],
        "frame 7 (images/007.png): mask",
    );
    case(
        "empty",
        &|v| {
            let img = image::RgbImage::from_pixel(400, 300, image::Rgb([90, 120, 160]));
            img.save(v.join("images/006.png")).unwrap();
        },
        &[],
        "frame 6 (images/006.png): the silhouette is empty",
    );
    case(
        "border",
        &|v| {
            image::GrayImage::from_pixel(400, 300, image::Luma([255]))
                .save(v.join("masks/010.png"))
                .unwrap();
        },
        &["--use-masks"],
        "frame 10 (images/010.png): the silhouette touches the image border",
    );
    fails(
        &["segment", s(&dir.join("nowhere")), "--out", s(&out)],
        &out,
        "nowhere",
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_render_arguments_and_meshes_give_one_clear_error() {
    let dir = temp("render-bad");
    let out = dir.join("out");
    fails(
        &["render", s(&dir.join("none.obj")), "--out", s(&out)],
        &out,
        "none.obj",
    );
    std::fs::write(dir.join("x.dae"), "x").unwrap();
    fails(
        &["render", s(&dir.join("x.dae")), "--out", s(&out)],
        &out,
        "unsupported mesh format",
    );
    std::fs::write(dir.join("bad.obj"), "v 0 0 0\nv 1 0 0\nf 1 2 7\n").unwrap();
    fails(
        &["render", s(&dir.join("bad.obj")), "--out", s(&out)],
        &out,
        "bad.obj",
    );
    std::fs::write(
        dir.join("bad.ply"),
        "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nend_header\n1\n",
    )
    .unwrap();
    fails(
        &["render", s(&dir.join("bad.ply")), "--out", s(&out)],
        &out,
        "bad.ply",
    );
    std::fs::write(dir.join("bad.stl"), [0u8; 90]).unwrap();
    fails(
        &["render", s(&dir.join("bad.stl")), "--out", s(&out)],
        &out,
        "bad.stl",
    );
    fails(
        &["render", "builtin:dragon", "--out", s(&out)],
        &out,
        "no such built-in object",
    );
    fails(
        &[
            "render",
            "builtin:box",
            "--out",
            s(&out),
            "--stations",
            "ring:3@95",
        ],
        &out,
        "invalid station layout",
    );
    fails(
        &["render", "builtin:box", "--out", s(&out), "--fov-deg", "1"],
        &out,
        "--fov-deg",
    );
    let (code, _, err) = pvgrasp(&["render", "builtin:box", "--out", s(&out), "--size", "12x9"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.starts_with("error: "));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn plan_reconstructs_a_closed_surface_and_writes_the_reconstruction_block() {
    let dir = temp("plan");
    let views = small_views(&dir);
    let out = dir.join("plan");
    let g = plan(&views, &out, &[]);
    assert_eq!(g["reconstruction"]["points"], 1523);
    assert_eq!(g["reconstruction"]["converged"], true);
    assert_eq!(g["reconstruction"]["surface"], "surface.ply");
    // the built-in box is 6 x 5 x 7 cm = 210 cm³; its visual hull from 13 views is a little larger
    let volume = g["object"]["volume"].as_f64().unwrap();
    assert!((2.0e-4..2.6e-4).contains(&volume), "volume {volume}");
    let c = &g["object"]["center_of_mass"];
    assert!(
        c[0].as_f64().unwrap().abs() < 0.003 && (c[2].as_f64().unwrap() - 0.035).abs() < 0.004,
        "{c}"
    );
    let ply = std::fs::read(out.join("surface.ply")).unwrap();
    let mesh = pvgrasp::mesh::load::parse_ply(&ply).unwrap();
    assert_eq!(mesh.vertices.len(), 1523);
    assert_eq!(mesh.triangles.len(), 2 * 39 * 39);
    // the grasp: three contacts on the surface, the hand's 16 joints, the planner's end
    let contacts = g["contacts"].as_array().unwrap();
    assert_eq!(contacts.len(), 3);
    assert_eq!(contacts[0]["finger"], "f0");
    assert_eq!(g["hand"]["name"], "pvhand");
    assert_eq!(g["hand"]["joints"].as_object().unwrap().len(), 16);
    let q = &g["hand"]["palm_pose"]["rotation_xyzw"];
    let norm: f64 = (0..4).map(|k| q[k].as_f64().unwrap().powi(2)).sum();
    assert!((norm - 1.0).abs() < 1e-9, "{q}");
    assert!(
        g["planner"]["ik_residual"].as_f64().unwrap() < 1e-3,
        "{}",
        g["planner"]
    );
    assert!(g["planner"]["termination"].is_string());
    assert!(g["timing_ms"]["planning"].as_f64().unwrap() > 0.0);
    for c in contacts {
        let p: Vec<f64> = (0..3).map(|k| c["position"][k].as_f64().unwrap()).collect();
        let n: f64 = (0..3)
            .map(|k| c["normal"][k].as_f64().unwrap().powi(2))
            .sum();
        assert!((n - 1.0).abs() < 1e-9, "{c}");
        // on the box's hull: within a few mm of the 6 x 5 x 7 cm box
        assert!(
            p[0].abs() < 0.035 && p[1].abs() < 0.03 && p[2] > 0.0 && p[2] < 0.075,
            "{c}"
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn plan_takes_fingers_gains_and_a_config_file_and_rejects_bad_ones() {
    let dir = temp("plan-fingers");
    let views = small_views(&dir);
    let out = dir.join("four");
    let config = dir.join("planner.toml");
    std::fs::write(
        &config,
        "fingers = [\"f0\", \"f1\", \"f2\", \"f3\"]\n[gains]\nk_cm = 0.5\n",
    )
    .unwrap();
    let g = plan(&views, &out, &["--config", s(&config)]);
    assert_eq!(g["contacts"].as_array().unwrap().len(), 4);
    assert_eq!(g["planner"]["gains"]["k_cm"], 0.5);
    // a flag overrides the file
    let out = dir.join("k0");
    let g = plan(&views, &out, &["--config", s(&config), "--k-cm", "0"]);
    assert_eq!(g["planner"]["gains"]["k_cm"], 0.0);
    let bad = dir.join("bad");
    std::fs::write(dir.join("typo.toml"), "[gains]\nk_cmm = 1\n").unwrap();
    for (args, needle) in [
        (vec!["--fingers", "9"], "--fingers"),
        (vec!["--finger-set", "f0,thumb,f2"], "no finger \"thumb\""),
        (vec!["--config", s(&dir.join("typo.toml"))], "k_cmm"),
        (vec!["--config", s(&dir.join("none.toml"))], "none.toml"),
    ] {
        plan_fails(&views, &bad, &args, needle);
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn plan_offers_the_papers_integrator_and_the_attraction_and_rejects_bad_values() {
    let dir = temp("plan-options");
    let views = small_views(&dir);
    let mut volumes = Vec::new();
    for (name, extra) in [
        ("relaxation", vec![]),
        ("euler", vec!["--membrane", "euler"]),
        ("attraction", vec!["--attraction", "0.01"]),
    ] {
        let g = plan(&views, &dir.join(name), &extra);
        let r = &g["reconstruction"];
        assert_eq!(r["converged"], true, "{name}");
        let expected = if name == "euler" {
            "euler"
        } else {
            "relaxation"
        };
        assert_eq!(r["integrator"], expected);
        let steps = r["iterations"].as_u64().unwrap();
        // the relaxation's sweeps against the paper's thousands of Euler steps
        assert_eq!(steps > 1000, name == "euler", "{name}: {steps} steps");
        volumes.push(g["object"]["volume"].as_f64().unwrap());
    }
    // the same object whichever way: volumes within 5 % (the Euler membrane stays a little
    // further off the box's edges)
    for v in &volumes {
        assert!((v / volumes[0] - 1.0).abs() < 0.05, "{volumes:?}");
    }
    let out = dir.join("bad");
    for arg in ["--attraction=-1", "--attraction=nan", "--membrane=implicit"] {
        let flag = arg.split('=').next().unwrap();
        plan_fails(&views, &out, &[arg], flag);
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn plan_reports_views_that_bound_no_region() {
    let dir = temp("plan-bad");
    let views = small_views(&dir);
    // every frame the first (top) one again, 1 mm apart, and no table: the pyramids share a
    // region without end below the object
    for k in 1..13 {
        std::fs::copy(
            views.join("masks/000.png"),
            views.join(format!("masks/{k:03}.png")),
        )
        .unwrap();
    }
    edit(&views, |t| {
        let first = t["frames"][0]["transform_matrix"].clone();
        for (k, f) in t["frames"].as_array_mut().unwrap().iter_mut().enumerate() {
            let mut m = first.clone();
            m[0][3] = (m[0][3].as_f64().unwrap() + 0.001 * k as f64).into();
            f["transform_matrix"] = m;
        }
        t.as_object_mut().unwrap().remove("table_plane");
    });
    let out = dir.join("plan");
    let line = plan_fails(&views, &out, &[], "preshaping failed");
    assert!(
        line.contains("unbounded") || line.contains("no common region"),
        "{line}"
    );
    std::fs::remove_dir_all(&dir).ok();
}
