//! The RK4 stability guard of a model file (docs/model-file.md §Guard, the rule of
//! docs/model.md §8.1): RK4's stability radius over the largest |λ| of the state matrix at
//! the statics, damping included, with every nonlinear element at its stated worst case —
//! each rub engaged at its stiffest (deep contact, kr·[[1, −μ], [μ, 1]] with |μ| = f), a
//! sliding-friction rub's rolling damping f·kr·p/v_ε at its stated deepest penetration p, and
//! each ball bearing with a stated largest deflection δ at every ball at once instead of its
//! static loads (1.5·Cb·√δ has no bound of its own, and with gravity off the bearings are
//! unloaded at rest); a bearing with none keeps its static loads' tangent.

use super::element::Kind;
use super::statics::{Statics, state_matrix};
use super::{Element, Rotor};
use crate::model::modal::StepLimit;

/// The step limit of `rotor` about its statics `st`.
pub fn step_limit(rotor: &Rotor, st: &Statics) -> Result<StepLimit, String> {
    let n = rotor.n_coords();
    // A bearing with a stated deflection leaves the statics' linearisation: its tangent is
    // the stated one (added below), not its static loads'.
    let mut linearised = rotor.clone();
    for e in linearised.elements.iter_mut() {
        if e.kind == Kind::BallBearing && e.value("guard_deflection") > 0.0 {
            e.values[Kind::BallBearing.field_index("hertz").expect("hertz")] = 0.0;
        }
    }
    let mut a = state_matrix(&linearised, &st.rub_centres, 0.0, &st.q);
    let masses = rotor.coord_masses();
    // Adds the force block −k·(Δ) of a 2 × 2 stiffness (or, at `offset` n, damping) `k`
    // between the element's nodes to the accelerations.
    let mut add = |e: &Element, k: [[f64; 2]; 2], offset: usize| {
        let a_node = rotor.coord(e.nodes[0].expect("a node"));
        let b_node = e.nodes.get(1).copied().flatten().map(|b| rotor.coord(b));
        let ends = [(a_node, 1.0)].into_iter().chain(b_node.map(|b| (b, -1.0)));
        for (row, row_sign) in ends.clone() {
            for (col, col_sign) in ends.clone() {
                for i in 0..2 {
                    for j in 0..2 {
                        a[(n + row + i, offset + col + j)] -=
                            row_sign * col_sign * k[i][j] / masses[row + i];
                    }
                }
            }
        }
    };
    for e in &rotor.elements {
        match e.kind {
            // A rub off (kr = 0) or a bearing with no stated deflection adds nothing.
            Kind::Rub => {
                let (kr, f) = (e.value("kr"), e.value("f"));
                let mu = e.value("friction_sign") * f;
                add(e, [[kr, -kr * mu], [kr * mu, kr]], 0);
                if e.choice("friction") == "sliding" {
                    // At rolling σ'(0) = 1/v_ε: the tangential force changes by f·N/v_ε per
                    // unit sliding speed, in whichever direction the tangent points.
                    let c = f * kr * e.value("guard_penetration") / e.value("slip_velocity");
                    add(e, [[c, 0.0], [0.0, c]], n);
                }
            }
            Kind::BallBearing => {
                // Every ball at δ past the clearance: Σ_j 1.5·Cb·√δ·n_j·n_jᵀ = 1.5·Cb·√δ·Nb/2·I
                // (equally spaced directions).
                let k =
                    1.5 * e.value("hertz") * e.value("guard_deflection").sqrt() * e.value("balls")
                        / 2.0;
                add(e, [[k, 0.0], [0.0, k]], 0);
            }
            _ => {}
        }
    }
    StepLimit::of_state_matrix(&a).map_err(|e| format!("model \"{}\": {e}", rotor.name))
}

/// The ball bearings the guard has no bound for: unloaded at the statics `st` (the inner −
/// outer displacement within the clearance, so no ball touches at any cage angle) and with
/// no stated `guard_deflection` — their Hertz stiffness is then absent from the guard,
/// though a run that loads them meets it.
pub fn unbounded_bearings<'a>(rotor: &'a Rotor, st: &Statics) -> Vec<&'a Element> {
    rotor
        .of_kind(Kind::BallBearing)
        .filter(|e| e.value("guard_deflection") == 0.0)
        .filter(|e| {
            let at = |k: usize| {
                e.nodes.get(k).copied().flatten().map_or([0.0; 2], |n| {
                    let c = rotor.coord(n);
                    [st.q[c], st.q[c + 1]]
                })
            };
            let (inner, outer) = (at(0), at(1));
            (inner[0] - outer[0]).hypot(inner[1] - outer[1]) <= e.value("clearance")
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::modal::RK4_STABILITY_RADIUS;
    use crate::rotor::file::parse;
    use crate::rotor::file::tests::JEFFCOTT;
    use crate::rotor::statics::statics;
    use num_complex::Complex64;

    /// 2 kg on an 8-ball bearing to the ground (Cb = 1e10, r0 = 1 µm), nothing else, gravity
    /// off.
    const ONE_BEARING: &str = r#"
            name = "b"
            gravity = false
            [[node]]
            name = "m"
            mass = 2.0
            [[element]]
            kind = "ball_bearing"
            name = "b"
            between = ["m", "ground"]
            balls = 8
            outer_race_radius = 0.05
            inner_race_radius = 0.03
            clearance = 1.0e-6
            hertz = 1.0e10
        "#;

    /// The largest |λ| of m·λ² + c·λ + (a ± i·b) = 0 (isotropic damping c, stiffness
    /// [[a, −b], [b, a]] on one node of mass m).
    fn closed_form(m: f64, c: f64, a: f64, b: f64) -> f64 {
        let mut top = 0.0f64;
        for sign in [1.0, -1.0] {
            let k = Complex64::new(a, sign * b);
            let root = (Complex64::from(c * c) - 4.0 * m * k).sqrt();
            for l in [(-c + root) / (2.0 * m), (-c - root) / (2.0 * m)] {
                top = top.max(l.norm());
            }
        }
        top
    }

    fn limit(r: &Rotor) -> StepLimit {
        step_limit(r, &statics(r).unwrap()).unwrap()
    }

    #[test]
    fn a_rub_is_engaged_at_its_stiffest_whether_or_not_it_touches_at_rest() {
        // The Jeffcott disk rests in its clearance; the guard takes kr·[[1, −μ], [μ, 1]] on
        // top of k: a = k + kr = 6e6, b = kr·μ = 5e5 (μ = s·f = 0.1), m = 10, c = 200.
        let mut r = parse(JEFFCOTT).unwrap();
        let l = limit(&r);
        let want = closed_form(10.0, 200.0, 6e6, 5e5);
        assert!(
            (l.lambda_max - want).abs() < 1e-9 * want,
            "{} vs {want}",
            l.lambda_max
        );
        assert_eq!(l.max_step, RK4_STABILITY_RADIUS / l.lambda_max);
        // A clockwise friction sign gives the same |λ|; without the rub, √(k/m) damped.
        r.set("rub.friction_sign", -1.0).unwrap();
        assert!((limit(&r).lambda_max - want).abs() < 1e-9 * want);
        r.set("rub.kr", 0.0).unwrap();
        let free = closed_form(10.0, 200.0, 1e6, 0.0);
        assert!((limit(&r).lambda_max - free).abs() < 1e-9 * free);
    }

    #[test]
    fn sliding_friction_adds_its_rolling_damping_at_the_stated_penetration() {
        // c = f·kr·p/v_ε = 0.1·5e6·1e-4/1e-3 = 5e4 N s/m on top of the shaft's 200.
        let text = JEFFCOTT.replace(
            "f = 0.1",
            "f = 0.1\nfriction = \"sliding\"\ncontact_radius = 0.05\nguard_penetration = 1e-4",
        );
        let mut r = parse(&text).unwrap();
        let want = closed_form(10.0, 200.0 + 5e4, 6e6, 5e5);
        let got = limit(&r).lambda_max;
        assert!((got - want).abs() < 1e-9 * want, "{got} vs {want}");
        // No stated penetration: no damping of its own (the spin law's bound).
        r.set("rub.guard_penetration", 0.0).unwrap();
        let spin = closed_form(10.0, 200.0, 6e6, 5e5);
        assert!((limit(&r).lambda_max - spin).abs() < 1e-9 * spin);
    }

    #[test]
    fn a_stated_deflection_replaces_the_static_loads_of_a_bearing() {
        let text = ONE_BEARING;
        let mut r = parse(text).unwrap();
        // Unloaded at rest: no stiffness, no limit.
        let l = limit(&r);
        assert_eq!((l.lambda_max, l.max_step), (0.0, f64::INFINITY));
        // Every ball 1 µm past the clearance: k = 1.5·1e10·1e-3·8/2 = 6e7, |λ| = √(k/m).
        r.set("b.guard_deflection", 1e-6).unwrap();
        let want = (6e7f64 / 2.0).sqrt();
        assert!((limit(&r).lambda_max - want).abs() < 1e-9 * want);
        // Under gravity the static loads stiffen y; the stated case replaces them (adding
        // them would give more).
        r.gravity = true;
        assert!((limit(&r).lambda_max - want).abs() < 1e-9 * want);
        r.set("b.guard_deflection", 0.0).unwrap();
        let loaded = limit(&r).lambda_max;
        assert!(
            loaded > 0.0 && (loaded - want).abs() > 1e-3 * want,
            "{loaded}"
        );
    }

    #[test]
    fn a_rub_between_two_nodes_couples_them_with_opposite_signs() {
        // A disk (10 kg on 1e6 N/m, 200 N s/m) and a stator (50 kg on 2e7 N/m, 1000 N s/m),
        // each to the ground, a link (3e6 N/m) and the rub between them (kr = 5e6, μ = 0.1):
        // against the state matrix assembled here by hand, K = [[k1·I + B, −B], [−B, k2·I +
        // B]] with B = kl·I + kr·[[1, −μ], [μ, 1]]. (Without the link, turning the stator's
        // coordinates over would give the same |λ| for either sign of the coupling.)
        let text = r#"
            name = "two"
            gravity = false
            [[node]]
            name = "disk"
            mass = 10.0
            [[node]]
            name = "stator"
            mass = 50.0
            [[element]]
            kind = "spring"
            name = "shaft"
            between = ["disk", "ground"]
            k = 1.0e6
            [[element]]
            kind = "spring"
            name = "mount"
            between = ["stator", "ground"]
            k = 2.0e7
            [[element]]
            kind = "spring"
            name = "link"
            between = ["disk", "stator"]
            k = 3.0e6
            [[element]]
            kind = "damper"
            name = "shaft_damping"
            between = ["disk", "ground"]
            c = 200.0
            [[element]]
            kind = "damper"
            name = "mount_damping"
            between = ["stator", "ground"]
            c = 1000.0
            [[element]]
            kind = "rub"
            name = "rub"
            between = ["disk", "stator"]
            clearance = 1.0e-4
            kr = 5.0e6
            f = 0.1
        "#;
        let r = parse(text).unwrap();
        let (kr, mu) = (5e6, 0.1);
        let kl = 3e6;
        let rub = [[kl + kr, -kr * mu], [kr * mu, kl + kr]];
        let (mass, k, c) = (
            [10.0, 10.0, 50.0, 50.0],
            [1e6, 1e6, 2e7, 2e7],
            [200.0, 200.0, 1e3, 1e3],
        );
        let mut a = nalgebra::DMatrix::<f64>::zeros(8, 8);
        for i in 0..4 {
            a[(i, 4 + i)] = 1.0;
            a[(4 + i, i)] -= k[i] / mass[i];
            a[(4 + i, 4 + i)] -= c[i] / mass[i];
            for j in 0..4 {
                let sign = if (i < 2) == (j < 2) { 1.0 } else { -1.0 };
                a[(4 + i, j)] -= sign * rub[i % 2][j % 2] / mass[i];
            }
        }
        let want = a
            .complex_eigenvalues()
            .iter()
            .fold(0.0f64, |m, l| m.max(l.norm()));
        let got = limit(&r).lambda_max;
        assert!((got - want).abs() < 1e-9 * want, "{got} vs {want}");
    }

    #[test]
    fn a_bearing_unloaded_at_rest_without_a_stated_deflection_is_named() {
        // The 2 kg on one bearing to the ground: unloaded with gravity off, so the guard has
        // no bound for it until a deflection is stated; under gravity its weight sags it
        // past the 1 µm clearance and loads it.
        let text = ONE_BEARING;
        let mut r = parse(text).unwrap();
        let names = |r: &Rotor| -> Vec<String> {
            unbounded_bearings(r, &statics(r).unwrap())
                .iter()
                .map(|e| e.name.clone())
                .collect()
        };
        assert_eq!(names(&r), ["b"]);
        r.set("b.guard_deflection", 1e-6).unwrap();
        assert!(names(&r).is_empty());
        r.set("b.guard_deflection", 0.0).unwrap();
        r.gravity = true;
        let st = statics(&r).unwrap();
        assert!(st.q[1].abs() > 1e-6, "the sag {} m", st.q[1]);
        assert!(names(&r).is_empty());
        // Between two nodes each on its own spring with the same k/m (cross-coupled, so
        // that they sag sideways too), both move alike and the bearing between them stays
        // unloaded: what counts is inner − outer.
        let pair = format!(
            "{}\n{}",
            text.replace("gravity = false", "gravity = true")
                .replace("[\"m\", \"ground\"]", "[\"m\", \"housing\"]"),
            r#"
            [[node]]
            name = "housing"
            mass = 4.0
            [[element]]
            kind = "spring"
            name = "shaft"
            between = ["m", "ground"]
            kxx = 2.0e6
            kyy = 2.0e6
            kxy = 1.0e6
            kyx = 1.0e6
            [[element]]
            kind = "spring"
            name = "mount"
            between = ["housing", "ground"]
            kxx = 4.0e6
            kyy = 4.0e6
            kxy = 2.0e6
            kyx = 2.0e6
            "#
        );
        let r = parse(&pair).unwrap();
        let st = statics(&r).unwrap();
        // K·q = (0, −m·g) per node: q = (1, −2)·9.81e-6/1.5 m.
        let sag = [9.81e-6 / 1.5, -2.0 * 9.81e-6 / 1.5];
        for (got, want) in st.q[..2].iter().zip(sag) {
            assert!((got - want).abs() < 1e-12, "{:?} m", &st.q[..2]);
        }
        assert_eq!(names(&r), ["b"]);
    }
}
