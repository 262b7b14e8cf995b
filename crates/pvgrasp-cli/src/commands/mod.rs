//! One module per subcommand: argument definitions and the call into the library.

pub mod compare;
pub mod config;
pub mod demo;
pub mod eval;
pub mod hand;
pub mod options;
pub mod plan;
pub mod quality;
pub mod render;
pub mod report;
#[cfg(feature = "rerun")]
pub mod rerun_log;
pub mod run;
pub mod segment;

use anyhow::{anyhow, Context, Result};
use pvgrasp::mesh::{builtin, load_mesh, Mesh};
use std::path::Path;

/// Loads MESH: a mesh file (OBJ, STL, PLY, in metres) or `builtin:NAME`.
pub fn mesh_argument(arg: &str) -> Result<(String, Mesh)> {
    if let Some(name) = arg.strip_prefix("builtin:") {
        let mesh = builtin::by_name(name).ok_or_else(|| {
            anyhow!(
                "{arg}: no such built-in object (built-ins: {})",
                builtin::NAMES.join(", ")
            )
        })?;
        return Ok((name.to_string(), mesh));
    }
    let path = Path::new(arg);
    let mesh = load_mesh(path)?;
    let name = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    Ok((name, mesh))
}

/// Parses `WxH` (pixels).
pub fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or("expected WIDTHxHEIGHT, e.g. 1280x960")?;
    let w: u32 = w
        .parse()
        .map_err(|_| format!("{w:?} is not a width in pixels"))?;
    let h: u32 = h
        .parse()
        .map_err(|_| format!("{h:?} is not a height in pixels"))?;
    if !(16..=8192).contains(&w) || !(16..=8192).contains(&h) {
        return Err("width and height must lie between 16 and 8192 pixels".into());
    }
    Ok((w, h))
}

/// Writes `value` as pretty JSON to `path`.
pub fn write_json(path: &Path, value: &serde_json::Value) -> Result<()> {
    let text = serde_json::to_string_pretty(value).expect("JSON values serialise");
    std::fs::write(path, text + "\n").with_context(|| format!("{}: cannot write", path.display()))
}
