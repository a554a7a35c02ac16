//! Model files run through the f64 reference (`instance::model_file`): a linear two-node
//! rotor's imbalance response against its closed form.

use num_complex::Complex64;
use rotorsweep::instance::model_file::{reference, twin};
use rotorsweep::integrate::rkf45::{Rkf45Options, SolveStatus};
use rotorsweep::rotor::file::parse;
use std::f64::consts::TAU;

/// A disk (5 kg) on a shaft spring (2e6 N/m) to a bearing node (2 kg) on a support spring
/// (5e6 N/m) to the ground, each node damped to the ground (800 N s/m), 1e-4 kg m of
/// imbalance on the disk: linear, isotropic, no gravity.
const TWO_NODES: &str = r#"
name = "two nodes"
gravity = false
[[node]]
name = "disk"
mass = 5.0
[[node]]
name = "bearing"
mass = 2.0
[[element]]
kind = "spring"
name = "shaft"
between = ["disk", "bearing"]
k = 2.0e6
[[element]]
kind = "spring"
name = "support"
between = ["bearing", "ground"]
k = 5.0e6
[[element]]
kind = "damper"
name = "disk_damping"
between = ["disk", "ground"]
c = 800.0
[[element]]
kind = "damper"
name = "support_damping"
between = ["bearing", "ground"]
c = 800.0
[[element]]
kind = "imbalance"
name = "unbalance"
node = "disk"
me = 1.0e-4
"#;

/// The steady response z = x + i·y = Z·e^{iωt} of each node: (K − ω²M + iωC)·Z = F with
/// F = (m·e·ω², 0), by Cramer's rule on the 2 × 2 system.
fn closed_form(omega: f64) -> [Complex64; 2] {
    let (m1, m2, k1, k2, c1, c2, me) = (5.0, 2.0, 2.0e6, 5.0e6, 800.0, 800.0, 1.0e-4);
    let i = Complex64::i();
    let a11 = k1 - omega * omega * m1 + i * omega * c1;
    let a22 = (k1 + k2) - omega * omega * m2 + i * omega * c2;
    let a12 = Complex64::new(-k1, 0.0);
    let det = a11 * a22 - a12 * a12;
    let f = me * omega * omega;
    [a22 * f / det, -a12 * f / det]
}

#[test]
fn a_linear_two_node_rotors_imbalance_response_is_its_closed_form() {
    // Below, at, between and above the two criticals (undamped 525 and 1904 rad/s, ζ 0.16
    // and 0.10): amplitude and phase of x and y of both nodes over the last revolution,
    // after 300 revolutions from rest (the slowest decay, Re λ = −84.5/s, has taken e^-53 off
    // the start's transient at the fastest speed).
    let rotor = parse(TWO_NODES).unwrap();
    let per_rev = 64;
    for omega in [200.0, 525.0, 1000.0, 1904.0, 3000.0] {
        let run = reference(&rotor, omega, 300, per_rev, &Rkf45Options::default()).unwrap();
        assert_eq!(run.status, SolveStatus::Ok, "ω {omega}");
        let last = &run.q[run.q.len() - 1 - per_rev as usize..run.q.len() - 1];
        let want = closed_form(omega);
        for node in 0..2 {
            // The 1X Fourier coefficient of x + i·y over one revolution (t = 2πk/(ω·N) from
            // a whole number of revolutions, so e^{iωt} = e^{2πik/N}): exactly Z for a pure
            // e^{iωt}.
            let z: Complex64 = last
                .iter()
                .enumerate()
                .map(|(k, q)| {
                    let turn = Complex64::from_polar(1.0, -TAU * k as f64 / per_rev as f64);
                    Complex64::new(q[2 * node], q[2 * node + 1]) * turn
                })
                .sum::<Complex64>()
                / per_rev as f64;
            let gap = (z - want[node]).norm() / want[node].norm();
            assert!(
                gap < 1e-4,
                "ω {omega}, node {node}: {z} against {} ({gap:e})",
                want[node]
            );
            // And only 1X: x and y are the same circle a quarter turn apart.
            for (k, q) in last.iter().enumerate() {
                let at = want[node] * Complex64::from_polar(1.0, TAU * k as f64 / per_rev as f64);
                let miss = (Complex64::new(q[2 * node], q[2 * node + 1]) - at).norm();
                assert!(
                    miss < 1e-4 * want[node].norm(),
                    "ω {omega}, node {node}, sample {k}"
                );
            }
        }
    }
}

/// The response scale of a run: the largest peak-to-peak of any coordinate [m].
fn p2p(q: &[Vec<f64>]) -> f64 {
    (0..q[0].len())
        .map(|i| {
            let (lo, hi) = q
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), s| {
                    (lo.min(s[i]), hi.max(s[i]))
                });
            hi - lo
        })
        .fold(0.0, f64::max)
}

/// The largest difference between two runs' samples [m].
fn largest_gap(a: &[Vec<f64>], b: &[Vec<f64>]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .flat_map(|(x, y)| x.iter().zip(y).map(|(u, v)| (u - v).abs()))
        .fold(0.0, f64::max)
}

#[test]
fn the_twin_of_the_papers_model_file_is_the_hand_written_twin() {
    // The same RK4 on the same integer clock: the model file's deviation form and the
    // hand-written one differ only in the order of their sums, so the runs agree to verify's
    // rounding tolerance, in f64 and in f32, from rest at the statics through 40 revolutions
    // at 500 rad/s (a stable response), every revolution (measured: 6e-15 and 1.4e-6 of the
    // 17.7 µm p2p).
    use rotorsweep::integrate::Rk4;
    use rotorsweep::model::rhs::deviation_coeffs;
    use rotorsweep::model::{NQ, NY, Params, PhaseClock, static_equilibrium};
    use rotorsweep::verify::tolerances::TOLERANCES;
    let (speed, revs, n) = (500.0, 40, 512);
    let p = Params::preset("paper_printed").unwrap();
    let mut rotor =
        rotorsweep::rotor::file::load(std::path::Path::new("models/chen2010.toml")).unwrap();
    rotor.apply_preset("paper_printed").unwrap();
    let eq = static_equilibrium(&p).unwrap();
    let coeffs = deviation_coeffs(&p, &eq, speed);
    fn hand<T: rotorsweep::model::Real + Into<f64>>(
        rk4: &Rk4<T>,
        q_ref: &[f64; NQ],
        revs: u32,
        n: u32,
    ) -> Vec<Vec<f64>> {
        let mut y = [T::zero(); NY];
        let mut out = vec![q_ref.to_vec()];
        for rev in 0..revs {
            for step in 0..n {
                rk4.step(rev, step, &mut y);
            }
            out.push((0..NQ).map(|i| q_ref[i] + 1e-6 * y[i].into()).collect());
        }
        out
    }
    let clock = PhaseClock::new(&p, n);
    let hand64 = hand(&Rk4::new(coeffs, clock), &eq.q, revs, n);
    let hand32 = hand(&Rk4::new(coeffs.cast::<f32>(), clock), &eq.q, revs, n);
    let run64 = twin::<f64>(&rotor, speed, revs, n, 1).unwrap();
    let run32 = twin::<f32>(&rotor, speed, revs, n, 1).unwrap();
    assert_eq!(
        (run64.status, run32.status),
        (SolveStatus::Ok, SolveStatus::Ok)
    );
    let scale = p2p(&hand64);
    assert!(
        scale > 1e-6,
        "the start's transient moves it: p2p {scale:e} m"
    );
    let gap64 = largest_gap(&run64.q, &hand64) / scale;
    let gap32 = largest_gap(&run32.q, &hand32) / scale;
    assert!(gap64 <= TOLERANCES.rounding_f64, "f64: {gap64:e} of p2p");
    assert!(gap32 <= TOLERANCES.rounding_f32, "f32: {gap32:e} of p2p");
}

#[test]
fn the_twin_of_a_jeffcott_model_with_rub_is_the_reference_within_rk4s_truncation() {
    // The documented Jeffcott rotor (ωn = 316 rad/s) from rest: at 150 rad/s clear of the
    // stator, at 316 rad/s in contact (the linear response would be 158 µm against a
    // 100 µm clearance). Point by point over the whole run within verify's truncation
    // tolerance at the step h = 2π/(ωN) (measured: 2.4e-7 and 1.1e-4 of p2p against 2.7e-2
    // and 6.0e-3; that tolerance is scaled to the paper rotor's stiff modes).
    use rotorsweep::verify::tolerances::TOLERANCES;
    let rotor = parse(&crate::common::model_file_example()).unwrap();
    let (revs, n, per_rev) = (60, 256, 16);
    for (speed, contact) in [(150.0, false), (316.0, true)] {
        let rk4 = twin::<f64>(&rotor, speed, revs, n, per_rev).unwrap();
        let rkf = reference(&rotor, speed, revs, per_rev, &Rkf45Options::default()).unwrap();
        assert_eq!((rk4.status, rkf.status), (SolveStatus::Ok, SolveStatus::Ok));
        let largest_r = rkf.q.iter().map(|q| q[0].hypot(q[1])).fold(0.0, f64::max);
        assert_eq!(
            largest_r > 1e-4,
            contact,
            "ω {speed}: r max {largest_r:e} m"
        );
        let h = TAU / (speed * n as f64);
        let gap = largest_gap(&rk4.q, &rkf.q) / p2p(&rkf.q);
        assert!(
            gap <= TOLERANCES.truncation(h),
            "ω {speed}: {gap:e} of p2p against {:e}",
            TOLERANCES.truncation(h)
        );
        if !contact {
            // Linear and smooth: RK4's phase error (hωn)⁵/120 a step, over ωn·T radians of
            // the run at most, bounds it much tighter.
            let wn = 1e5f64.sqrt();
            let bound = (h * wn).powi(4) / 120.0 * wn * (TAU * revs as f64 / speed);
            assert!(gap <= bound, "ω {speed}: {gap:e} of p2p against {bound:e}");
        }
    }
}

#[test]
fn a_sweep_of_the_papers_model_file_observes_what_the_hand_written_sweep_observes() {
    // The sweep's observables (the observer of `instance::observer`, the RK4 loop of
    // `instance::twin`) of models/chen2010.toml against the hand-written model at one
    // point, in f64 and f32: the disk's extremes, Poincaré points and series, the rub
    // contact, the stator's acceleration, the Lyapunov twin's growth and the settle test,
    // to verify's rounding tolerances of the p2p (measured at 500 rad/s: f64 2e-15 of the
    // p2p, the casing 6e-13 of its largest, the growth 3e-10; f32 1.3e-6, 3.7e-4, 2e-2).
    // The stator's acceleration is a small sum of large spring forces: in f32 the bound is
    // the hand-written model's own f32 error against f64, twice.
    use rotorsweep::instance::InstanceSetup;
    use rotorsweep::instance::model_file::integrate_file_lanes;
    use rotorsweep::instance::twin::integrate_instance;
    use rotorsweep::model::{Params, static_equilibrium};
    use rotorsweep::rotor::Observed;
    use rotorsweep::verify::tolerances::TOLERANCES;
    use rotorsweep::vocab::Integration;
    let p = Params::preset("paper_printed").unwrap();
    let mut rotor =
        rotorsweep::rotor::file::load(std::path::Path::new("models/chen2010.toml")).unwrap();
    rotor.apply_preset("paper_printed").unwrap();
    let eq = static_equilibrium(&p).unwrap();
    let observed = Observed {
        node: Some("disk".into()),
        rub: Some("rub".into()),
        casing: Some("stator".into()),
    };
    let speed = 500.0;
    let integ = Integration {
        steps_per_rev: 512,
        transient_revs: 40,
        sampled_revs: 20,
        series_per_rev: 8,
        lyapunov: true,
        states: false,
        ramp_bins: 0,
        casing: true,
        settle: true,
    };
    let setup = InstanceSetup::new(&p, &eq, speed, integ.steps_per_rev);
    let hand64 = integrate_instance::<f64>(&setup, &integ, 1e-3);
    let flat = |v: &[[f64; 2]]| v.iter().flatten().copied().collect::<Vec<_>>();
    let gap = |a: &[f64], b: &[f64]| {
        a.iter()
            .zip(b)
            .map(|(u, v)| (u - v).abs())
            .fold(0.0, f64::max)
    };
    for (precision, d0, tol) in [
        ("f64", 1e-3, TOLERANCES.rounding_f64),
        ("f32", 1e-2, TOLERANCES.rounding_f32),
    ] {
        let (hand, file) = if precision == "f64" {
            (
                integrate_instance::<f64>(&setup, &integ, d0),
                integrate_file_lanes::<f64>(&[(&rotor, speed)], &observed, &integ, d0),
            )
        } else {
            (
                integrate_instance::<f32>(&setup, &integ, d0),
                integrate_file_lanes::<f32>(&[(&rotor, speed)], &observed, &integ, d0),
            )
        };
        let file = file.unwrap().remove(0);
        assert_eq!(file.status, hand.status, "{precision}");
        assert_eq!(file.settled_rev, hand.settled_rev, "{precision}");
        assert_eq!(file.series.len(), hand.series.len(), "{precision}");
        assert_eq!(file.poincare.len(), hand.poincare.len(), "{precision}");
        let (px, py) = hand.p2p();
        let scale = px.max(py);
        assert!(scale > 1.0, "{precision}: p2p {scale} µm");
        let e = |r: &rotorsweep::instance::InstanceResult| {
            let e = r.extremes;
            vec![e.x_min, e.x_max, e.y_min, e.y_max, e.r_max]
        };
        let flat4 = |v: &[[f64; 4]]| v.iter().flatten().copied().collect::<Vec<_>>();
        let extremes = gap(&e(&file), &e(&hand)) / scale;
        let series = gap(&flat(&file.series), &flat(&hand.series)) / scale;
        // The section's rates w [µm/rad] are of the p2p's size over a radian.
        let section = gap(&flat4(&file.poincare), &flat4(&hand.poincare)) / scale;
        let casing_scale = hand
            .casing
            .iter()
            .flatten()
            .fold(0.0f64, |m, v| m.max(v.abs()));
        let casing = gap(&flat(&file.casing), &flat(&hand.casing)) / casing_scale;
        let growth = gap(&file.lyap_growth, &hand.lyap_growth);
        eprintln!(
            "{precision}: extremes {extremes:e}, series {series:e}, section {section:e}, \
             casing {casing:e} (of {casing_scale:e}), growth {growth:e}, λ {} vs {}",
            file.lyapunov_per_rev(),
            hand.lyapunov_per_rev()
        );
        for (what, v) in [
            ("extremes", extremes),
            ("series", series),
            ("section", section),
        ] {
            assert!(v <= tol, "{precision} {what}: {v:e} > {tol:e}");
        }
        let own = gap(&flat(&hand.casing), &flat(&hand64.casing)) / casing_scale;
        assert!(
            casing <= tol.max(2.0 * own),
            "{precision} casing: {casing:e}, the hand-written model's own {own:e}"
        );
        // A state error of tol·p2p moves the twin's distance d0 by as much.
        let bound = tol * scale / d0;
        assert!(
            growth <= bound,
            "{precision} growth: {growth:e} > {bound:e}"
        );
        // A distance error of tol·p2p [µm] moves the rub force by kr [N/µm] times as much.
        assert_eq!(file.contact.steps, hand.contact.steps, "{precision}");
        let force = (file.contact.force_max - hand.contact.force_max).abs();
        let bound = p.kr * 1e-6 * tol * scale;
        assert!(
            force <= bound,
            "{precision} rub force: {force:e} N > {bound:e}"
        );
    }
}

#[test]
fn a_model_files_sweep_observables_are_in_micrometres_whatever_its_scale() {
    // The Jeffcott model runs in L = 10 µm (its 100 µm clearance): the sweep's disk
    // extremes, once in µm, are the extremes of the twin's recorded q [m] over the same
    // sampled revolutions (every step recorded), × 1e6.
    use rotorsweep::instance::model_file::integrate_file_lanes;
    use rotorsweep::rotor::Observed;
    use rotorsweep::vocab::Integration;
    let rotor = parse(&crate::common::model_file_example()).unwrap();
    let (speed, transient, sampled, n) = (316.0, 30, 10, 128);
    let integ = Integration {
        steps_per_rev: n,
        transient_revs: transient,
        sampled_revs: sampled,
        series_per_rev: 0,
        lyapunov: false,
        states: false,
        ramp_bins: 0,
        casing: false,
        settle: false,
    };
    let r = integrate_file_lanes::<f64>(&[(&rotor, speed)], &Observed::default(), &integ, 0.0)
        .unwrap()
        .remove(0);
    let q = twin::<f64>(&rotor, speed, transient + sampled, n, n)
        .unwrap()
        .q;
    let window = &q[(transient * n) as usize + 1..];
    let fold =
        |i: usize, f: fn(f64, f64) -> f64, v0: f64| window.iter().map(|q| q[i] * 1e6).fold(v0, f);
    let expected = [
        fold(0, f64::min, f64::INFINITY),
        fold(0, f64::max, f64::NEG_INFINITY),
        fold(1, f64::min, f64::INFINITY),
        fold(1, f64::max, f64::NEG_INFINITY),
    ];
    let e = r.extremes;
    let got = [e.x_min, e.x_max, e.y_min, e.y_max];
    for (g, x) in got.iter().zip(expected) {
        assert!(
            (g - x).abs() <= 1e-9 * x.abs(),
            "{got:?} µm against {expected:?}"
        );
    }
    assert!(e.x_max - e.x_min > 100.0, "in contact: {got:?} µm");
    // In contact with the 100 µm clearance.
    assert!(e.r_max > 100.0 && r.contact.steps > 0, "{e:?}");
}
