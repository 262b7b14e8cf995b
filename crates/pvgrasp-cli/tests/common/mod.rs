//! Helpers shared by the command-line tests.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Command;

pub fn pvgrasp(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_pvgrasp"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// The object corpus's objects.json (`../shared/objects`), or `None` (having said that the
/// test skips) when it is absent.
pub fn corpus_list() -> Option<PathBuf> {
    let list = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/objects/objects.json");
    if list.exists() {
        Some(list)
    } else {
        eprintln!("skipping: ../shared/objects is absent");
        None
    }
}

pub fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("pvgrasp-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The JSON file at `path`.
pub fn read_json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

pub fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Renders a small dataset of the built-in box into `dir/views`.
pub fn small_views(dir: &Path) -> PathBuf {
    let views = dir.join("views");
    let (code, _, err) = pvgrasp(&[
        "render",
        "builtin:box",
        "--out",
        s(&views),
        "--size",
        "400x300",
    ]);
    assert_eq!(code, 0, "{err}");
    views
}

/// Runs a failing command and checks the error contract (exit 2, one `error:` line naming
/// `needle`, nothing on stdout, no `out`); returns the error line.
pub fn fails(args: &[&str], out: &Path, needle: &str) -> String {
    let (code, stdout, err) = pvgrasp(args);
    assert_eq!(code, 2, "exit status for {args:?}: {err}");
    assert!(stdout.is_empty(), "stdout for {args:?}: {stdout}");
    let lines: Vec<&str> = err.lines().collect();
    assert_eq!(lines.len(), 1, "one line expected: {err}");
    assert!(lines[0].starts_with("error: "), "{err}");
    assert!(lines[0].contains(needle), "{:?} lacks {needle:?}", lines[0]);
    assert!(!out.exists(), "{} was written", out.display());
    lines[0].to_string()
}

/// Runs `pvgrasp plan VIEWS --out OUT --use-masks EXTRA…`, expecting success; returns the
/// grasp.json it wrote.
pub fn plan(views: &Path, out: &Path, extra: &[&str]) -> serde_json::Value {
    let mut args = vec!["plan", s(views), "--out", s(out), "--use-masks"];
    args.extend(extra);
    let (code, _, err) = pvgrasp(&args);
    assert_eq!(code, 0, "plan {extra:?}: {err}");
    read_json(&out.join("grasp.json"))
}

/// Runs the same expecting the error contract of [`fails`] with `needle`.
pub fn plan_fails(views: &Path, out: &Path, extra: &[&str], needle: &str) -> String {
    let mut args = vec!["plan", s(views), "--out", s(out), "--use-masks"];
    args.extend(extra);
    fails(&args, out, needle)
}
