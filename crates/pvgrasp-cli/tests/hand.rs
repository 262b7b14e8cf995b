//! `pvgrasp hand`: the built-in hand and a URDF hand as JSON, and one clear error for bad
//! hands (exit status 2, one `error:` line, nothing on stdout).

mod common;

use common::{pvgrasp, s, temp};
use std::path::PathBuf;

fn tri_hand_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../pvgrasp/tests/data/tri_hand")
}

#[test]
fn hand_prints_the_builtin_and_a_urdf_hand_as_json() {
    let (code, out, err) = pvgrasp(&["hand"]);
    assert_eq!(code, 0, "{err}");
    let h: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(h["name"], "pvhand");
    assert_eq!(h["fingers"].as_array().unwrap().len(), 4);
    let joints: usize = h["fingers"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["joints"].as_array().unwrap().len())
        .sum();
    assert_eq!(joints, 16);
    let ws = &h["fingers"][0]["workspace"];
    assert!(ws["max"][0].as_f64().unwrap() > 0.09, "{ws}");
    let toml = tri_hand_dir().join("tri_hand.toml");
    let (code, out, err) = pvgrasp(&["hand", "--hand", s(&toml)]);
    assert_eq!(code, 0, "{err}");
    let h: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(h["name"], "tri_hand");
    assert_eq!(h["fingers"][1]["name"], "thumb");
    // the continuous joint has no position limits
    assert_eq!(
        h["fingers"][2]["joints"][0]["lower"],
        serde_json::Value::Null
    );
}

#[test]
fn bad_hands_give_one_clear_error() {
    let dir = temp("hand-bad");
    let urdf = std::fs::read_to_string(tri_hand_dir().join("tri_hand.urdf")).unwrap();
    let toml = std::fs::read_to_string(tri_hand_dir().join("tri_hand.toml")).unwrap();
    let case = |name: &str, toml: &str, urdf: &str, needle: &str| {
        let d = dir.join(name);
        std::fs::create_dir_all(&d).unwrap();
        std::fs::write(d.join("tri_hand.urdf"), urdf).unwrap();
        std::fs::write(d.join("hand.toml"), toml).unwrap();
        let (code, out, err) = pvgrasp(&["hand", "--hand", s(&d.join("hand.toml"))]);
        assert_eq!(code, 2, "{name}: {err}");
        assert!(out.is_empty(), "{name}: printed {out}");
        let lines: Vec<&str> = err.lines().collect();
        assert_eq!(lines.len(), 1, "{name}: {err}");
        assert!(
            lines[0].starts_with("error: ") && lines[0].contains(needle),
            "{name}: {err}"
        );
    };
    case(
        "malformed",
        &toml,
        "<robot name='x'><link",
        "not a valid URDF",
    );
    case(
        "missing-link",
        &toml.replace("\"t_tip\"", "\"t_nail\""),
        &urdf,
        "no link named \"t_nail\"",
    );
    case(
        "not-below-palm",
        &toml.replace("\"b_tip\"", "\"base_link\""),
        &urdf,
        "not a descendant of the palm link",
    );
    case(
        "bad-radius",
        &toml.replace("fingertip_radius = 0.008", "fingertip_radius = \"big\""),
        &urdf,
        "hand.toml",
    );
    case(
        "no-urdf",
        &toml.replace("tri_hand.urdf", "missing.urdf"),
        &urdf,
        "missing.urdf",
    );
    std::fs::remove_dir_all(&dir).ok();
}
