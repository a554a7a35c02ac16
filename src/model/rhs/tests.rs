//! The force laws against hand-computed cases, and the two scalings against each other.
//! Unit tests (not in tests/) so that `cargo mutants --lib` runs them on every mutant.

use super::{Balls, bearing_forces, dof, forces, rhs, rub_force, rub_gap, stator_force};
use crate::model::{Coeffs, NQ, NY, Params, Phase, Scaling, static_equilibrium};
use std::f64::consts::{FRAC_PI_2, PI};

/// Relative difference |a − b| / |b|.
fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

fn si_coeffs(p: &Params) -> Coeffs<f64> {
    Coeffs::new(p, 0.0, &Scaling::si([0.0, 0.0]))
}

/// Phase with the rotor at 0 and ball 1 at `cage` [rad].
fn cage_at(cage: f64) -> Phase<f64> {
    Phase::from_angles(0.0, cage)
}

#[test]
fn one_loaded_ball_gives_the_hertz_force() {
    // Four balls, ball 1 at the bottom (270°): only it is loaded when the inner race drops
    // by r0 + 2 µm. Hand value: F = Cb δ^{3/2} with δ = 2 µm.
    let p = Params {
        nb: 4,
        ..Params::default()
    };
    let c = si_coeffs(&p);
    let drop = p.r0 + 2e-6;
    let f = bearing_forces(&c, &cage_at(1.5 * PI), [0.0, -drop, 0.0, 0.0]);
    let expected = 13.34e9 * (2e-6f64).powf(1.5); // 37.73 N, on the outer race, downward
    assert!(rel(-f[1], expected) < 1e-12, "{} vs {expected}", -f[1]);
    assert!(f[0].abs() < 1e-9 * expected);
    // The left bearing is centred: every ball sits at −r0, no force.
    assert_eq!([f[2], f[3]], [0.0, 0.0]);
}

#[test]
fn oblique_ball_load_with_an_odd_ball_count() {
    // Nb = 1 (odd: no pairing). Ball at 30°, inner race displaced by 8 µm at 10°:
    // δ = 8 cos 20° − 5 µm.
    let p = Params {
        nb: 1,
        ..Params::default()
    };
    let c = si_coeffs(&p);
    let a = 30f64.to_radians();
    let (d, phi) = (8e-6, 10f64.to_radians());
    let f = bearing_forces(&c, &cage_at(a), [d * phi.cos(), d * phi.sin(), 0.0, 0.0]);
    let delta = d * (a - phi).cos() - p.r0;
    let mag = p.cb * delta.powf(1.5);
    assert!(rel(f[0], mag * a.cos()) < 1e-12);
    assert!(rel(f[1], mag * a.sin()) < 1e-12);
}

#[test]
fn paired_balls_agree_with_every_ball_evaluated() {
    // Even Nb uses the pair symmetry e_{j+Nb/2} = −e_j; compare with all Nb directions.
    let p = Params::default();
    let paired = si_coeffs(&p);
    assert!(paired.balls.paired);
    let full = Balls {
        count: 8,
        paired: false,
        ..Balls::new(8)
    };
    let unpaired = Coeffs {
        balls: full,
        ..paired
    };
    for (cage, d) in [
        (0.0, [1e-6, -1.2e-5, -3e-6, 8e-6]),
        (0.37, [7e-6, 6e-6, 2e-6, -1.1e-5]),
        (2.1, [-9e-6, 1e-7, 4e-6, 4e-6]),
    ] {
        let a = bearing_forces(&paired, &cage_at(cage), d);
        let b = bearing_forces(&unpaired, &cage_at(cage), d);
        let scale = b.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        assert!(scale > 1.0, "the case loads some balls");
        for i in 0..4 {
            assert!((a[i] - b[i]).abs() <= 1e-12 * scale, "{a:?} vs {b:?}");
        }
    }
}

fn rub_params(sign: i32) -> Params {
    Params {
        kr: 1e7,
        delta: 1e-5,
        f: 0.1,
        friction_sign: sign,
        ..Params::default()
    }
}

#[test]
fn rub_force_is_zero_inside_the_clearance() {
    let c = si_coeffs(&rub_params(1));
    for (dx, dy) in [(0.0, 0.0), (5e-6, 0.0), (-6e-6, 7e-6), (0.0, -9.99e-6)] {
        assert_eq!(rub_force(&c, dx, dy), (0.0, 0.0), "at ({dx}, {dy})");
    }
}

#[test]
fn rub_force_splits_into_normal_and_friction_for_both_signs() {
    // Disk 20 µm out along +x: PN = kr (r − δ) = 100 N inward, PT = f PN = 10 N.
    // The disk surface at the contact point moves along +y (CCW spin); friction with
    // s = +1 opposes it (−y); s = −1 (eq. 3 as printed) pushes along it (+y).
    for (sign, expected_y) in [(1, -10.0), (-1, 10.0)] {
        let c = si_coeffs(&rub_params(sign));
        let (px, py) = rub_force(&c, 2e-5, 0.0);
        assert!(rel(px, -100.0) < 1e-12, "normal {px}");
        assert!(rel(py, expected_y) < 1e-12, "friction {py} for s = {sign}");
    }
    // An oblique contact: the normal part along −n, the friction part along ∓t.
    let c = si_coeffs(&rub_params(1));
    let (r, a) = (1.6e-5, 2.0f64);
    let (px, py) = rub_force(&c, r * a.cos(), r * a.sin());
    let (n, t) = ((a.cos(), a.sin()), (-a.sin(), a.cos()));
    let normal = px * n.0 + py * n.1;
    let tangential = px * t.0 + py * t.1;
    assert!(rel(normal, -1e7 * 6e-6) < 1e-12);
    assert!(rel(tangential, -0.1 * 1e7 * 6e-6) < 1e-12);
}

#[test]
fn rub_acts_on_disk_and_stator_with_opposite_signs() {
    let p = rub_params(1);
    let c = si_coeffs(&p);
    let mut y = [0.0; NY];
    y[dof::XRP] = 2e-5;
    y[dof::XC] = -1e-6;
    let with = forces(&c, &cage_at(0.0), &y);
    let c0 = Coeffs { kr: 0.0, ..c };
    let without = forces(&c0, &cage_at(0.0), &y);
    let disk = with[dof::XRP] - without[dof::XRP];
    let stator = with[dof::XC] - without[dof::XC];
    assert!(rel(disk, -1e7 * 1.1e-5) < 1e-9);
    assert!(rel(stator, -disk) < 1e-12);
}

#[test]
fn gravity_off_leaves_the_bearings_unloaded_at_rest() {
    let p = Params {
        gravity: false,
        ..Params::default()
    };
    let eq = static_equilibrium(&p).unwrap();
    assert_eq!(eq.q, [0.0; NQ]);
    assert_eq!(eq.rub_centre, [0.0, 0.0]);
    let c = Coeffs::new(
        &Params {
            e: 0.0,
            ..p.clone()
        },
        0.0,
        &Scaling::si([0.0, 0.0]),
    );
    for cage in [0.0, 0.3, FRAC_PI_2] {
        let b = bearing_forces(&c, &cage_at(cage), [0.0; 4]);
        assert_eq!(b, [0.0; 4], "ball loads at rest without gravity");
        assert_eq!(forces(&c, &cage_at(cage), &[0.0; NY]), [0.0; NQ]);
    }
}

#[test]
fn deviation_form_agrees_with_the_si_form() {
    // The scaled deviation equations (µm, τ = ωt, about the static equilibrium) are the SI
    // equations in other units: dq/dt = Lω w, d²q/dt² = Lω² dw/dτ (docs/model.md §8.3).
    for (kt, kr, speed) in [
        (2.5e6, 2.5e7, 1000.0),
        (2.5e7, 1.25e8, 1500.0),
        (2.5e8, 0.0, 300.0),
    ] {
        let mut p = Params::default();
        p.set_f64("kt", kt).unwrap();
        p.kr = kr;
        let eq = static_equilibrium(&p).unwrap();
        let si = Coeffs::new(&p, speed, &Scaling::si(eq.rub_centre));
        let dev_scaling = Scaling::deviation(speed, eq.q, eq.rub_centre);
        let dev = Coeffs::new(&p, speed, &dev_scaling);
        for k in 0..5 {
            // A state ~10–20 µm and ~10 mm/s away from static, deterministic.
            let mut y_si = [0.0; NY];
            for i in 0..NQ {
                let s = ((i * 7 + k * 13) as f64 * 0.37).sin();
                y_si[i] = eq.q[i] + 1.5e-5 * s;
                y_si[NQ + i] = 1e-2 * ((i + k) as f64 * 1.1).cos();
            }
            let phase = Phase::from_angles(0.4 + k as f64, 1.3 * k as f64);
            let mut d_si = [0.0; NY];
            rhs(&si, &phase, &y_si, &mut d_si);
            let y_dev = dev_scaling.from_si(&y_si);
            let mut d_dev = [0.0; NY];
            rhs(&dev, &phase, &y_dev, &mut d_dev);
            let (l, w) = (dev_scaling.length, dev_scaling.rate);
            let acc_scale = d_si[NQ..].iter().fold(0.0f64, |m, x| m.max(x.abs()));
            for i in 0..NQ {
                assert!((d_dev[i] * l * w - d_si[i]).abs() <= 1e-12 * d_si[i].abs().max(1e-2));
                let a = d_dev[NQ + i] * l * w * w;
                assert!(
                    (a - d_si[NQ + i]).abs() <= 1e-12 * acc_scale,
                    "kt {kt} state {k} coordinate {i}: {a} vs {}",
                    d_si[NQ + i]
                );
            }
        }
    }
}

#[test]
fn the_rub_gap_is_disk_minus_stator_from_the_rub_centre() {
    // In SI about zero, the rub centre ρ0 = (3, −1) µm: gap = disk − stator − ρ0.
    let c = Coeffs::new(&rub_params(1), 0.0, &Scaling::si([3e-6, -1e-6]));
    let mut y = [0.0; NY];
    y[dof::XRP] = 5e-6;
    y[dof::YRP] = -7e-6;
    y[dof::XC] = 2e-6;
    y[dof::YC] = 4e-6;
    let (gx, gy) = rub_gap(&c, &y);
    assert!((gx - 0.0).abs() < 1e-18, "{gx}");
    assert!((gy - -10e-6).abs() < 1e-18, "{gy}");
}

/// Params with every support and casing spring and damper distinct, gravity and rub off.
fn casing_params() -> Params {
    Params {
        gravity: false,
        kr: 0.0,
        kf_rh: 1e7,
        kf_rv: 2e7,
        kf_lh: 3e7,
        kf_lv: 4e7,
        cf_rh: 100.0,
        cf_rv: 200.0,
        cf_lh: 300.0,
        cf_lv: 400.0,
        kc_h: 5e6,
        kc_v: 6e6,
        cc_h: 50.0,
        cc_v: 60.0,
        ..Params::default()
    }
}

#[test]
fn the_stator_force_is_its_springs_dampers_and_rub_by_hand() {
    let p = casing_params();
    let c = Coeffs::new(&p, 0.0, &Scaling::si([0.0, 0.0]));
    let mut y = [0.0; NY];
    // Right support (3, −2) µm, left support (1, 4) µm, stator (1, −1) µm; velocities
    // (mm/s) right support (2, 0), left (0, −3), stator (1, 5).
    let set = |y: &mut [f64; NY], i: usize, u: [f64; 2], w: [f64; 2]| {
        y[i] = u[0] * 1e-6;
        y[i + 1] = u[1] * 1e-6;
        y[NQ + i] = w[0] * 1e-3;
        y[NQ + i + 1] = w[1] * 1e-3;
    };
    set(&mut y, dof::XBR, [3.0, -2.0], [2.0, 0.0]);
    set(&mut y, dof::XBL, [1.0, 4.0], [0.0, -3.0]);
    set(&mut y, dof::XC, [1.0, -1.0], [1.0, 5.0]);
    for rate in [1.0, 2.5] {
        let (fx, fy) = stator_force(&c, &y, rate);
        // x: kf_rh (3 − 1) + cf_rh (2 − 1) k + kf_lh (1 − 1) + cf_lh (0 − 1) k − kc_h 1 − cc_h 1 k
        let ex = 1e7 * 2e-6 + 100.0 * 1e-3 * rate + 0.0
            - 300.0 * 1e-3 * rate
            - 5e6 * 1e-6
            - 50.0 * 1e-3 * rate;
        // y: kf_rv (−2 + 1) + cf_rv (0 − 5) k + kf_lv (4 + 1) + cf_lv (−3 − 5) k + kc_v + cc_v (−5) k
        let ey = -2e7 * 1e-6 - 200.0 * 5e-3 * rate + 4e7 * 5e-6 - 400.0 * 8e-3 * rate + 6e6 * 1e-6
            - 60.0 * 5e-3 * rate;
        assert!(rel(fx, ex) < 1e-12, "rate {rate}: {fx} vs {ex}");
        assert!(rel(fy, ey) < 1e-12, "rate {rate}: {fy} vs {ey}");
    }
}

#[test]
fn the_stator_force_is_the_stator_equation_of_the_full_forces() {
    // A second path: the stator rows of `forces` (linear_forces assembles them), with the rub
    // on and gravity in, at rate 1 and, with the velocities scaled by k, at rate k.
    let p = Params {
        gravity: true,
        ..rub_params(-1)
    };
    let eq = static_equilibrium(&p).unwrap();
    let c = Coeffs::new(&p, 900.0, &Scaling::si(eq.rub_centre));
    let mut y = [0.0; NY];
    for i in 0..NQ {
        y[i] = eq.q[i] + 2e-5 * ((i * 5) as f64 * 0.61).sin();
        y[NQ + i] = 3e-2 * ((i * 3) as f64 * 0.7).cos();
    }
    let ph = cage_at(0.8);
    for k in [1.0, 0.6] {
        let mut fast = y;
        for v in &mut fast[NQ..] {
            *v *= k;
        }
        let all = forces(&c, &ph, &fast);
        let (fx, fy) = stator_force(&c, &y, k);
        let scale = all[dof::XC].abs().max(all[dof::YC].abs());
        assert!(
            (fx - all[dof::XC]).abs() < 1e-12 * scale,
            "{fx} vs {}",
            all[dof::XC]
        );
        assert!(
            (fy - all[dof::YC]).abs() < 1e-12 * scale,
            "{fy} vs {}",
            all[dof::YC]
        );
    }
    // The rub is in it: the gap exceeds the clearance here.
    let (gx, gy) = rub_gap(&c, &y);
    assert!(gx.hypot(gy) > p.delta, "the case rubs");
}
