//! The static equilibrium of any model and its linearisation there (docs/model-file.md
//! §Statics), the rule of docs/model.md §4 for a model file: damped Newton with the exact
//! Jacobian (duals) on the forces with no imbalance and no rub, at the shaft angle 0, then at
//! `RUB_CENTRE_PHASES` cage positions over one ball pitch for each rub's reference offset.

use super::element::Kind;
use super::forces::{Drive, cage_ratio, forces};
use super::{Rotor, linear};
use crate::model::equilibrium::{RUB_CENTRE_PHASES, damped_newton};
use crate::model::real::DualN;
use nalgebra::DMatrix;

/// A model's static state.
#[derive(Clone, Debug, PartialEq)]
pub struct Statics {
    /// Coordinates [m] at shaft angle 0.
    pub q: Vec<f64>,
    /// Each rub element's reference offset ρ0 [m] (rotor − stator at rest, averaged over a
    /// ball pitch; zero for `reference = "geometric"` or without gravity).
    pub rub_centres: Vec<[f64; 2]>,
    pub iterations: usize,
}

/// The forces at positions `q` and velocities `v` [f64] and their exact Jacobian with
/// respect to (q, v) — its first `columns` columns (n: ∂F/∂q, 2n: with ∂F/∂v) — one column
/// per evaluation with one directional derivative each, so any model size is exact.
fn forces_and_jacobian(
    rotor: &Rotor,
    rub_centres: &[[f64; 2]],
    drive: Drive,
    q: &[f64],
    v: &[f64],
    columns: usize,
) -> (Vec<f64>, DMatrix<f64>) {
    let n = q.len();
    let mut jac = DMatrix::zeros(n, columns);
    for j in 0..columns {
        let seed = |i: usize, x: f64| {
            if i == j {
                DualN::<1>::variable(x, 0)
            } else {
                DualN::<1>::constant(x)
            }
        };
        let qd: Vec<_> = (0..n).map(|i| seed(i, q[i])).collect();
        let vd: Vec<_> = (0..n).map(|i| seed(n + i, v[i])).collect();
        let f = forces(rotor, rub_centres, drive, &qd, &vd);
        for (i, fi) in f.iter().enumerate() {
            jac[(i, j)] = fi.grad[0];
        }
    }
    (forces(rotor, rub_centres, drive, q, v), jac)
}

/// The forces with no motion, no imbalance and no rub, and ∂F/∂q.
fn static_forces(rotor: &Rotor, angle: f64, q: &[f64]) -> (Vec<f64>, DMatrix<f64>) {
    let n = q.len();
    let centres = vec![[0.0; 2]; rotor.of_kind(Kind::Rub).count()];
    let drive = Drive { angle, speed: 0.0 };
    forces_and_jacobian(rotor, &centres, drive, q, &vec![0.0; n], n)
}

/// The model with its rubs open (kr = 0), as the statics see it.
fn without_rub(rotor: &Rotor) -> Rotor {
    let mut r = rotor.clone();
    for e in r.elements.iter_mut().filter(|e| e.kind == Kind::Rub) {
        e.values[Kind::Rub.field_index("kr").expect("kr")] = 0.0;
    }
    r
}

/// The static equilibrium of `rotor`. Without gravity nothing loads it and it rests at the
/// origin (every ball bearing open by its clearance: the paper's rotor floats in it).
pub fn statics(rotor: &Rotor) -> Result<Statics, String> {
    let n = rotor.n_coords();
    let rubs = rotor.of_kind(Kind::Rub).count();
    if !rotor.gravity {
        return Ok(Statics {
            q: vec![0.0; n],
            rub_centres: vec![[0.0; 2]; rubs],
            iterations: 0,
        });
    }
    let r = without_rub(rotor);
    let mut q = linear_guess(&r)?;
    // One ball pitch of the first bearing, in shaft angle (its cage turns at the ratio).
    let pitch = r.of_kind(Kind::BallBearing).next().map_or(0.0, |b| {
        std::f64::consts::TAU / b.value("balls") / cage_ratio(b)
    });
    // Only a rub measured from the static offset needs the other phases.
    let phases = if r
        .of_kind(Kind::Rub)
        .any(|e| e.choice("reference") == "static")
    {
        RUB_CENTRE_PHASES
    } else {
        1
    };
    let mut first = None;
    let mut centres = vec![[0.0; 2]; rubs];
    for k in 0..phases {
        let angle = pitch * k as f64 / phases as f64;
        let (solved, iterations) = newton(&r, angle, q)?;
        for (c, e) in centres.iter_mut().zip(r.of_kind(Kind::Rub)) {
            let a = r.coord(e.nodes[0].expect("a rotor node"));
            let (sx, sy) = match e.nodes[1] {
                Some(b) => (solved[r.coord(b)], solved[r.coord(b) + 1]),
                None => (0.0, 0.0),
            };
            c[0] += (solved[a] - sx) / phases as f64;
            c[1] += (solved[a + 1] - sy) / phases as f64;
        }
        first.get_or_insert((solved.clone(), iterations));
        q = solved;
    }
    for (c, e) in centres.iter_mut().zip(r.of_kind(Kind::Rub)) {
        if e.choice("reference") == "geometric" {
            *c = [0.0; 2];
        }
    }
    let (q, iterations) = first.expect("at least one phase");
    Ok(Statics {
        q,
        rub_centres: centres,
        iterations,
    })
}

/// A starting point: each ball bearing replaced by a linear spring of its secant stiffness
/// under a load that closes its clearance, Cb·√r0·Nb/4 (its own constants: the paper's
/// 200 N bearing load over a few µm), slack until the inner race has dropped by r0.
fn linear_guess(r: &Rotor) -> Result<Vec<f64>, String> {
    let l = linear::assemble(r);
    let mut k = l.stiffness.clone();
    let mut load = l.gravity.clone();
    for b in r.of_kind(Kind::BallBearing) {
        let r0 = b.value("clearance");
        let secant = b.value("hertz") * r0.max(1e-6).sqrt() * b.value("balls") / 4.0;
        let i = r.coord(b.nodes[0].expect("an inner node"));
        let o = b.nodes[1].map(|o| r.coord(o));
        for axis in 0..2 {
            k[(i + axis, i + axis)] += secant;
            if let Some(o) = o {
                k[(o + axis, o + axis)] += secant;
                k[(i + axis, o + axis)] -= secant;
                k[(o + axis, i + axis)] -= secant;
            }
        }
        load[i + 1] -= secant * r0;
        if let Some(o) = o {
            load[o + 1] += secant * r0;
        }
    }
    k.lu()
        .solve(&load)
        .filter(|q| q.iter().all(|v| v.is_finite()))
        .map(|q| q.iter().copied().collect())
        .ok_or_else(|| {
            format!(
                "model \"{}\": no static equilibrium under gravity: the stiffness is singular \
                 (a node, or a direction of one, that no spring or bearing holds)",
                r.name
            )
        })
}

/// Damped Newton on F(q) = 0 at one shaft angle.
fn newton(r: &Rotor, angle: f64, q: Vec<f64>) -> Result<(Vec<f64>, usize), String> {
    // Converged when the residual is at rounding level of the weights.
    let scale = r.nodes.iter().fold(1.0f64, |m, n| m.max(n.mass * r.g));
    damped_newton(q, 1e-11 * scale, |q| static_forces(r, angle, q)).map_err(|residual| {
        format!(
            "model \"{}\": the static equilibrium under gravity did not converge at shaft \
             angle {angle:.4} rad (residual {residual:.3e} N)",
            r.name
        )
    })
}

/// The first-order state matrix [[0, I], [M⁻¹·∂F/∂q, M⁻¹·∂F/∂v]] at `q` (zero velocity),
/// shaft angle 0 and speed `speed`, with the rub measured from `rub_centres` (exact, duals).
pub fn state_matrix(
    rotor: &Rotor,
    rub_centres: &[[f64; 2]],
    speed: f64,
    q: &[f64],
) -> DMatrix<f64> {
    let n = q.len();
    let drive = Drive { angle: 0.0, speed };
    let (_, jac) = forces_and_jacobian(rotor, rub_centres, drive, q, &vec![0.0; n], 2 * n);
    let masses = rotor.coord_masses();
    let mut a = DMatrix::zeros(2 * n, 2 * n);
    for i in 0..n {
        a[(i, n + i)] = 1.0;
        for j in 0..2 * n {
            a[(n + i, j)] = jac[(i, j)] / masses[i];
        }
    }
    a
}

/// One mode of the linearised model: an eigenvalue pair λ, λ̄ of the state matrix (or one
/// real λ of an overdamped motion).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Mode {
    /// Natural frequency |λ| [rad/s].
    pub wn_rad_s: f64,
    /// Damping ratio −Re λ / |λ|.
    pub zeta: f64,
}

/// The modes of `a` (a state matrix), by increasing ωn: each complex pair once (Im λ > 0),
/// each real eigenvalue on its own (ζ ≥ 1, or a rigid motion at ωn = 0).
pub fn modes(a: &DMatrix<f64>) -> Vec<Mode> {
    let mut out: Vec<Mode> = a
        .complex_eigenvalues()
        .iter()
        .filter(|l| l.im >= 0.0)
        .map(|l| {
            let wn = l.norm();
            Mode {
                wn_rad_s: wn,
                zeta: if wn > 0.0 { -l.re / wn } else { 1.0 },
            }
        })
        .collect();
    out.sort_by(|x, y| x.wn_rad_s.total_cmp(&y.wn_rad_s));
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rotor::file::parse;

    #[test]
    fn a_mass_on_a_spring_sags_by_its_weight_over_the_stiffness() {
        // 2 kg on k = 1e4 N/m, g = 10: y = −mg/k = −2 mm, in one Newton step (linear).
        let r = parse(
            r#"
            name = "m"
            gravity = true
            g = 10.0
            [[node]]
            name = "m"
            mass = 2.0
            [[element]]
            kind = "spring"
            name = "s"
            between = ["m", "ground"]
            k = 1.0e4
            "#,
        )
        .unwrap();
        let s = statics(&r).unwrap();
        assert!((s.q[1] + 2e-3).abs() < 1e-15 && s.q[0] == 0.0, "{:?}", s.q);
        // Its state matrix: ẍ = −(k/m)·x, one undamped mode at √(k/m) in x and in y.
        let a = state_matrix(&r, &[], 0.0, &s.q);
        assert_eq!(a[(2, 0)], -5e3);
        assert_eq!(a[(3, 1)], -5e3);
        let m = modes(&a);
        assert_eq!(m.len(), 2);
        for mode in m {
            assert!((mode.wn_rad_s - 5e3f64.sqrt()).abs() < 1e-9 && mode.zeta.abs() < 1e-12);
        }
    }

    #[test]
    fn a_node_nothing_holds_has_no_static_equilibrium_and_is_refused() {
        let r = parse(
            r#"
            name = "loose"
            gravity = true
            [[node]]
            name = "m"
            mass = 2.0
            [[element]]
            kind = "damper"
            name = "d"
            between = ["m", "ground"]
            c = 1.0
            "#,
        )
        .unwrap();
        let e = statics(&r).unwrap_err();
        assert!(e.contains("the stiffness is singular"), "{e}");
        // Without gravity nothing loads it: it rests where it is.
        let mut r = r;
        r.gravity = false;
        assert_eq!(statics(&r).unwrap().q, [0.0, 0.0]);
    }

    #[test]
    fn a_mass_hanging_on_a_ball_bearing_closes_its_clearance_by_the_hertz_law() {
        // 10 kg on a four-ball bearing at the cage phase 45° (balls at 45°, 135°, 225°,
        // 315°), g = 10: the two lower balls carry 100 N, each Cb·δ^1.5 at 45° from the
        // vertical, so √2·Cb·δ^1.5 = 100 N; a drop y closes each by y/√2 − r0, so the inner
        // race sits √2·(r0 + δ) below the outer one (the ground), centred in x.
        let r = parse(
            r#"
            name = "b"
            gravity = true
            g = 10.0
            [[node]]
            name = "m"
            mass = 10.0
            [[element]]
            kind = "ball_bearing"
            name = "b"
            between = ["m", "ground"]
            balls = 4
            outer_race_radius = 0.06
            inner_race_radius = 0.04
            clearance = 5.0e-6
            hertz = 1.0e9
            cage_phase_deg = 45.0
            "#,
        )
        .unwrap();
        let s = statics(&r).unwrap();
        let delta = (100.0 / (2f64.sqrt() * 1e9)).powf(2.0 / 3.0);
        assert!(
            (s.q[1] + 2f64.sqrt() * (5e-6 + delta)).abs() < 1e-12,
            "{:?}",
            s.q
        );
        assert!(s.q[0].abs() < 1e-12);
        // A thousand times heavier: converged to the rounding of its 1e5 N weight, not to
        // an absolute residual it cannot reach.
        let mut heavy = r.clone();
        heavy.set("m.mass", 1e4).unwrap();
        let s = statics(&heavy).unwrap();
        assert!(s.iterations < 30, "converged in the loop: {}", s.iterations);
        let delta = (1e5 / (2f64.sqrt() * 1e9)).powf(2.0 / 3.0);
        assert!(
            (s.q[1] + 2f64.sqrt() * (5e-6 + delta)).abs() < 1e-12,
            "{:?}",
            s.q
        );
    }

    /// `nodes` masses in a row on springs to the ground.
    #[test]
    fn a_long_hanging_chain_sags_by_the_weight_each_spring_carries() {
        // 40 nodes of 1 kg hung in series from the ground by springs of 1e4 N/m (80
        // coordinates): spring k carries the 40 − k nodes below it, so node i sits at
        // y_i = −Σ_{k ≤ i} (40 − k)·m·g/k_s; x stays 0.
        let nodes = 40;
        let mut text = String::from("name = \"chain\"\ngravity = true\n");
        for i in 0..nodes {
            let above = if i == 0 {
                "ground".to_string()
            } else {
                format!("n{}", i - 1)
            };
            text += &format!("[[node]]\nname = \"n{i}\"\nmass = 1.0\n");
            text += &format!(
                "[[element]]\nkind = \"spring\"\nname = \"s{i}\"\nbetween = [\"n{i}\", \"{above}\"]\nk = 1e4\n"
            );
        }
        let r = parse(&text).unwrap();
        let s = statics(&r).unwrap();
        let mut y = 0.0;
        for i in 0..nodes {
            y -= (nodes - i) as f64 * 9.81 / 1e4;
            assert!(
                (s.q[2 * i + 1] - y).abs() < 1e-12,
                "node {i}: {} vs {y}",
                s.q[2 * i + 1]
            );
            assert_eq!(s.q[2 * i], 0.0);
        }
        // Its state matrix is the assembled linear part's, every entry exact.
        let a = state_matrix(&r, &[], 0.0, &s.q);
        assert_eq!(a.nrows(), 160);
        assert_eq!(a, linear::assemble(&r).state_matrix());
    }

    const HUNG: &str = r#"
        name = "hung"
        gravity = true
        [[node]]
        name = "disk"
        mass = 10.0
        [[node]]
        name = "shaft"
        mass = 4.0
        [[node]]
        name = "race"
        mass = 2.0
        [[node]]
        name = "casing"
        mass = 50.0
        [[element]]
        kind = "spring"
        name = "foundation"
        between = ["casing", "ground"]
        k = 1.0e7
        kxy = 2.0e6
        [[element]]
        kind = "spring"
        name = "shaft_spring"
        between = ["disk", "shaft"]
        k = 2.5e7
        [[element]]
        kind = "ball_bearing"
        name = "bearing"
        between = ["shaft", "race"]
        balls = 8
        outer_race_radius = 63.9e-3
        inner_race_radius = 40.1e-3
        clearance = 5.0e-6
        hertz = 13.34e9
        [[element]]
        kind = "spring"
        name = "support"
        between = ["race", "ground"]
        k = 2.5e6
        kxy = 5.0e5
        [[element]]
        kind = "rub"
        name = "rub"
        between = ["disk", "casing"]
        clearance = 1.0e-5
        kr = 1.0e7
    "#;

    #[test]
    fn a_static_rub_centre_is_the_mean_offset_over_one_ball_pitch() {
        // The second path: the same model with its cage turned to k/8 of a pitch (360°/8
        // /8 = 5.625° each) and the rub measured from the axis (one phase only) rests at
        // that phase's offset; the static reference's ρ0 is their mean.
        let r = parse(HUNG).unwrap();
        let s = statics(&r).unwrap();
        let mut mean = [0.0; 2];
        let mut offsets = Vec::new();
        for k in 0..RUB_CENTRE_PHASES {
            let text = HUNG
                .replace(
                    "hertz = 13.34e9",
                    &format!("hertz = 13.34e9\ncage_phase_deg = {}", 5.625 * k as f64),
                )
                .replace("kr = 1.0e7", "kr = 1.0e7\nreference = \"geometric\"");
            let phase = statics(&parse(&text).unwrap()).unwrap();
            assert_eq!(phase.rub_centres, [[0.0, 0.0]], "the axis reference");
            // disk − casing (node 3: coordinates 6, 7)
            let offset = [phase.q[0] - phase.q[6], phase.q[1] - phase.q[7]];
            offsets.push(offset);
            for a in 0..2 {
                mean[a] += offset[a] / RUB_CENTRE_PHASES as f64;
            }
        }
        for a in 0..2 {
            assert!(
                (s.rub_centres[0][a] - mean[a]).abs() < 1e-13,
                "{:?} vs {mean:?}",
                s.rub_centres
            );
        }
        // The phases differ (the mean is not the first one's), and the state reported is
        // the first phase's.
        assert!((offsets[2][0] - offsets[0][0]).abs() > 1e-9, "{offsets:?}");
        assert_eq!([s.q[0] - s.q[6], s.q[1] - s.q[7]], offsets[0]);
        assert!(s.q[7] < -4e-5, "the casing sags too: {}", s.q[7]);
        // The support's cross-coupling moves the disk sideways under its weight.
        assert!(mean[0].abs() > 1e-6, "{mean:?}");
        assert!(s.q[6].abs() > 1e-6, "and the casing: {}", s.q[6]);
    }

    #[test]
    fn the_starting_point_replaces_each_bearing_by_its_secant_spring_slack_by_its_clearance() {
        // a (1 kg) on a bearing to b (2 kg) on k = 1e5 to the ground, g = 10: the spring
        // carries both, y_b = −30/1e5; the bearing's secant Cb·√r0·Nb/4 = 1e9·√4e-6·8/4 =
        // 4e6 N/m carries a after closing r0: y_a − y_b = −10/4e6 − 4e-6.
        let r = parse(
            r#"
            name = "guess"
            gravity = true
            g = 10.0
            [[node]]
            name = "a"
            mass = 1.0
            [[node]]
            name = "b"
            mass = 2.0
            [[element]]
            kind = "ball_bearing"
            name = "bearing"
            between = ["a", "b"]
            balls = 8
            outer_race_radius = 0.06
            inner_race_radius = 0.04
            clearance = 4.0e-6
            hertz = 1.0e9
            [[element]]
            kind = "spring"
            name = "s"
            between = ["b", "ground"]
            k = 1.0e5
            "#,
        )
        .unwrap();
        let q = linear_guess(&r).unwrap();
        let yb = -30.0 / 1e5;
        let ya = yb - 10.0 / 4e6 - 4e-6;
        for (got, want) in q.iter().zip([0.0, ya, 0.0, yb]) {
            assert!((got - want).abs() < 1e-15, "{q:?}");
        }
    }

    #[test]
    fn the_state_matrix_has_the_damping_and_the_modes_their_closed_form() {
        // 2 kg on k = 200 N/m and c = 8 N s/m to the ground: ẍ = −100·x − 4·ẋ, so ωn = 10,
        // ζ = c/(2√(k m)) = 8/40 = 0.2 in x and y; with c = 100 it is overdamped,
        // λ² + 50·λ + 100 = 0: two real roots −25 ± √525 per direction, each a mode, ζ = 1.
        let text = r#"
            name = "d"
            [[node]]
            name = "m"
            mass = 2.0
            [[element]]
            kind = "spring"
            name = "s"
            between = ["m", "ground"]
            k = 200.0
            [[element]]
            kind = "damper"
            name = "c"
            between = ["m", "ground"]
            c = 8.0
        "#;
        let mut r = parse(text).unwrap();
        let a = state_matrix(&r, &[], 0.0, &[0.0, 0.0]);
        assert_eq!(
            (a[(2, 0)], a[(2, 2)], a[(3, 3)], a[(2, 3)]),
            (-100.0, -4.0, -4.0, 0.0)
        );
        assert_eq!((a[(0, 2)], a[(1, 3)], a[(0, 0)]), (1.0, 1.0, 0.0));
        let m = modes(&a);
        assert_eq!(m.len(), 2, "{m:?}");
        for mode in &m {
            assert!(
                (mode.wn_rad_s - 10.0).abs() < 1e-12 && (mode.zeta - 0.2).abs() < 1e-12,
                "{m:?}"
            );
        }
        r.set("c.c", 100.0).unwrap();
        let m = modes(&state_matrix(&r, &[], 0.0, &[0.0, 0.0]));
        let roots = [25.0 - 525f64.sqrt(), 25.0 + 525f64.sqrt()];
        assert_eq!(m.len(), 4, "{m:?}");
        for (k, mode) in m.iter().enumerate() {
            assert!(
                (mode.wn_rad_s - roots[k / 2]).abs() < 1e-9 && (mode.zeta - 1.0).abs() < 1e-12,
                "{m:?}"
            );
        }
        // Without the spring the node drifts: λ = 0 (a rigid motion, ζ = 1 by the rule, not
        // the 0/0 of −Re λ/|λ|) and λ = −c/m = −50, per direction.
        r.set("s.k", 0.0).unwrap();
        let m = modes(&state_matrix(&r, &[], 0.0, &[0.0, 0.0]));
        let wn: Vec<f64> = m.iter().map(|mode| mode.wn_rad_s).collect();
        assert_eq!(wn, [0.0, 0.0, 50.0, 50.0], "{m:?}");
        assert!(m.iter().all(|mode| mode.zeta == 1.0), "{m:?}");
    }
}
