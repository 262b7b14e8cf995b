//! `--report`: report.html is self-contained and its pictures decode and show something; and
//! `demo --report`'s pages render in headless Chromium with every image loaded and not blank.
//!
//! The browser test needs Chromium: `PVGRASP_CHROMIUM` names it, else `chromium`,
//! `chromium-browser` or `google-chrome` on the PATH. Without one it skips with a message,
//! unless `PVGRASP_REQUIRE_BROWSER=1` (as `.ci/run` sets after installing it), when it fails.

mod common;

use base64::Engine;
use common::{plan, pvgrasp, s, small_views, temp};
use std::path::{Path, PathBuf};
use std::process::Command;

/// The report's images: (media type, bytes), in page order.
fn images(html: &str) -> Vec<(String, Vec<u8>)> {
    html.split("src=\"data:")
        .skip(1)
        .map(|rest| {
            let (media, rest) = rest.split_once(";base64,").expect("base64 data URI");
            let data = &rest[..rest.find('"').expect("closing quote")];
            let bytes = base64::engine::general_purpose::STANDARD
                .decode(data)
                .expect("valid base64");
            (media.to_string(), bytes)
        })
        .collect()
}

/// The standard deviation of a picture's grey levels (0 for a blank one).
fn spread(img: &image::RgbImage) -> f64 {
    let n = (img.width() * img.height()) as f64;
    let grey: Vec<f64> = img
        .pixels()
        .map(|p| (p[0] as f64 + p[1] as f64 + p[2] as f64) / 3.0)
        .collect();
    let mean = grey.iter().sum::<f64>() / n;
    (grey.iter().map(|g| (g - mean).powi(2)).sum::<f64>() / n).sqrt()
}

#[test]
fn plan_report_is_self_contained_with_every_picture_showing_something() {
    let dir = temp("report-plan");
    let views = small_views(&dir);
    let out = dir.join("out");
    let grasp = plan(&views, &out, &["--report"]);
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    // nothing from elsewhere, no script
    for bad in ["http://", "https://", "<script", "<link", "@import"] {
        assert!(!html.contains(bad), "report.html contains {bad}");
    }
    let frames = std::fs::read_to_string(views.join("transforms.json"))
        .unwrap()
        .matches("\"file_path\"")
        .count();
    let imgs = images(&html);
    // the views, the preshape, six membrane steps, three grasp views, two plots
    assert_eq!(imgs.len(), frames + 1 + 6 + 3 + 2, "{} images", imgs.len());
    let (pngs, svgs): (Vec<_>, Vec<_>) = imgs.iter().partition(|(m, _)| m != "image/svg+xml");
    assert_eq!(svgs.len(), 2);
    let jpegs = pngs.iter().filter(|(m, _)| m == "image/jpeg").count();
    assert_eq!(jpegs, frames, "the views as JPEG");
    for (_, bytes) in &pngs {
        let img = image::load_from_memory(bytes)
            .expect("a PNG or JPEG")
            .to_rgb8();
        assert!(
            spread(&img) > 5.0,
            "a blank picture ({}x{})",
            img.width(),
            img.height()
        );
    }
    for (_, bytes) in &svgs {
        let svg = String::from_utf8(bytes.clone()).unwrap();
        assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
        assert!(svg.contains("<polyline"), "a plot without its curve");
    }
    // the figures (not the views) also as files, the same bytes as in the page
    let mut files: Vec<_> = std::fs::read_dir(out.join("figures"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    files.sort();
    assert_eq!(files.len(), imgs.len() - frames, "{files:?}");
    for f in &files {
        let bytes = std::fs::read(f).unwrap();
        assert!(
            imgs.iter().any(|(_, b)| *b == bytes),
            "{} not in the page",
            f.display()
        );
    }
    let names: Vec<String> = files
        .iter()
        .map(|f| f.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    assert!(
        names.contains(&"fig10-membrane-00000.png".to_string()),
        "{names:?}"
    );
    assert!(
        names.contains(&"fig11-grasp-1.png".to_string()),
        "{names:?}"
    );
    // Fig. 10: the membrane shrinks, so it covers less of the same view at each kept step
    let covered = |name: &str| {
        let img = image::open(out.join("figures").join(name))
            .unwrap()
            .to_rgb8();
        img.pixels().filter(|p| p.0 != [255; 3]).count()
    };
    let steps: Vec<&String> = names.iter().filter(|n| n.starts_with("fig10-")).collect();
    assert_eq!(steps.len(), 6, "{steps:?}");
    let areas: Vec<usize> = steps.iter().map(|n| covered(n)).collect();
    assert!(areas[0] as f64 > 1.3 * areas[5] as f64, "{areas:?}");
    // Fig. 11: the planner's points (yellow), the approach (green) and the closing (red)
    let fig11: Vec<image::RgbImage> = ["fig11-grasp-2.png", "fig11-grasp-3.png"]
        .iter()
        .map(|n| image::open(out.join("figures").join(n)).unwrap().to_rgb8())
        .collect();
    let count = |f: &dyn Fn(i32, i32, i32) -> bool| {
        fig11
            .iter()
            .flat_map(|img| img.pixels())
            .filter(|p| f(p[0] as i32, p[1] as i32, p[2] as i32))
            .count()
    };
    let yellow = count(&|r, g, b| r > 200 && g > 170 && b < 120);
    let green = count(&|r, g, b| g > r + 60 && g > b + 40);
    let red = count(&|r, g, b| r > g + 100 && r > b + 100);
    assert!(
        yellow > 20 && green > 20 && red > 20,
        "yellow {yellow} green {green} red {red}"
    );
    // Fig. 10 starts on the preshape ellipsoid, at step 0
    assert!(html.contains("membrane step 0 (t = 0.00 s)"), "no step 0");
    for section in [
        "Fig. 10",
        "Fig. 11",
        "Convergence",
        "Quality",
        "Grip forces",
        "Timings",
    ] {
        assert!(html.contains(section), "no {section}");
    }
    // the report's quality values are grasp.json's
    let q1 = grasp["quality"]["q1"].as_f64().unwrap();
    assert!(
        html.contains(&format!("<td>{q1:.5}</td>")),
        "Q1 {q1:.5} not in the report"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// Chromium, if there is one.
fn chromium() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("PVGRASP_CHROMIUM") {
        return Some(PathBuf::from(p));
    }
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path).find_map(|d| {
        ["chromium", "chromium-browser", "google-chrome"]
            .iter()
            .map(|n| d.join(n))
            .find(|p| p.is_file())
    })
}

/// Runs headless Chromium with the flags this machine's closed network needs.
fn headless(browser: &Path, profile: &Path, args: &[&str]) -> String {
    let out = Command::new(browser)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--hide-scrollbars",
            &format!("--user-data-dir={}", profile.display()),
        ])
        .args(args)
        .output()
        .expect("Chromium runs");
    assert!(
        out.status.success(),
        "Chromium failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// Appended to a copy of the report: after every image has loaded, lists for each whether it
/// loaded, its size, and the spread and share of non-white of its pixels drawn on a canvas.
const CHECK: &str = r#"<script>
window.addEventListener('load', () => {
  const out = [];
  for (const img of document.images) {
    const r = {alt: img.alt, ok: img.complete && img.naturalWidth > 0, w: img.naturalWidth, spread: 0, ink: 0};
    if (r.ok) {
      const c = document.createElement('canvas');
      c.width = img.naturalWidth; c.height = img.naturalHeight;
      const g = c.getContext('2d');
      g.fillStyle = '#fff'; g.fillRect(0, 0, c.width, c.height); g.drawImage(img, 0, 0);
      const d = g.getImageData(0, 0, c.width, c.height).data;
      let n = 0, s = 0, s2 = 0, ink = 0;
      for (let i = 0; i < d.length; i += 4) {
        const y = (d[i] + d[i + 1] + d[i + 2]) / 3;
        s += y; s2 += y * y; n++; if (y < 240) ink++;
      }
      const m = s / n;
      r.spread = Math.sqrt(Math.max(0, s2 / n - m * m)); r.ink = ink / n;
    }
    out.push(r);
  }
  const pre = document.createElement('pre');
  pre.id = 'pvgrasp-check';
  pre.textContent = JSON.stringify(out);
  document.body.appendChild(pre);
});
</script>"#;

#[test]
fn demo_reports_render_in_headless_chromium_with_every_image_loaded_and_not_blank() {
    let Some(browser) = chromium() else {
        assert!(
            std::env::var("PVGRASP_REQUIRE_BROWSER").as_deref() != Ok("1"),
            "PVGRASP_REQUIRE_BROWSER=1 but no Chromium was found"
        );
        eprintln!(
            "skipping the browser test: no Chromium (set PVGRASP_CHROMIUM, or install chromium)"
        );
        return;
    };
    let dir = temp("report-demo");
    let out = dir.join("demo");
    let (code, stdout, err) = pvgrasp(&["demo", "--out", s(&out), "--report"]);
    assert_eq!(code, 0, "{err}");
    assert!(
        stdout.contains("Table I") || stdout.contains("| object |"),
        "{stdout}"
    );
    // the index links to the four cases' reports
    let index = std::fs::read_to_string(out.join("report.html")).unwrap();
    let links: Vec<&str> = index
        .split("href=\"")
        .skip(1)
        .map(|r| &r[..r.find('"').unwrap()])
        .collect();
    assert_eq!(links.len(), 4, "{index}");
    for l in &links {
        assert!(out.join(l).is_file(), "{l}");
    }
    let shots = Path::new(env!("CARGO_TARGET_TMPDIR")).join("report-screenshots");
    std::fs::create_dir_all(&shots).unwrap();
    for object in ["teddy", "bottle"] {
        for k_cm in ["1", "0"] {
            let case = out.join(object).join(format!("k_cm-{k_cm}"));
            let html = std::fs::read_to_string(case.join("report.html")).unwrap();
            let expected = images(&html).len();
            let checked = case.join("checked.html");
            std::fs::write(
                &checked,
                html.replace("</body>", &format!("{CHECK}</body>")),
            )
            .unwrap();
            let dom = headless(
                &browser,
                &dir.join("profile"),
                &[
                    "--virtual-time-budget=20000",
                    "--dump-dom",
                    &format!("file://{}", checked.display()),
                ],
            );
            let start = dom
                .find("<pre id=\"pvgrasp-check\">")
                .expect("the check ran")
                + 24;
            let json = &dom[start..start + dom[start..].find("</pre>").unwrap()];
            let json = json
                .replace("&amp;", "&")
                .replace("&lt;", "<")
                .replace("&gt;", ">");
            let list: Vec<serde_json::Value> = serde_json::from_str(&json).unwrap();
            assert_eq!(
                list.len(),
                expected,
                "{object} k_cm {k_cm}: images in the page"
            );
            for r in &list {
                assert_eq!(r["ok"], true, "{object} k_cm {k_cm}: did not load: {r}");
                assert!(
                    r["spread"].as_f64().unwrap() > 5.0,
                    "{object} k_cm {k_cm}: blank: {r}"
                );
                assert!(
                    r["ink"].as_f64().unwrap() > 0.005,
                    "{object} k_cm {k_cm}: blank: {r}"
                );
            }
            let shot = shots.join(format!("{object}-k_cm-{k_cm}.png"));
            headless(
                &browser,
                &dir.join("profile"),
                &[
                    "--window-size=1400,3600",
                    &format!("--screenshot={}", shot.display()),
                    &format!("file://{}", case.join("report.html").display()),
                ],
            );
            let img = image::open(&shot).expect("a screenshot").to_rgb8();
            assert!(spread(&img) > 10.0, "blank screenshot {}", shot.display());
            eprintln!("screenshot: {}", shot.display());
        }
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[cfg(feature = "rerun")]
#[test]
fn rerun_recording_holds_the_evolution() {
    let dir = temp("report-rerun");
    let views = small_views(&dir);
    let rrd = dir.join("plan.rrd");
    plan(&views, &dir.join("out"), &["--rerun", s(&rrd)]);
    let bytes = std::fs::read(&rrd).unwrap();
    assert_eq!(&bytes[..4], b"RRF2", "not a Rerun recording");
    // every entity of the recording (the schema names them in plain text)
    let has = |name: &str| bytes.windows(name.len()).any(|w| w == name.as_bytes());
    for entity in [
        "world/membrane",
        "world/membrane_center_of_mass",
        "plots/membrane_max_speed",
        "world/planner/contacts",
        "world/planner/forces",
        "plots/planner_max_tangential",
        "world/fingertips",
        "world/surface",
        "world/paths/approach",
        "world/paths/closing",
        "world/contacts",
        "world/grip_forces",
        "membrane_step",
        "planner_step",
    ] {
        assert!(has(entity), "{entity} is not in the recording");
    }
    std::fs::remove_dir_all(&dir).ok();
}
