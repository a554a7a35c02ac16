//! `[refine]`: adaptive refinement of a map over two swept axes (the README's *Refined
//! maps*). The axes' values are the fine grid; the run starts on the coarse grid (every
//! 2^levels-th value of each axis from the first, the last always included) and, level by
//! level, subdivides every cell whose corners, or whose edge neighbours' corners, differ.
//! A point never computed is filled from the lower-left corner of the smallest computed cell
//! that contains it (all of whose corners agree, else it would have been subdivided).
//!
//! [`Quadtree`] is the rule in index space, independent of what a label is; the runner
//! (runner/refine.rs) labels the points it computes and asks it for the next level.

use super::{Axis, AxisKind};
use anyhow::{Result, bail};
use serde::{Deserialize, Serialize};

/// `[refine]` as written in the spec.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RefineSpec {
    /// The two swept axes of the map.
    pub axes: Vec<String>,
    /// Halvings from the coarse grid to the fine one.
    pub levels: u32,
    /// What two points must share to need no subdivision between them.
    #[serde(default = "default_on")]
    pub on: RefineOn,
    /// `on = "lyapunov"`: the largest |Δλ| [1/rev] of two points that agree.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tolerance: Option<f64>,
}

fn default_on() -> RefineOn {
    RefineOn::Class
}

/// The label refinement compares.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RefineOn {
    /// The class of every instance of the point (docs/model.md §6.2).
    Class,
    /// The attractors of every parameter point: their number and classes (starts needed).
    Attractors,
    /// λ of every instance, within `tolerance` (outputs.lyapunov needed).
    Lyapunov,
}

crate::named_enum!(RefineOn {
    Class = "class",
    Attractors = "attractors",
    Lyapunov = "lyapunov"
});

/// The most halvings (a coarse grid of every 1024th value).
pub const MAX_LEVELS: u32 = 10;
/// `on = "lyapunov"` without a tolerance: the marginal band's half-width (docs/model.md §6.2).
pub const DEFAULT_LAMBDA_TOLERANCE: f64 = crate::analysis::classify::LAMBDA_CHAOS;

/// A validated `[refine]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Refine {
    /// The indices in the plan's axes of the map's two axes.
    pub axes: [usize; 2],
    pub levels: u32,
    pub on: RefineOn,
    pub tolerance: f64,
}

impl RefineSpec {
    /// Checks the spec against the plan's axes and outputs.
    pub fn validate(&self, axes: &[Axis], lyapunov: bool, starts: bool) -> Result<Refine> {
        if self.axes.len() != 2 {
            bail!(
                "refine.axes = {:?}: name two swept axes of [axes] (the map's)",
                self.axes
            );
        }
        let mut found = [0usize; 2];
        for (k, name) in self.axes.iter().enumerate() {
            let Some(i) = axes.iter().position(|a| a.name == *name) else {
                let names: Vec<&str> = axes.iter().map(|a| a.name.as_str()).collect();
                bail!(
                    "refine.axes: {name:?} is not an axis of [axes] ({})",
                    names.join(", ")
                );
            };
            if !matches!(
                axes[i].kind,
                AxisKind::Speed { .. } | AxisKind::Param(_) | AxisKind::Field { .. }
            ) {
                bail!(
                    "refine.axes: {name:?} is not a parameter axis (a map is over speed or parameters)"
                );
            }
            if axes[i].values.len() < 3 {
                bail!(
                    "refine.axes: {name:?} has {} values; a refined map needs at least 3",
                    axes[i].values.len()
                );
            }
            found[k] = i;
        }
        if found[0] == found[1] {
            bail!("refine.axes = {:?}: two different axes", self.axes);
        }
        if !(1..=MAX_LEVELS).contains(&self.levels) {
            bail!(
                "refine.levels = {}: between 1 and {MAX_LEVELS} halvings",
                self.levels
            );
        }
        match self.on {
            RefineOn::Attractors if !starts => bail!(
                "refine.on = \"attractors\": attractors need starts ([initial] or offset axes)"
            ),
            RefineOn::Lyapunov if !lyapunov => {
                bail!("refine.on = \"lyapunov\": set outputs.lyapunov = true")
            }
            _ => {}
        }
        let tolerance = match (self.on, self.tolerance) {
            (RefineOn::Lyapunov, None) => DEFAULT_LAMBDA_TOLERANCE,
            (RefineOn::Lyapunov, Some(t)) if t.is_finite() && t > 0.0 => t,
            (RefineOn::Lyapunov, Some(t)) => {
                bail!("refine.tolerance = {t}: a finite |Δλ| > 0 [1/rev]")
            }
            (_, Some(_)) => bail!("refine.tolerance: only with on = \"lyapunov\""),
            (_, None) => 0.0,
        };
        Ok(Refine {
            axes: found,
            levels: self.levels,
            on: self.on,
            tolerance,
        })
    }
}

/// The values every `step`-th from the first, the last always included.
fn lattice(n: usize, step: usize) -> Vec<usize> {
    let mut v: Vec<usize> = (0..n).step_by(step).collect();
    if *v.last().expect("n ≥ 1") != n - 1 {
        v.push(n - 1);
    }
    v
}

/// The refinement of an `n[0]` × `n[1]` map, in flat indices p = i·n[1] + j.
#[derive(Clone, Debug)]
pub struct Quadtree {
    n: [usize; 2],
    levels: u32,
    /// Each point's source: itself when computed, else the point it is filled from.
    source: Vec<usize>,
    computed: Vec<bool>,
}

impl Quadtree {
    pub fn new(n: [usize; 2], levels: u32) -> Quadtree {
        let step = 1 << levels;
        let [a, b] = [lattice(n[0], step), lattice(n[1], step)];
        let floor = |l: &[usize], i: usize| l[l.partition_point(|&x| x <= i) - 1];
        let mut t = Quadtree {
            n,
            levels,
            source: vec![0; n[0] * n[1]],
            computed: vec![false; n[0] * n[1]],
        };
        for i in 0..n[0] {
            for j in 0..n[1] {
                t.source[i * n[1] + j] = floor(&a, i) * n[1] + floor(&b, j);
            }
        }
        for &i in &a {
            for &j in &b {
                t.computed[i * n[1] + j] = true;
            }
        }
        t
    }

    /// The points of the coarse grid (all computed first), in increasing p.
    pub fn coarse(&self) -> Vec<usize> {
        (0..self.source.len())
            .filter(|&p| self.computed[p])
            .collect()
    }

    /// The point each one takes its result from (itself when computed).
    pub fn source(&self, p: usize) -> usize {
        self.source[p]
    }

    pub fn is_computed(&self, p: usize) -> bool {
        self.computed[p]
    }

    pub fn levels(&self) -> u32 {
        self.levels
    }

    /// From level `level` (≥ 1, its points labelled) to the next finer one: the cells of
    /// the level's lattice whose corners differ (`differ` compares the labels of two
    /// computed points: the corners' sources), or one of whose edge neighbours' do, are
    /// subdivided. Returns the
    /// points to compute now (increasing p); the points inside the subdivided cells take
    /// their sources from the finer lattice.
    pub fn refine(&mut self, level: u32, differ: impl Fn(usize, usize) -> bool) -> Vec<usize> {
        assert!((1..=self.levels).contains(&level), "a level to refine");
        let [na, nb] = self.n;
        let (step, half) = (1usize << level, 1usize << (level - 1));
        let [a, b] = [lattice(na, step), lattice(nb, step)];
        let (ca, cb) = (a.len() - 1, b.len() - 1);
        let at = |i: usize, j: usize| i * nb + j;
        let mut differs = vec![false; ca * cb];
        for u in 0..ca {
            for v in 0..cb {
                let first = self.source[at(a[u], b[v])];
                differs[u * cb + v] = [
                    at(a[u + 1], b[v]),
                    at(a[u], b[v + 1]),
                    at(a[u + 1], b[v + 1]),
                ]
                .into_iter()
                .any(|q| differ(first, self.source[q]));
            }
        }
        let flagged = |u: usize, v: usize| {
            let d = |u: isize, v: isize| {
                (0..ca as isize).contains(&u)
                    && (0..cb as isize).contains(&v)
                    && differs[u as usize * cb + v as usize]
            };
            let (u, v) = (u as isize, v as isize);
            d(u, v) || d(u - 1, v) || d(u + 1, v) || d(u, v - 1) || d(u, v + 1)
        };
        let [fa, fb] = [lattice(na, half), lattice(nb, half)];
        let floor = |l: &[usize], i: usize| l[l.partition_point(|&x| x <= i) - 1];
        let mut new = Vec::new();
        for u in 0..ca {
            for v in 0..cb {
                if !flagged(u, v) {
                    continue;
                }
                // Every point of the finer lattice on the closed cell is computed…
                for &i in fa.iter().filter(|&&i| (a[u]..=a[u + 1]).contains(&i)) {
                    for &j in fb.iter().filter(|&&j| (b[v]..=b[v + 1]).contains(&j)) {
                        let p = at(i, j);
                        if !self.computed[p] {
                            self.computed[p] = true;
                            new.push(p);
                        }
                    }
                }
                // …and the points of the half-open cell (the last one closed) are filled
                // from it.
                let top_a = if u + 1 == ca { a[u + 1] + 1 } else { a[u + 1] };
                let top_b = if v + 1 == cb { b[v + 1] + 1 } else { b[v + 1] };
                for i in a[u]..top_a {
                    for j in b[v]..top_b {
                        self.source[at(i, j)] = at(floor(&fa, i), floor(&fb, j));
                    }
                }
            }
        }
        // A point computed on a subdivided cell's edge may lie in a neighbour's half-open
        // cell that was not subdivided: it is its own source all the same.
        for &p in &new {
            self.source[p] = p;
        }
        new.sort_unstable();
        new
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_coarse_grid_takes_every_step_th_value_and_the_last() {
        assert_eq!(lattice(9, 4), vec![0, 4, 8]);
        assert_eq!(lattice(10, 4), vec![0, 4, 8, 9]);
        let t = Quadtree::new([10, 5], 2);
        let coarse: Vec<(usize, usize)> = t.coarse().iter().map(|p| (p / 5, p % 5)).collect();
        assert_eq!(
            coarse,
            [0, 4, 8, 9]
                .iter()
                .flat_map(|&i| [0, 4].iter().map(move |&j| (i, j)))
                .collect::<Vec<_>>()
        );
        // A point between is filled from the lower-left corner of its cell.
        assert_eq!(t.source(3 * 5 + 3), 0);
        assert_eq!(t.source(9 * 5 + 3), 9 * 5);
    }

    /// Refines an n × n map of `truth` to the end; returns the tree and the computed count.
    fn refine_all(n: usize, truth: impl Fn(usize, usize) -> u8, levels: u32) -> (Quadtree, usize) {
        let mut t = Quadtree::new([n, n], levels);
        let label = |p: usize| truth(p / n, p % n);
        for level in (1..=levels).rev() {
            for p in t.refine(level, |p, q| label(p) != label(q)) {
                assert!(t.is_computed(p));
            }
        }
        let computed = (0..n * n).filter(|&p| t.is_computed(p)).count();
        for p in 0..n * n {
            // A computed point is its own source; a filled one's source is computed.
            assert_eq!(t.is_computed(p), t.source(p) == p, "point {p}");
            assert!(t.is_computed(t.source(p)), "point {p}'s source");
        }
        (t, computed)
    }

    #[test]
    fn a_uniform_map_computes_only_the_coarse_grid() {
        let (t, computed) = refine_all(33, |_, _| 1, 4);
        assert_eq!(computed, 9); // 0, 16, 32 on both axes
        assert!((0..33 * 33).all(|p| t.source(p) == 0 || t.is_computed(t.source(p))));
    }

    #[test]
    fn a_boundary_is_computed_at_full_resolution_and_the_rest_filled_exactly() {
        // A straight boundary i + j < 80, a disc and a thin stripe (one value wide at
        // j = 32, a coarse value: a coarse corner on it finds it).
        let truth = |i: usize, j: usize| {
            u8::from(i + j < 80)
                + 2 * u8::from((i as i64 - 16).pow(2) + (j as i64 - 16).pow(2) < 80)
                + 4 * u8::from(j == 32 && i > 40)
        };
        let n = 65;
        let (t, computed) = refine_all(n, truth, 3);
        let wrong = (0..n * n)
            .filter(|&p| truth(p / n, p % n) != truth(t.source(p) / n, t.source(p) % n))
            .count();
        assert_eq!(wrong, 0, "every filled point has its true label");
        assert!(computed < n * n / 2, "{computed} of {} computed", n * n);
        // Along the boundary every point is computed, not filled.
        for i in 16..n {
            let j = 80 - i;
            if j < n {
                assert!(t.is_computed(i * n + j) || t.is_computed(i * n + j - 1));
            }
        }
    }

    #[test]
    fn a_feature_between_coarse_points_is_missed_as_stated() {
        // One value wide at j = 3, between the coarse values 0 and 8: no corner sees it.
        let (t, computed) = refine_all(33, |_, j| u8::from(j == 3), 3);
        assert_eq!(computed, 25, "the coarse grid only");
        assert_eq!(t.source(3), 0);
    }

    fn axis(name: &str, n: usize) -> Axis {
        Axis {
            name: name.into(),
            kind: if name == "speed" {
                AxisKind::Speed { rpm: false }
            } else {
                AxisKind::Param(name.into())
            },
            values: (0..n).map(|k| k as f64).collect(),
        }
    }

    fn spec(on: RefineOn, tolerance: Option<f64>) -> RefineSpec {
        RefineSpec {
            axes: vec!["speed".into(), "kr".into()],
            levels: 1,
            on,
            tolerance,
        }
    }

    #[test]
    fn a_map_axis_needs_three_values_and_each_label_what_it_compares() {
        let axes = [axis("speed", 3), axis("kr", 3)];
        let class = spec(RefineOn::Class, None);
        let ok = class.validate(&axes, false, false).unwrap();
        assert_eq!((ok.axes, ok.tolerance), ([0, 1], 0.0));
        let two = [axis("speed", 3), axis("kr", 2)];
        let e = class.validate(&two, false, false).unwrap_err().to_string();
        assert!(e.contains("\"kr\" has 2 values"), "{e}");
        // Attractors need starts, λ needs outputs.lyapunov; each is accepted with them.
        let attractors = spec(RefineOn::Attractors, None);
        let e = attractors.validate(&axes, true, false).unwrap_err();
        assert!(e.to_string().contains("attractors need starts"), "{e}");
        assert!(attractors.validate(&axes, false, true).is_ok());
        let lyapunov = spec(RefineOn::Lyapunov, None);
        let e = lyapunov.validate(&axes, false, true).unwrap_err();
        assert!(e.to_string().contains("outputs.lyapunov = true"), "{e}");
        let ok = lyapunov.validate(&axes, true, false).unwrap();
        assert_eq!(ok.tolerance, DEFAULT_LAMBDA_TOLERANCE);
    }

    #[test]
    fn a_lambda_tolerance_is_finite_and_positive_and_only_for_lambda() {
        let axes = [axis("speed", 5), axis("kr", 4)];
        let ok = spec(RefineOn::Lyapunov, Some(0.25))
            .validate(&axes, true, false)
            .unwrap();
        assert_eq!(ok.tolerance, 0.25);
        for t in [0.0, -0.1, f64::NAN, f64::INFINITY] {
            let e = spec(RefineOn::Lyapunov, Some(t))
                .validate(&axes, true, false)
                .unwrap_err()
                .to_string();
            assert!(e.starts_with(&format!("refine.tolerance = {t}:")), "{e}");
        }
        let e = spec(RefineOn::Class, Some(0.25))
            .validate(&axes, true, true)
            .unwrap_err();
        assert!(e.to_string().contains("only with on = \"lyapunov\""), "{e}");
    }

    #[test]
    fn a_cell_is_subdivided_when_its_corners_or_an_edge_neighbours_differ() {
        // 9 × 9 values, one level: the coarse lattice 0, 2, 4, 6, 8 (4 × 4 cells). Only the
        // coarse point (4, 4) differs: the four cells it is a corner of differ, their edge
        // neighbours are flagged with them, the four corner cells are not. Every point of a
        // flagged closed cell is computed; left are the points of the corner cells alone,
        // i, j ∈ {0, 1} or {7, 8}, less the four coarse corners: 16 − 4 = 12.
        let n = 9;
        let mut t = Quadtree::new([n, n], 1);
        assert_eq!(t.coarse().len(), 25);
        let label = |p: usize| u8::from(p == 4 * n + 4);
        let new = t.refine(1, |p, q| label(p) != label(q));
        let corner_block = |i: usize| !(2..=6).contains(&i);
        let left: Vec<usize> = (0..n * n).filter(|&p| !t.is_computed(p)).collect();
        let expected: Vec<usize> = (0..n * n)
            .filter(|&p| corner_block(p / n) && corner_block(p % n))
            .filter(|&p| ![0, 8, 72, 80].contains(&p))
            .collect();
        assert_eq!(left, expected);
        assert_eq!(new.len(), n * n - 25 - 12);
        // A point left uncomputed is filled from its corner cell's lower-left corner.
        assert_eq!(t.source(n + 1), 0);
        assert_eq!(t.source(7 * n + 8), 6 * n + 8);
    }

    #[test]
    fn the_last_row_and_column_of_a_subdivided_cell_are_filled_from_the_finer_lattice() {
        // 9 × 9 values, two levels: the coarse lattice 0, 4, 8 (2 × 2 cells), the next one
        // 0, 2, 4, 6, 8. Only the last coarse corner (8, 8) differs: its cell and that
        // cell's two edge neighbours are subdivided, the cell at the origin is not.
        let n = 9;
        let mut t = Quadtree::new([n, n], 2);
        assert_eq!(t.levels(), 2);
        let label = |p: usize| u8::from(p == 8 * n + 8);
        let new = t.refine(2, |p, q| label(p) != label(q));
        // Computed now: every step-2 point but the coarse ones and the three that lie in
        // the origin's cell alone, (2, 2), (2, 0) and (0, 2).
        let step2 = |i: usize| i.is_multiple_of(2);
        let expected: Vec<usize> = (0..n * n)
            .filter(|&p| step2(p / n) && step2(p % n))
            .filter(|&p| !((p / n).is_multiple_of(4) && (p % n).is_multiple_of(4)))
            .filter(|&p| ![2 * n + 2, 2 * n, 2].contains(&p))
            .collect();
        assert_eq!(new, expected);
        // The last column and row of the last cell are filled from the step-2 lattice.
        assert_eq!(t.source(7 * n + 8), 6 * n + 8);
        assert_eq!(t.source(8 * n + 7), 8 * n + 6);
        assert_eq!(t.source(7 * n + 7), 6 * n + 6);
        // The origin's cell keeps its coarse corner as every point's source.
        assert_eq!(t.source(3 * n + 3), 0);
        assert_eq!(t.source(2 * n + 2), 0);
    }
}
