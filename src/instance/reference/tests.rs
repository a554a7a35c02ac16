use super::*;
use crate::model::rhs::rhs;
use crate::model::{Phase, static_equilibrium};
use crate::plan::Plan;

/// One sampled step as an observer saw it: its revolution, step, angle, rate and casing
/// acceleration, and its state.
type Seen = (u32, u32, f64, f64, (f64, f64), [f64; NY]);

/// What a recording observer saw: each sampled step, and each revolution's end.
#[derive(Default)]
struct Record {
    steps: Vec<Seen>,
    ends: Vec<(u32, RevolutionEnd)>,
}

impl Observe<f64> for Record {
    fn step(&mut self, v: &StepView<f64>, _running: &[bool]) {
        let y: [f64; NY] = v.y.try_into().unwrap();
        self.steps
            .push((v.rev, v.step, v.angle, v.rate, (v.casing)(), y));
    }
    fn end_revolution(&mut self, _lane: usize, rev: u32, _y: &[f64], end: RevolutionEnd) {
        self.ends.push((rev, end));
    }
}

fn paper(kr: f64, f: f64) -> (Params, InstanceSetup) {
    let p = Params {
        kr,
        f,
        ..Params::default()
    };
    let eq = static_equilibrium(&p).unwrap();
    let setup = InstanceSetup::new(&p, &eq, 1000.0, 8);
    (p, setup)
}

/// `setup` run through `revs` revolutions observed past `transient`, 8 points a revolution.
fn observe(
    setup: &InstanceSetup,
    p: &Params,
    transient: u32,
    revs: usize,
    options: &Rkf45Options,
) -> (Record, Solved) {
    let mut record = Record::default();
    let sampling = Sampling {
        per_rev: 8,
        count: 8 * revs,
    };
    let solved = run(setup, p, transient, sampling, options, &mut record);
    (record, solved)
}

#[test]
fn each_revolution_ends_once_the_last_as_the_last_and_the_casing_is_the_stators_rate_of_change() {
    let (p, setup) = paper(2.5e7, 0.1);
    let (record, solved) = observe(&setup, &p, 1, 3, &Rkf45Options::default());
    assert_eq!(solved.status, SolveStatus::Ok);
    use RevolutionEnd::{Continues, Last};
    assert_eq!(record.ends, [(0, Continues), (1, Continues), (2, Last)]);
    // Past the one transient revolution: 16 steps, each at k/8 of a turn, at constant speed.
    assert_eq!(record.steps.len(), 16);
    let ph = |tau: f64| crate::model::phase::phase_at_tau(&p, tau);
    for (k, (rev, step, angle, rate, casing, y)) in record.steps.iter().enumerate() {
        assert_eq!((*rev, *step), (1 + k as u32 / 8, k as u32 % 8));
        assert!((angle - TAU * (9 + k) as f64 / 8.0).abs() < 1e-12);
        assert_eq!(*rate, 1.0);
        // The stator's acceleration is the last coordinate's rate of change in the whole
        // right-hand side (its forces do not depend on the cage angle).
        let mut dy = [0.0; NY];
        let at: Phase<f64> = ph(*angle);
        rhs(&setup.coeffs, &at, y, &mut dy);
        let (ax, ay) = (dy[NY - 2], dy[NY - 1]);
        let scale = ax.abs().max(ay.abs());
        assert!(
            (casing.0 - ax).abs() <= 1e-9 * scale && (casing.1 - ay).abs() <= 1e-9 * scale,
            "{casing:?} against ({ax}, {ay})"
        );
    }
}

#[test]
fn a_ramps_reference_is_driven_from_the_ramps_start_after_the_transient() {
    let spec = r#"
preset = "paper_printed"
[ramp]
from = 1000.0
to = 1100.0
bin_width = 50.0
[axes]
ramp_rate = [2000.0]
[integration]
steps_per_rev = 32
transient_revs = 2
"#;
    let plan = Plan::new(toml::from_str(spec).unwrap()).unwrap();
    let setup = InstanceSetup::of_plan(&plan, 0).unwrap();
    let (p, _) = plan.instance(0);
    // The ramp turns the shaft (1000 + 1100)/2 · (100/2000) = 52.5 rad, 8.36 revolutions:
    // nine, the last a part, after the two of the transient.
    let revs = setup.total_revs(&plan.integration) as usize;
    assert_eq!(revs, 11);
    let (record, solved) = observe(&setup, &p, 2, revs, &Rkf45Options::default());
    assert_eq!(solved.status, SolveStatus::Ok);
    // ω² = ω0² + 2αφ in the scaled time φ since the ramp began (docs/model.md §10): the rate
    // k = ω/ωr at each sample, from the packed coefficients (ω0², 2α, 1/ωr).
    let c = &setup.coeffs.ramp;
    for (_, _, angle, rate, _, _) in &record.steps {
        let phi = angle - TAU * 2.0;
        let expected = (c[0] + c[1] * phi).sqrt() * c[2];
        assert!((rate - expected).abs() < 1e-12, "{rate} against {expected}");
    }
    let (first, last) = (record.steps[0].3, record.steps.last().unwrap().3);
    assert!(first < last, "a run-up: {first} then {last}");
}

#[test]
fn a_solver_that_gives_up_stops_the_run_in_the_revolution_it_reached_once() {
    let (p, setup) = paper(2.5e7, 0.1);
    // The steps a revolution takes, from a whole run of four; a budget of two and a half
    // revolutions' ends in the third (index 2), after two whole ones.
    let (_, whole) = observe(&setup, &p, 0, 4, &Rkf45Options::default());
    let per_rev = (whole.stats.accepted + whole.stats.rejected) / 4;
    let options = Rkf45Options {
        max_steps: per_rev * 5 / 2,
        ..Rkf45Options::default()
    };
    let (record, solved) = observe(&setup, &p, 0, 6, &options);
    assert_ne!(solved.status, SolveStatus::Ok);
    let failed: Vec<_> = record
        .ends
        .iter()
        .filter(|(_, e)| matches!(e, RevolutionEnd::Failed(_)))
        .collect();
    assert_eq!(failed.len(), 1, "{:?}", record.ends);
    assert_eq!(failed[0].0, 2, "{:?}", record.ends);
    assert_eq!(
        record.ends.len(),
        3,
        "two whole revolutions, then the failure"
    );
    // A run that diverges ends once too, at the divergence rule's verdict (f = 0.3 with kt
    // 2.5e7, kr 1.25e8 at 1500 rad/s grows without bound: docs/model.md §3).
    let mut wild = Params::default();
    wild.set_f64("kt", 2.5e7).unwrap();
    wild.kr = 1.25e8;
    wild.f = 0.3;
    let eq = static_equilibrium(&wild).unwrap();
    let setup = InstanceSetup::new(&wild, &eq, 1500.0, 8);
    let (record, solved) = observe(&setup, &wild, 0, 80, &Rkf45Options::default());
    assert_ne!(solved.status, SolveStatus::Ok);
    let failed = record
        .ends
        .iter()
        .filter(|(_, e)| matches!(e, RevolutionEnd::Failed(_)))
        .count();
    assert_eq!(failed, 1, "{:?}", record.ends.last());
}

#[test]
fn the_reference_runs_from_the_clocks_cage_phase_at_its_tolerance_relative_and_absolute() {
    let (p, mut setup) = paper(2.5e7, 0.1);
    // The clock starts the cage a quarter turn on (2^30 of 2^32); the parameters say 0.
    setup.clock.cage0 = 1 << 30;
    let integ = Integration {
        steps_per_rev: 8,
        transient_revs: 1,
        sampled_revs: 2,
        series_per_rev: 0,
        lyapunov: false,
        states: false,
        ramp_bins: 0,
        casing: false,
        settle: false,
    };
    let got = reference_instance(&setup, &p, &integ, 1e-6);
    // The same run told by hand: the cage at π/2, rtol and atol both 1e-6.
    let mut quarter = p.clone();
    quarter.cage_phase0 = std::f64::consts::FRAC_PI_2;
    let options = Rkf45Options {
        rtol: 1e-6,
        atol: 1e-6,
        ..Rkf45Options::default()
    };
    let mut observer = SweepObserver::<f64>::new(&[&setup], &integ);
    let sampling = Sampling {
        per_rev: 8,
        count: 24,
    };
    let solved = run(&setup, &quarter, 1, sampling, &options, &mut observer);
    let expected = observer.finish(&solved.end).remove(0);
    assert_eq!(got, expected);
}
