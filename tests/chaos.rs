//! Lyapunov exponents with known answers, the classifier, and this model's documented
//! periodic and chaotic instances (on the CPU twin and on the GPU).

use rotorsweep::analysis::classify::{Class, classify, poincare_clusters};
use rotorsweep::analysis::lyapunov::d0_um as lyapunov_d0_um;
use rotorsweep::analysis::lyapunov::{exponent, renormalise};
use rotorsweep::instance::twin::integrate_instance;
use rotorsweep::instance::{InstanceResult, InstanceSetup};
use rotorsweep::integrate::RK4;
use rotorsweep::integrate::tableau::low_storage_step;
use rotorsweep::model::rhs::Balls;
use rotorsweep::model::{Params, static_equilibrium};
use rotorsweep::sweep::{Backend, Batch};
use rotorsweep::vocab::Precision;
use rotorsweep::vocab::{Integration, Status};

#[test]
fn benettin_gives_minus_zeta_omega_for_a_damped_oscillator() {
    // x'' + 2ζω x' + ω² x = 0: both exponents are −ζω per unit time; renormalising once
    // per unit time gives −ζω per interval. In (x, ẋ/ω) the flow is a damped rotation, as
    // the model's distance scales velocities by 1/(Lω).
    let (omega, zeta, h) = (std::f64::consts::TAU, 0.05, 0.005);
    let f = |y: &[f64; 2]| [omega * y[1], -omega * y[0] - 2.0 * zeta * omega * y[1]];
    let mut y = [1.0, 0.0];
    let mut z = [1.0 + 1e-6, 0.0];
    let mut growth = Vec::new();
    for interval in 0..60 {
        for _ in 0..(1.0 / h) as usize {
            low_storage_step(&RK4, h, &mut y, |_, s| f(s));
            low_storage_step(&RK4, h, &mut z, |_, s| f(s));
        }
        let g = renormalise(&y, &mut z, 1e-6);
        if interval >= 10 {
            growth.push(g);
        }
    }
    let lambda = exponent(&growth);
    let expected = -zeta * omega;
    assert!(
        (lambda - expected).abs() < 0.02 * expected.abs(),
        "λ {lambda} vs {expected}"
    );
}

#[test]
fn benettin_finds_the_growth_rate_of_an_unstable_direction() {
    // y' = diag(a, −b) y: the largest exponent is a.
    let (a, b, h) = (0.3, 2.0, 0.01);
    let f = |y: &[f64; 2]| [a * y[0], -b * y[1]];
    let mut y = [1.0, 1.0];
    let mut z = [1.0 + 1e-9, 1.0 + 1e-7];
    let mut growth = Vec::new();
    for _ in 0..40 {
        for _ in 0..100 {
            low_storage_step(&RK4, h, &mut y, |_, s| f(s));
            low_storage_step(&RK4, h, &mut z, |_, s| f(s));
        }
        growth.push(renormalise(&y, &mut z, 1e-7));
    }
    // The twin starts mostly along the stable direction; the unstable one takes over.
    let lambda = exponent(&growth[20..]);
    assert!((lambda - a).abs() < 1e-3, "λ {lambda}");
}

fn ring(n: usize, radius: f64) -> Vec<[f64; 2]> {
    // Points of an irrational rotation on a circle: a torus section.
    (0..n)
        .map(|k| {
            let t = std::f64::consts::TAU * k as f64 * 0.0846;
            [radius * t.cos(), radius * t.sin()]
        })
        .collect()
}

#[test]
fn the_classifier_reads_constructed_sections() {
    let p1 = vec![[3.0, -1.0]; 150];
    assert_eq!(
        classify(false, &p1, 20.0, Some(-0.5)),
        (1, Class::Periodic(1))
    );
    let p3: Vec<[f64; 2]> = (0..150)
        .map(|k| [[0.0, 1.0], [5.0, 2.0], [-4.0, 3.0]][k % 3])
        .collect();
    assert_eq!(
        classify(false, &p3, 20.0, Some(-0.3)),
        (3, Class::Periodic(3))
    );
    // Three clusters visited out of turn are not P3.
    let shuffled: Vec<[f64; 2]> = (0..150)
        .map(|k| [[0.0, 1.0], [5.0, 2.0], [-4.0, 3.0]][(k * k) % 3])
        .collect();
    assert_ne!(
        classify(false, &shuffled, 20.0, Some(-0.3)).1,
        Class::Periodic(3)
    );
    // The ball-passage torus: many clusters, a stable response (λ < 0): quasi-periodic.
    let torus = ring(150, 5.0);
    let (clusters, class) = classify(false, &torus, 10.0, Some(-1.5));
    assert!(clusters > 32, "{clusters} clusters");
    assert_eq!(class, Class::QuasiPeriodic);
    // The same section with λ > 0.02: chaotic; without λ it cannot be told apart.
    assert_eq!(classify(false, &torus, 10.0, Some(0.08)).1, Class::Chaotic);
    assert_eq!(classify(false, &torus, 10.0, None).1, Class::NonPeriodic);
    // Marginal λ (|λ| ≤ 0.02) with no period: quasi-periodic.
    assert_eq!(
        classify(false, &torus, 10.0, Some(0.01)).1,
        Class::QuasiPeriodic
    );
    assert_eq!(classify(true, &p1, 20.0, Some(-0.5)).1, Class::Diverged);
    // docs/model.md §6.2: a period needs λ < −0.02 when λ is known. The same P1 and P3 sections
    // in the marginal band are not periodic; just below it they are.
    for marginal in [-0.02, -0.015, 0.0, 0.02] {
        assert_eq!(
            classify(false, &p1, 20.0, Some(marginal)),
            (1, Class::QuasiPeriodic),
            "λ = {marginal}"
        );
        assert_eq!(
            classify(false, &p3, 20.0, Some(marginal)).1,
            Class::QuasiPeriodic
        );
    }
    assert_eq!(
        classify(false, &p3, 20.0, Some(-0.021)).1,
        Class::Periodic(3)
    );
    // Without λ the cluster test alone decides.
    assert_eq!(classify(false, &p3, 20.0, None).1, Class::Periodic(3));
    // A closed curve of ~20 clusters (like the 200 rad/s VC torus of docs/model.md §6.2, 18
    // clusters) is quasi-periodic, not P20: its points are not visited in turn.
    let coarse = ring(150, 1.0);
    let (n, class) = classify(false, &coarse, 20.0, Some(-1.5));
    assert!(n > 1 && n < 32, "{n} clusters");
    assert_eq!(class, Class::QuasiPeriodic);
    assert_eq!(
        poincare_clusters(&torus, 1e-9, 64),
        64,
        "counting stops at the cap"
    );
    for c in [
        Class::Periodic(7),
        Class::QuasiPeriodic,
        Class::Chaotic,
        Class::Diverged,
    ] {
        assert_eq!(Class::parse(&c.name()), Some(c));
    }
}

/// The documented instances: kt 2.5e7, kr 1.25e8, f 0.1 (Fig. 7's structure).
/// Periodic: 1500 rad/s, s = +1 (a P1 rub orbit, λ ≈ −0.06/rev).
/// Chaotic: 1400 rad/s, s = −1 (friction as printed in eq. 3, λ ≈ +0.08/rev).
fn documented(sign: i32, speed: f64) -> InstanceSetup {
    let mut p = Params::preset("fig6e").unwrap();
    p.friction_sign = sign;
    let eq = static_equilibrium(&p).unwrap();
    InstanceSetup::new(&p, &eq, speed, 256)
}

const LYAPUNOV: Integration = Integration {
    steps_per_rev: 256,
    transient_revs: 100,
    sampled_revs: 150,
    series_per_rev: 0,
    lyapunov: true,
    states: false,
    ramp_bins: 0,
    casing: false,
    settle: false,
};

fn class_of(r: &InstanceResult) -> Class {
    let pts: Vec<[f64; 2]> = r.poincare.iter().map(|q| [q[0], q[1]]).collect();
    classify(
        r.status != Status::Ok,
        &pts,
        r.p2p().0,
        Some(r.lyapunov_per_rev()),
    )
    .1
}

#[test]
fn documented_periodic_and_chaotic_instances_on_the_cpu() {
    let periodic = integrate_instance::<f64>(
        &documented(1, 1500.0),
        &LYAPUNOV,
        lyapunov_d0_um(Precision::F64),
    );
    let l = periodic.lyapunov_per_rev();
    assert!(l < -0.03, "periodic instance λ {l}");
    assert_eq!(class_of(&periodic), Class::Periodic(1));
    let chaotic = integrate_instance::<f64>(
        &documented(-1, 1400.0),
        &LYAPUNOV,
        lyapunov_d0_um(Precision::F64),
    );
    let l = chaotic.lyapunov_per_rev();
    assert!(l > 0.04, "chaotic instance λ {l}");
    assert_eq!(class_of(&chaotic), Class::Chaotic);
    // f32 gives the same verdicts.
    let p32 = integrate_instance::<f32>(
        &documented(1, 1500.0),
        &LYAPUNOV,
        lyapunov_d0_um(Precision::F32),
    );
    assert!((p32.lyapunov_per_rev() - periodic.lyapunov_per_rev()).abs() < 0.005);
    let c32 = integrate_instance::<f32>(
        &documented(-1, 1400.0),
        &LYAPUNOV,
        lyapunov_d0_um(Precision::F32),
    );
    assert!(c32.lyapunov_per_rev() > 0.04);
}

#[test]
fn the_kernel_computes_the_same_exponents() {
    let instances = vec![documented(1, 1500.0), documented(-1, 1400.0)];
    let batch = Batch {
        instances: instances.clone(),
        integration: LYAPUNOV,
        balls: Balls::new(8),
    };
    for mut gpu in crate::common::gpu_backends(Precision::F32) {
        let got = gpu.run_batch(&batch, &mut |_| {}).unwrap();
        for (r, setup) in got.iter().zip(&instances) {
            let twin = integrate_instance::<f32>(setup, &LYAPUNOV, lyapunov_d0_um(Precision::F32));
            assert_eq!(r.lyap_growth.len(), 150);
            assert_eq!(class_of(r), class_of(&twin), "{}", gpu.name());
        }
        let (lp, lc) = (got[0].lyapunov_per_rev(), got[1].lyapunov_per_rev());
        let twin =
            integrate_instance::<f32>(&instances[0], &LYAPUNOV, lyapunov_d0_um(Precision::F32));
        // In f32 the twin distance (0.01 µm beside ~30 µm) is resolved to ~1e-4, so the
        // exponents of two f32 runs differ by rounding at the 1e-3 level.
        let lt = twin.lyapunov_per_rev();
        assert!(
            (lp - lt).abs() < 3e-3,
            "{}: periodic λ {lp} vs twin {lt}",
            gpu.name()
        );
        assert!(lc > 0.04, "{}: chaotic λ {lc}", gpu.name());
    }
}
