//! The model verification targets of docs/model.md §6.1 (paper Figs. 3/4, 300 rpm).

use crate::common::{params_kt, rel};
use rotorsweep::integrate::rkf45::{Rkf45Options, SolveStatus};
use rotorsweep::model::Params;
use rotorsweep::simulate::{Method, Run, RunConfig, SteadySummary, simulate};
use std::f64::consts::TAU;

const SPEED_300_RPM: f64 = 300.0 * TAU / 60.0;

fn run_300rpm(p: &Params) -> (Run, SteadySummary) {
    let config = RunConfig {
        speed: SPEED_300_RPM,
        t_end: 4.0,
        steady_from: 1.0,
        method: Method::Rkf45(Rkf45Options::default()),
        samples_per_rev: 128,
    };
    let run = simulate(p, &config).unwrap();
    assert_eq!(run.status, SolveStatus::Ok);
    let summary = run.steady_summary();
    (run, summary)
}

#[test]
fn ball_passage_vibration_at_300_rpm() {
    let mut p = params_kt(2.5e6);
    p.kr = 2.5e7;
    let (_, s) = run_300rpm(&p);
    let vc = p.ball_pass_order() * SPEED_300_RPM / TAU; // 15.423 Hz
    assert!((vc - 15.423).abs() < 1e-3);
    let bin = s.spectrum_resolution_hz;
    assert!(
        bin > 0.3 && bin < 0.34,
        "3 s window: 1/3 Hz bins, got {bin}"
    );
    // The strongest x line is the ball passage, within one bin.
    let top = &s.peaks_x[0];
    assert!(
        (top.freq_hz - vc).abs() <= bin,
        "strongest x line at {} Hz",
        top.freq_hz
    );
    // 2·VC and 3·VC are present among the lines.
    for harmonic in [2.0, 3.0] {
        assert!(
            s.peaks_x.iter().any(
                |pk| (pk.freq_hz - harmonic * vc).abs() <= bin && pk.amp_um > 0.05 * top.amp_um
            ),
            "{harmonic}·VC missing from {:?}",
            s.peaks_x
        );
    }
    // p2p x 1.75 µm and y 0.36 µm within 3 %; no rub.
    assert!(rel(s.p2p_x_um, 1.75) < 0.03, "p2p x {}", s.p2p_x_um);
    assert!(rel(s.p2p_y_um, 0.36) < 0.03, "p2p y {}", s.p2p_y_um);
    assert_eq!(s.rub_contact_fraction, 0.0);
    assert_eq!(s.max_rub_force_n, 0.0);
}

#[test]
fn without_gravity_300_rpm_is_pure_1x() {
    // docs/model.md §6.1: gravity off: the rotor rolls round inside the clearance, pure 1X of
    // 2.30 µm amplitude (4.6 µm p2p), no VC at all.
    let p = Params {
        gravity: false,
        ..params_kt(2.5e6)
    };
    let (_, s) = run_300rpm(&p);
    let top = &s.peaks_x[0];
    assert!(
        (top.order - 1.0).abs() < 0.07,
        "strongest line at {}X",
        top.order
    );
    assert!(rel(s.p2p_x_um, 4.6) < 0.03, "p2p x {}", s.p2p_x_um);
    let vc = p.ball_pass_order();
    for pk in &s.peaks_x {
        if (pk.order - vc).abs() < 0.1 {
            assert!(
                pk.amp_um < 0.01 * top.amp_um,
                "a VC line without gravity: {pk:?}"
            );
        }
    }
}
