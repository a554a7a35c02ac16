//! The forces of any model on its coordinates (docs/model-file.md §Forces), written once and
//! generic over the number type (f64, and forward-mode duals for the exact Jacobian): each
//! element kind's law of docs/model.md §2, between the element's own nodes.
//!
//! SI units: q [m], v [m/s], forces [N]. The linear elements act element by element (the
//! model's own sparse products), not through the assembled matrices.

use super::element::Kind;
use super::{Element, Rotor};
use crate::model::Real;
use crate::model::rhs::rub_law;
use std::f64::consts::TAU;

/// The drive at one instant: the rotor angle φ = ω·t [rad] and the speed ω [rad/s].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Drive {
    pub angle: f64,
    pub speed: f64,
}

/// The cage fraction Ri/(Ro + Ri) of a ball bearing (docs/model.md §2.1).
pub fn cage_ratio(e: &Element) -> f64 {
    let (ro, ri) = (e.value("outer_race_radius"), e.value("inner_race_radius"));
    ri / (ro + ri)
}

/// The ball-passage order of the first ball bearing of `rotor` (balls × cage ratio: the
/// balls pass a point of the outer race BN times a revolution), `None` without one.
pub fn ball_pass_order(rotor: &Rotor) -> Option<f64> {
    let b = rotor.of_kind(Kind::BallBearing).next()?;
    Some(b.value("balls") * cage_ratio(b))
}

/// The rub element a sweep observes: the one named, or the first (`None` without rubs or
/// with no rub of that name).
pub fn observed_rub<'a>(rotor: &'a Rotor, name: Option<&str>) -> Option<&'a Element> {
    let mut rubs = rotor.of_kind(Kind::Rub);
    match name {
        None => rubs.next(),
        Some(name) => rubs.find(|e| e.name == name),
    }
}

/// The signed friction coefficient of a rub with `friction = "sliding"`
/// (docs/model-file.md §Forces): f times the regularised direction σ(v) = v/√(v² + v_ε²) of the
/// sliding velocity v = s·ω·R + ḋ·t at the contact — the spin's surface speed plus the
/// whirl, with t = (−dy, dx)/r the counter-clockwise tangent of the gap d — so that rolling
/// (v = 0) carries no friction and backward whirl can reverse it. `surface` is s·ω·R,
/// `slip` v_ε, (vx, vy) = ḋ, all in one unit of velocity.
#[inline(always)]
pub fn sliding_friction<T: Real>(f: T, surface: T, slip: T, d: [T; 2], v: [T; 2]) -> T {
    let [dx, dy] = d;
    // At r = 0 (no contact) the tangent is taken as zero rather than 0/0.
    let r = (dx * dx + dy * dy)
        .sqrt()
        .max(T::from_f64(f64::MIN_POSITIVE));
    let sliding = surface + (v[1] * dx - v[0] * dy) / r;
    f * sliding / (sliding * sliding + slip * slip).sqrt()
}

/// The forces on every coordinate at positions `q` and velocities `v`; `rub_centres` holds
/// each rub element's reference offset ρ0 [m], in file order (zero for `reference =
/// "geometric"`).
pub fn forces<T: Real>(
    rotor: &Rotor,
    rub_centres: &[[f64; 2]],
    drive: Drive,
    q: &[T],
    v: &[T],
) -> Vec<T> {
    let n = rotor.n_coords();
    assert!(
        q.len() == n && v.len() == n,
        "a state of the model's coordinates"
    );
    let mut f = vec![T::zero(); n];
    let c = |x: f64| T::from_f64(x);
    // The pair's relative (x, y) of `s` (q or v): node a minus node b, or a alone to ground.
    let relative = |e: &Element, s: &[T]| {
        let a = rotor.coord(e.nodes[0].expect("the first is a node"));
        match e.nodes[1] {
            Some(b) => {
                let b = rotor.coord(b);
                (s[a] - s[b], s[a + 1] - s[b + 1])
            }
            None => (s[a], s[a + 1]),
        }
    };
    // Applies (fx, fy) to the element's first node and the opposite to its second.
    let apply = |f: &mut [T], e: &Element, fx: T, fy: T| {
        let a = rotor.coord(e.nodes[0].expect("the first is a node"));
        f[a] += fx;
        f[a + 1] += fy;
        if let Some(b) = e.nodes.get(1).copied().flatten() {
            let b = rotor.coord(b);
            f[b] -= fx;
            f[b + 1] -= fy;
        }
    };
    let mut rubs = rub_centres.iter();
    for e in &rotor.elements {
        let w = &e.values;
        match e.kind {
            Kind::Spring => {
                let (dx, dy) = relative(e, q);
                let fx = c(w[0]) * dx + c(w[2]) * dy;
                let fy = c(w[3]) * dx + c(w[1]) * dy;
                apply(&mut f, e, -fx, -fy);
            }
            Kind::Damper => {
                let (dx, dy) = relative(e, v);
                let fx = c(w[0]) * dx + c(w[2]) * dy;
                let fy = c(w[3]) * dx + c(w[1]) * dy;
                apply(&mut f, e, -fx, -fy);
            }
            Kind::BallBearing => {
                // docs/model.md §2.1: the deformation at ball j from the inner race's
                // displacement relative to the outer race; the load on the outer race.
                let (dx, dy) = relative(e, q);
                let balls = e.value("balls") as u32;
                let (r0, hertz) = (c(e.value("clearance")), c(e.value("hertz")));
                let theta1 = cage_ratio(e) * drive.angle + e.value("cage_phase_deg").to_radians();
                let (mut gx, mut gy) = (T::zero(), T::zero());
                for j in 0..balls {
                    let theta = theta1 + TAU * j as f64 / balls as f64;
                    let (cj, sj) = (c(theta.cos()), c(theta.sin()));
                    let load = (dx * cj + dy * sj - r0).pow_3_2_positive();
                    gx += load * cj;
                    gy += load * sj;
                }
                apply(&mut f, e, -hertz * gx, -hertz * gy);
            }
            Kind::Rub => {
                // docs/model.md §2.2: the gap from the reference offset ρ0, the contact
                // force on the rotor node, friction s·f across the normal.
                let centre = rubs.next().expect("a centre per rub element");
                let (gx, gy) = relative(e, q);
                let (dx, dy) = (gx - c(centre[0]), gy - c(centre[1]));
                let (kr, delta) = (c(e.value("kr")), c(e.value("clearance")));
                let s = e.value("friction_sign");
                let friction = match e.choice("friction") {
                    "sliding" => {
                        let (vx, vy) = relative(e, v);
                        let surface = c(s * drive.speed * e.value("contact_radius"));
                        let slip = c(e.value("slip_velocity"));
                        sliding_friction(c(e.value("f")), surface, slip, [dx, dy], [vx, vy])
                    }
                    _ => c(s * e.value("f")),
                };
                let [px, py] = rub_law(kr, delta, friction, dx, dy);
                apply(&mut f, e, px, py);
            }
            Kind::Imbalance => {
                // eq. 1: m·e·ω² along the heavy spot at φ + its phase.
                let node = e.nodes[0].expect("a node");
                let me = e.value("me") + rotor.nodes[node].mass * e.value("e");
                let amp = me * drive.speed * drive.speed;
                let at = drive.angle + e.value("phase_deg").to_radians();
                apply(&mut f, e, c(amp * at.cos()), c(amp * at.sin()));
            }
        }
    }
    if rotor.gravity {
        for (i, node) in rotor.nodes.iter().enumerate() {
            f[rotor.coord(i) + 1] -= c(node.mass * rotor.g);
        }
    }
    f
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rotor::file::parse;
    use crate::rotor::file::tests::JEFFCOTT;

    fn close(a: &[f64], b: &[f64]) {
        assert_eq!(a.len(), b.len());
        for (x, y) in a.iter().zip(b) {
            assert!((x - y).abs() <= 1e-12 * y.abs().max(1.0), "{a:?} vs {b:?}");
        }
    }

    #[test]
    fn a_jeffcott_disk_in_contact_by_hand() {
        // x = 200 µm against δ = 100 µm, ẋ = 0.1 m/s, ω = 100 rad/s at φ = 0:
        // spring −k·x = −200 N, damper −c·ẋ = −20 N, rub factor kr·(1 − δ/r) = 2.5e6 N/m:
        // normal −2.5e6·2e-4 = −500 N on x, friction −2.5e6·(s·f·x) = −50 N on y;
        // imbalance m·e·ω² = 1e-4·1e4 = 1 N on x.
        let r = parse(JEFFCOTT).unwrap();
        let drive = Drive {
            angle: 0.0,
            speed: 100.0,
        };
        let f = forces(&r, &[[0.0, 0.0]], drive, &[2e-4, 0.0], &[0.1, 0.0]);
        close(&f, &[-200.0 - 20.0 - 500.0 + 1.0, -50.0]);
        // Inside the clearance no rub; the imbalance turns with φ.
        let quarter = Drive {
            angle: std::f64::consts::FRAC_PI_2,
            speed: 100.0,
        };
        let f = forces(&r, &[[0.0, 0.0]], quarter, &[5e-5, 0.0], &[0.0, 0.0]);
        close(&f, &[-50.0 + 1.0 * quarter.angle.cos(), 1.0]);
    }

    #[test]
    fn sliding_friction_follows_the_sliding_velocity_at_the_contact() {
        // The disk at (2e-4, 0) against δ = 1e-4, kr = 1e6: N = 100 N along −x, the tangent
        // t = (0, 1); f = 0.2, R = 5 cm at ω = 100 rad/s: a surface speed of 5 m/s.
        let text = JEFFCOTT.replace("f = 0.1", "f = 0.2").replace(
            "kr = 5.0e6",
            "kr = 1.0e6\nfriction = \"sliding\"\ncontact_radius = 0.05",
        );
        let mut r = parse(&text).unwrap();
        r.set("shaft.k", 0.0).unwrap();
        r.set("shaft_damping.c", 0.0).unwrap();
        r.set("unbalance.me", 0.0).unwrap();
        let drive = Drive {
            angle: 0.0,
            speed: 100.0,
        };
        let at = |r: &Rotor, vy: f64| forces(r, &[[0.0, 0.0]], drive, &[2e-4, 0.0], &[0.0, vy]);
        // No whirl: sliding at 5 m/s, σ = 5/√(25 + 1e-6): the spin law's −f·N·t to 2e-8.
        let spin = at(&r, 0.0);
        close(&spin, &[-100.0, -20.0 * 5.0 / (25.0f64 + 1e-6).sqrt()]);
        // Backward whirl at the surface speed: rolling, no friction.
        close(&at(&r, -5.0), &[-100.0, 0.0]);
        // A little faster: sliding backwards at the slip velocity 1 mm/s, σ = −1/√2.
        close(&at(&r, -5.001), &[-100.0, 20.0 / 2f64.sqrt()]);
        // A clockwise spin (s = −1) reverses the surface speed.
        r.set("rub.friction_sign", -1.0).unwrap();
        close(
            &at(&r, 0.0),
            &[-100.0, 20.0 * 5.0 / (25.0f64 + 1e-6).sqrt()],
        );
        // Out of contact, and at the centre with no clearance, no force (and no 0/0).
        assert_eq!(
            forces(&r, &[[0.0, 0.0]], drive, &[5e-5, 0.0], &[0.0, 1.0]),
            [0.0, 0.0]
        );
        r.set("rub.clearance", 0.0).unwrap();
        assert_eq!(
            forces(&r, &[[0.0, 0.0]], drive, &[0.0, 0.0], &[1.0, 1.0]),
            [0.0, 0.0]
        );
    }

    #[test]
    fn a_rub_is_measured_from_its_centre_with_its_friction_sign_and_loads_the_stator() {
        // Rotor at (2e-4, 3e-4), stator at (0, 1e-4), centre (2e-4, 1e-4): gap (0, 1e-4)
        // against δ = 5e-5, factor 1e6·(1 − 0.5) = 5e5; s·f = −0.2: Px = −5e5·(0 + 0.2·1e-4)
        // = −10, Py = −5e5·(−0.2·0 + 1e-4) = −50. The stator carries the opposite.
        let text = r#"
            name = "r"
            [[node]]
            name = "rotor"
            mass = 1.0
            [[node]]
            name = "stator"
            mass = 2.0
            [[element]]
            kind = "rub"
            name = "rub"
            between = ["rotor", "stator"]
            clearance = 5.0e-5
            kr = 1.0e6
            f = 0.2
            friction_sign = -1
        "#;
        let r = parse(text).unwrap();
        let drive = Drive {
            angle: 1.0,
            speed: 10.0,
        };
        let f = forces(
            &r,
            &[[2e-4, 1e-4]],
            drive,
            &[2e-4, 3e-4, 0.0, 1e-4],
            &[0.0; 4],
        );
        close(&f, &[-10.0, -50.0, 10.0, 50.0]);
    }

    #[test]
    fn a_cross_coupled_spring_and_damper_between_two_nodes_and_gravity_by_hand() {
        let text = r#"
            name = "two"
            gravity = true
            g = 10.0
            [[node]]
            name = "a"
            mass = 2.0
            [[node]]
            name = "b"
            mass = 3.0
            [[element]]
            kind = "spring"
            name = "s"
            between = ["a", "b"]
            kxx = 1.0
            kyy = 2.0
            kxy = 3.0
            kyx = 4.0
            [[element]]
            kind = "damper"
            name = "d"
            between = ["a", "b"]
            cxx = 10.0
            cyy = 20.0
            cxy = 30.0
            cyx = 40.0
        "#;
        let r = parse(text).unwrap();
        let drive = Drive {
            angle: 0.0,
            speed: 0.0,
        };
        // q_a − q_b = (1, 2) − (0.5, −1) = (0.5, 3): spring (1·0.5 + 3·3, 4·0.5 + 2·3) =
        // (9.5, 8); v_a − v_b = (0.1, 0) − (0, 0.1) = (0.1, −0.1): damper (10·0.1 − 30·0.1,
        // 40·0.1 − 20·0.1) = (−2, 2). a gets −(7.5, 10) and −m g = −20 on y; b the opposite
        // and −30.
        let f = forces(
            &r,
            &[],
            drive,
            &[1.0, 2.0, 0.5, -1.0],
            &[0.1, 0.0, 0.0, 0.1],
        );
        close(&f, &[-7.5, -10.0 - 20.0, 7.5, 10.0 - 30.0]);
    }

    #[test]
    fn a_ball_bearing_loads_the_balls_its_displacement_closes_at_the_cage_angle() {
        // Four balls, Ro 0.06, Ri 0.04: the cage turns at 0.4 of the shaft. At φ = π/8 and a
        // cage phase of 0 ball 1 sits at 0.4·π/8 = π/20. The inner race displaced by
        // r0 + 1 µm along ball 1 closes it alone (the next ball at π/20 + π/2 sees only
        // −r0): the load Cb·(1e-6)^1.5 = 1e10·1e-9 = 10 N along π/20, on the outer race
        // (+) and the inner one (−).
        let text = r#"
            name = "b"
            [[node]]
            name = "inner"
            mass = 1.0
            [[node]]
            name = "outer"
            mass = 1.0
            [[element]]
            kind = "ball_bearing"
            name = "b"
            between = ["inner", "outer"]
            balls = 4
            outer_race_radius = 0.06
            inner_race_radius = 0.04
            clearance = 5.0e-6
            hertz = 1.0e10
        "#;
        let mut r = parse(text).unwrap();
        assert!((cage_ratio(&r.elements[0]) - 0.4).abs() < 1e-15);
        let drive = Drive {
            angle: std::f64::consts::PI / 8.0,
            speed: 50.0,
        };
        let at = std::f64::consts::PI / 20.0;
        let d = 6e-6;
        let q = [d * at.cos(), d * at.sin(), 0.0, 0.0];
        let f = forces(&r, &[], drive, &q, &[0.0; 4]);
        let (fx, fy) = (10.0 * at.cos(), 10.0 * at.sin());
        for (got, want) in f.iter().zip([-fx, -fy, fx, fy]) {
            assert!((got - want).abs() < 1e-9, "{f:?}");
        }
        // A cage phase of a quarter turn puts ball 4 (at −π/2 + π/2) where ball 1 was: the
        // same load. Half a pitch (45°) later no ball is closed by 1 µm: no load.
        r.set("b.cage_phase_deg", 90.0).unwrap();
        let g = forces(&r, &[], drive, &q, &[0.0; 4]);
        assert!(f.iter().zip(&g).all(|(a, b)| (a - b).abs() < 1e-9), "{g:?}");
        r.set("b.cage_phase_deg", 45.0).unwrap();
        let g = forces(&r, &[], drive, &q, &[0.0; 4]);
        assert_eq!(g, [0.0; 4]);
        // A cage phase of +10° turns ball 1 to π/20 + 10°: it closes by 6e-6·cos 10° − r0
        // and pushes the outer race along its own angle, not along π/20 − 10°.
        r.set("b.cage_phase_deg", 10.0).unwrap();
        let g = forces(&r, &[], drive, &q, &[0.0; 4]);
        let ball = at + 10f64.to_radians();
        let load = 1e10 * (d * 10f64.to_radians().cos() - 5e-6).powf(1.5);
        let (fx, fy) = (load * ball.cos(), load * ball.sin());
        for (got, want) in g.iter().zip([-fx, -fy, fx, fy]) {
            assert!((got - want).abs() < 1e-9, "{g:?}");
        }
    }

    #[test]
    fn an_imbalance_of_the_nodes_own_mass_at_its_phase() {
        // e = 1e-5 m on the 10 kg disk at 90°: m·e·ω² = 1e-4·200² = 4 N along y at φ = 0.
        let text = JEFFCOTT.replace(
            "me = 1.0e-4\nphase_deg = 0.0",
            "e = 1.0e-5\nphase_deg = 90.0",
        );
        let r = parse(&text).unwrap();
        let drive = Drive {
            angle: 0.0,
            speed: 200.0,
        };
        let f = forces(&r, &[[0.0, 0.0]], drive, &[0.0, 0.0], &[0.0, 0.0]);
        close(&f, &[0.0, 4.0]);
    }

    #[test]
    fn the_ball_pass_order_and_the_observed_rub_of_a_model() {
        // The paper's rotor as a file has the hand-written model's BN (docs/model.md §2.1).
        let chen = parse(include_str!("../../models/chen2010.toml")).unwrap();
        let bn = ball_pass_order(&chen).unwrap();
        let hand = crate::model::Params::default().ball_pass_order();
        assert!((bn - hand).abs() < 1e-12 * hand, "{bn} {hand}");
        assert!((bn - 3.0846).abs() < 1e-4, "{bn}");
        // Ri/(Ri + Ro) of the first bearing, times its balls, by hand.
        let text = chen.clone();
        let b = text.of_kind(Kind::BallBearing).next().unwrap();
        let (ro, ri) = (b.value("outer_race_radius"), b.value("inner_race_radius"));
        assert_eq!(bn, b.value("balls") * ri / (ro + ri));
        let j = parse(JEFFCOTT).unwrap();
        assert_eq!(ball_pass_order(&j), None);
        assert_eq!(observed_rub(&j, None).unwrap().name, "rub");
        assert_eq!(observed_rub(&j, Some("rub")).unwrap().name, "rub");
        assert!(observed_rub(&j, Some("seal")).is_none());
        assert_eq!(
            observed_rub(&chen, None).unwrap().name,
            chen.of_kind(Kind::Rub).next().unwrap().name
        );
        let mut two = JEFFCOTT.to_string();
        two.push_str(
            "[[element]]\nkind = \"rub\"\nname = \"seal\"\nbetween = [\"disk\", \"ground\"]\nclearance = 2.0e-4\nkr = 1.0e6\n",
        );
        let two = parse(&two).unwrap();
        assert_eq!(observed_rub(&two, None).unwrap().name, "rub");
        assert_eq!(observed_rub(&two, Some("seal")).unwrap().value("kr"), 1.0e6);
    }
}
