//! Hysteresis of a continuation (docs/model.md §11): where the up and down branches of one
//! chain are not one attractor by the grouping rule (analysis::attractors: a regular response
//! against a chaotic one, or p2p x, y or the Poincaré statistics apart by more than the
//! regular tolerance of the larger p2p for regular ones). A class that changes between two
//! periods of the same statistics (a period doubling still settling) is not a jump.

use super::attractors::Features;

/// One response of a branch at one value of the continuation axis.
#[derive(Clone, Debug)]
pub struct BranchPoint {
    pub class: String,
    pub p2p_x: f64,
    pub features: Features,
}

/// A run of consecutive values `start..=end` (indices along the axis) where the branches
/// differ, with the value where their p2p x differs most.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Jump {
    pub start: usize,
    pub end: usize,
    pub worst: usize,
}

/// Every run of values where `up[i]` and `down[i]` (the two branches at value i of the
/// axis) are not one attractor.
pub fn jumps(up: &[&BranchPoint], down: &[&BranchPoint]) -> Vec<Jump> {
    let m = up.len().min(down.len());
    let differs = |i: usize| !up[i].features.same(&down[i].features);
    let mut out = Vec::new();
    let mut i = 0;
    while i < m {
        if !differs(i) {
            i += 1;
            continue;
        }
        let start = i;
        while i < m && differs(i) {
            i += 1;
        }
        let d = |j: usize| (up[j].p2p_x - down[j].p2p_x).abs();
        let worst = (start..i)
            .max_by(|&a, &b| d(a).total_cmp(&d(b)))
            .expect("a run of one value at least");
        out.push(Jump {
            start,
            end: i - 1,
            worst,
        });
    }
    out
}
