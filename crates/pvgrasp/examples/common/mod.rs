//! What the examples share: the objects they are asked for or the corpus's, and their meshes.

use pvgrasp::mesh::{builtin, load_mesh, Mesh};
use std::path::PathBuf;

/// The object corpus beside the repository.
fn corpus() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/objects")
}

/// `names`, or when empty the corpus's objects (its genus-0 ones only, if `genus0_only`).
pub fn object_names(names: Vec<String>, genus0_only: bool) -> Vec<String> {
    if !names.is_empty() {
        return names;
    }
    let text = std::fs::read_to_string(corpus().join("objects.json"))
        .expect("../shared/objects/objects.json (or name the objects)");
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["objects"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|o| !genus0_only || o["genus0"].as_bool() == Some(true))
        .map(|o| o["name"].as_str().unwrap().to_string())
        .collect()
}

/// The mesh of `name`: `builtin:NAME`, or a corpus object's name.
pub fn mesh(name: &str) -> Mesh {
    match name.strip_prefix("builtin:") {
        Some(b) => builtin::by_name(b).expect("a built-in object"),
        None => load_mesh(&corpus().join(format!("{name}.obj"))).expect("a corpus object"),
    }
}
