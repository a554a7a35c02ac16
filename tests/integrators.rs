//! Integrator accuracy: measured convergence orders, RKF45 against fine RK4, f32 against f64.

use crate::common::{log_log_slope, params_kt};
use rotorsweep::analysis::peak_to_peak;
use rotorsweep::instance::twin::{integrate_instance, integrate_lanes};
use rotorsweep::instance::{InstanceResult, InstanceSetup};
use rotorsweep::integrate::RK4;
use rotorsweep::integrate::rkf45::{Rkf45Options, SolveStatus};
use rotorsweep::integrate::tableau::low_storage_step;
use rotorsweep::model::{Params, static_equilibrium};
use rotorsweep::simulate::{Method, Run, RunConfig, simulate};
use rotorsweep::vocab::Integration;
use rotorsweep::vocab::Precision;
use std::f64::consts::TAU;

/// A forced, damped linear oscillator integrated with the RK4 tableau to time 10.
fn linear_oscillator(h: f64) -> [f64; 2] {
    let (omega, zeta) = (3.0, 0.05);
    let f = |t: f64, y: &[f64; 2]| {
        [
            y[1],
            -omega * omega * y[0] - 2.0 * zeta * omega * y[1] + t.cos(),
        ]
    };
    let steps = (10.0 / h).round() as usize;
    let mut y = [1.0, 0.0];
    for n in 0..steps {
        let t = n as f64 * h;
        low_storage_step(&RK4, h, &mut y, |i, yi| f(t + RK4.c[i] * h, yi));
    }
    y
}

#[test]
fn rk4_is_fourth_order_on_a_smooth_linear_system() {
    let reference = linear_oscillator(1e-4);
    let hs = [0.08, 0.04, 0.02, 0.01];
    let errors: Vec<f64> = hs
        .iter()
        .map(|&h| {
            let y = linear_oscillator(h);
            (y[0] - reference[0]).abs().max((y[1] - reference[1]).abs())
        })
        .collect();
    let order = log_log_slope(&hs, &errors);
    assert!(
        (3.8..=4.2).contains(&order),
        "order {order}, errors {errors:?}"
    );
}

fn rk4_run(p: &Params, speed: f64, t_end: f64, n: u32, precision: Precision) -> Run {
    let config = RunConfig {
        speed,
        t_end,
        steady_from: 0.0,
        method: Method::Rk4 {
            steps_per_rev: n,
            precision,
        },
        samples_per_rev: 64,
    };
    let run = simulate(p, &config).unwrap();
    assert_eq!(run.status, SolveStatus::Ok);
    run
}

/// Largest |a − b| over the common samples, relative to the p2p of `b`.
fn waveform_error(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    let max = a
        .iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    max / peak_to_peak(b)
}

/// RK4 waveform errors of disk x over 0.25 s from static equilibrium, N = 64 … 512 steps
/// per revolution, against N = 8192; returns (h, error) pairs.
fn rk4_errors(kt: f64, kr: f64, speed: f64) -> (Vec<f64>, Vec<f64>) {
    let mut p = params_kt(kt);
    p.kr = kr;
    let t_end = 0.25;
    let reference = rk4_run(&p, speed, t_end, 8192, Precision::F64);
    let mut hs = Vec::new();
    let mut errors = Vec::new();
    for n in [64u32, 128, 256, 512] {
        let run = rk4_run(&p, speed, t_end, n, Precision::F64);
        hs.push(TAU / (speed * n as f64));
        errors.push(waveform_error(&run.series.x_um, &reference.series.x_um));
    }
    (hs, errors)
}

#[test]
fn rk4_is_about_second_order_on_the_contact_model() {
    // docs/model.md §8.2: the force law is non-smooth, so RK4 loses its fourth order. With
    // intermittent rub (kt 2.5e6, kr 2.5e7, ω 1000: the transient touches the stator) the
    // rub force has a kink at r = δ: order ≈ 2.
    let (hs, errors) = rk4_errors(2.5e6, 2.5e7, 1000.0);
    let order = log_log_slope(&hs, &errors);
    assert!(
        (1.5..=2.5).contains(&order),
        "rub: order {order}, errors {errors:?}"
    );
    // Ball contacts alone (no rub): δ^{3/2} has an unbounded second derivative at contact
    // onset; the order falls between 2 and 4.
    let (hs, errors) = rk4_errors(2.5e6, 0.0, 1000.0);
    let order = log_log_slope(&hs, &errors);
    assert!(
        (2.0..=3.5).contains(&order),
        "no rub: order {order}, errors {errors:?}"
    );
    // Inside the §8.2 table's errors (7.2e-4 at N = 64, 4.5e-5 at N = 256, from another
    // implementation), and within twice what this one measures (4.6e-5 and 6.7e-7, README
    // "What is verified"): a regression of the step's accuracy by 2× fails here.
    assert!(errors[0] < 7.2e-4 && errors[2] < 4.5e-5, "{errors:?}");
    assert!(errors[0] < 1.0e-4 && errors[2] < 1.4e-6, "{errors:?}");
}

#[test]
fn rkf45_agrees_with_fine_step_rk4() {
    for (kt, kr, speed) in [(2.5e6, 2.5e7, 1000.0), (2.5e7, 1.25e8, 1500.0)] {
        let mut p = params_kt(kt);
        p.kr = kr;
        let t_end = 0.25;
        let fine = rk4_run(&p, speed, t_end, 8192, Precision::F64);
        let config = RunConfig {
            speed,
            t_end,
            steady_from: 0.0,
            method: Method::Rkf45(Rkf45Options {
                rtol: 1e-11,
                atol: 1e-11,
                ..Rkf45Options::default()
            }),
            samples_per_rev: 64,
        };
        let adaptive = simulate(&p, &config).unwrap();
        assert_eq!(adaptive.status, SolveStatus::Ok);
        // RK4 covers whole revolutions only; compare the common samples.
        let m = fine.series.x_um.len().min(adaptive.series.x_um.len());
        assert!(m > 2000);
        let err = waveform_error(&adaptive.series.x_um[..m], &fine.series.x_um[..m]);
        assert!(
            err < 1e-5,
            "kt {kt}: RKF45 vs RK4 N=8192 waveform error {err}"
        );
        for (a, b) in adaptive.series.t_s[..m].iter().zip(&fine.series.t_s[..m]) {
            assert!((a - b).abs() < 1e-12, "sample times {a} vs {b}");
        }
    }
}

#[test]
fn rkf45_lands_on_its_output_times_without_stalling() {
    // Fig. 6e at 1000 rad/s, rtol 1e-10: a step that stopped 5e-12 short of an output time
    // used to leave a sliver below rounding level, and the solve ended in a step failure.
    let p = Params::preset("fig6e").unwrap();
    let config = RunConfig {
        speed: 1000.0,
        t_end: 1.6,
        steady_from: 0.4,
        method: Method::Rkf45(Rkf45Options {
            rtol: 1e-10,
            atol: 1e-10,
            ..Rkf45Options::default()
        }),
        samples_per_rev: 256,
    };
    let run = simulate(&p, &config).unwrap();
    assert_eq!(run.status, SolveStatus::Ok);
    assert_eq!(
        run.series.t_s.len(),
        1 + (1.6 * 1000.0 / TAU * 256.0) as usize
    );
}

#[test]
fn float32_with_integer_phases_tracks_float64_over_150_revolutions() {
    // docs/model.md §8.3: with the phase from integer counters, f32 stays within ~1e-6 of p2p.
    let mut rub = params_kt(2.5e7);
    rub.kr = 1.25e8;
    let mut no_rub = params_kt(2.5e6);
    no_rub.kr = 0.0;
    for (p, speed, expect_rub) in [(no_rub, 1000.0, false), (rub, 1500.0, true)] {
        let t_end = 150.0 * TAU / speed;
        let a = rk4_run(&p, speed, t_end, 256, Precision::F32);
        let b = rk4_run(&p, speed, t_end, 256, Precision::F64);
        let err = waveform_error(&a.series.x_um, &b.series.x_um);
        assert!(err < 1e-5, "speed {speed}: f32 vs f64 {err}");
        let touches = b.series.rub_force_n.iter().any(|&f| f > 0.0);
        assert_eq!(
            touches, expect_rub,
            "the rub case rubs, the other has no rub"
        );
    }
}

/// Instances with and without rub, plus one that diverges (f = 0.3, docs/model.md §3).
fn mixed_setups() -> Vec<InstanceSetup> {
    let mut out = Vec::new();
    for (kt, kr, f) in [
        (2.5e6, 0.0, 0.1),
        (2.5e7, 1.25e8, 0.1),
        (2.5e7, 1.25e8, 0.3),
    ] {
        let mut p = Params::default();
        p.set_f64("kt", kt).unwrap();
        p.kr = kr;
        p.f = f;
        let eq = static_equilibrium(&p).unwrap();
        for speed in [600.0, 1500.0, 2200.0] {
            out.push(InstanceSetup::new(&p, &eq, speed, 256));
        }
    }
    out
}

#[test]
fn simd_lanes_compute_bit_for_bit_what_one_instance_computes_alone() {
    let integ = Integration {
        steps_per_rev: 256,
        transient_revs: 20,
        sampled_revs: 20,
        series_per_rev: 16,
        lyapunov: true,
        states: false,
        ramp_bins: 0,
        casing: false,
        settle: false,
    };
    let setups = mixed_setups();
    // Debug text: exact for every f64 (NaN included), so equal text is equal bits.
    let text = |r: &InstanceResult| format!("{r:?}");
    let alone32: Vec<String> = setups
        .iter()
        .map(|s| text(&integrate_instance::<f32>(s, &integ, 1e-2)))
        .collect();
    let alone64: Vec<String> = setups
        .iter()
        .map(|s| text(&integrate_instance::<f64>(s, &integ, 1e-3)))
        .collect();
    assert!(
        alone32.iter().any(|t| !t.contains("status: Ok")),
        "one instance fails, so a pack mixes running and stopped lanes"
    );
    // Full and partial packs, starting at different offsets.
    for start in [0, 3] {
        let refs: Vec<&InstanceSetup> = setups[start..].iter().collect();
        for (p, pack) in refs.chunks(8).enumerate() {
            let got = integrate_lanes::<wide::f32x8>(pack, &integ, 1e-2);
            assert_eq!(got.len(), pack.len());
            for (k, r) in got.iter().enumerate() {
                assert_eq!(text(r), alone32[start + 8 * p + k], "f32x8 lane {k}");
            }
        }
        for (p, pack) in refs.chunks(4).enumerate() {
            let got = integrate_lanes::<wide::f64x4>(pack, &integ, 1e-3);
            assert_eq!(got.len(), pack.len());
            for (k, r) in got.iter().enumerate() {
                assert_eq!(text(r), alone64[start + 4 * p + k], "f64x4 lane {k}");
            }
        }
    }
}
