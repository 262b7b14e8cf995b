//! What the planner and global-search benches share: the built-in teddy bear's final surface
//! (13 masks of 1280x960, n_s = 1,523) on the table z = 0, and the built-in hand.

use pvgrasp::capture::{capture, CaptureOptions};
use pvgrasp::hand::Hand;
use pvgrasp::reconstruction::{reconstruct, Reconstruction, ReconstructionOptions};

/// The table plane [a, b, c, d] (unit upward normal): z = 0.
pub const TABLE: Option<[f64; 4]> = Some([0.0, 0.0, 1.0, 0.0]);

/// The teddy's reconstruction to rest from its default capture, and the built-in hand.
pub fn teddy_at_rest() -> (Reconstruction, Hand) {
    let mesh = pvgrasp::mesh::builtin::teddy();
    let cap = capture(&mesh, &CaptureOptions::default()).unwrap();
    let views = cap.silhouettes().unwrap();
    let rec = reconstruct(&views, TABLE, &ReconstructionOptions::default(), |_| {}).unwrap();
    (rec, Hand::builtin())
}
