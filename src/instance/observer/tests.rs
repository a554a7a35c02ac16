//! The sweep's observer driven by hand, one f64 lane: what it keeps of a run, step by step
//! and revolution by revolution, against counts worked out here.

use super::*;
use crate::model::phase::PhaseClock;
use crate::vocab::Status;

/// 4 steps a revolution, 1 transient and 3 sampled revolutions, a series sample every
/// other step (2 a revolution).
fn integration(casing: bool, states: bool) -> Integration {
    Integration {
        steps_per_rev: 4,
        transient_revs: 1,
        sampled_revs: 3,
        series_per_rev: 2,
        lyapunov: false,
        states,
        ramp_bins: 0,
        casing,
        settle: false,
    }
}

/// A clock whose cage turns 0.4 of a turn a revolution, so that each revolution count
/// gives another cage angle.
fn clock() -> PhaseClock {
    PhaseClock::of_cage(0.4, 0.0, 4)
}

fn observer(integ: &Integration, initial: &[f64]) -> SweepObserver<f64> {
    let lane = LaneStart {
        delta: 1.0,
        kr: 2.0,
        bin_starts: &[],
        clock: clock(),
        initial,
    };
    SweepObserver::<f64>::of_lanes(&[lane], [0, 1, 2, 3], integ)
}

/// Drives `o` through revolutions `0..revs` (the steps past the transient observed, the
/// node at (rev + step, −rev) and rub distance 1.5 beyond δ = 1 at the last step of each
/// revolution), ending the last one with `last` and every other with `Continues`.
fn drive(o: &mut SweepObserver<f64>, integ: &Integration, revs: u32, last: RevolutionEnd) {
    let casing = || (10.0, 20.0);
    let y = vec![0.5; 32];
    for rev in 0..revs {
        o.begin_revolution(rev, &[true]);
        if rev >= integ.transient_revs {
            for step in 0..integ.steps_per_rev {
                let view = StepView {
                    rev,
                    step,
                    y: &y,
                    angle: 0.0,
                    node: ((rev + step) as f64, -(rev as f64)),
                    rub: if step == 3 { 1.5 } else { 0.0 },
                    casing: &casing,
                    rotor: (1.0, 0.0),
                    rate: 1.0,
                    driven: false,
                };
                o.step(&view, &[true]);
            }
        }
        let end = if rev + 1 == revs {
            last
        } else {
            RevolutionEnd::Continues
        };
        o.end_revolution(0, rev, &y, end);
    }
}

#[test]
fn a_failed_run_keeps_its_completed_revolutions_and_where_it_failed() {
    let integ = integration(true, false);
    let mut o = observer(&integ, &[0.0; 4]);
    // Fails at the end of revolution 2: the second sampled one; one completed before it.
    let failed = RevolutionEnd::Failed(Status::Diverged);
    drive(&mut o, &integ, 3, failed);
    let r = o.finish(&[0.0; 4]).remove(0);
    assert_eq!(r.status, Status::Diverged);
    assert_eq!((r.fail_rev, r.fail_step), (2, 4));
    // One completed sampled revolution, two series (and casing) samples a revolution.
    assert_eq!(r.series, [[2.0, -1.0], [4.0, -1.0]]);
    assert_eq!(r.casing, [[10.0, 20.0], [10.0, 20.0]]);
    // The Poincaré point of revolution 1 only: a failed revolution adds none.
    assert_eq!(r.poincare, [[0.5; 4]]);
    // The extremes and the contact of every sampled step, the failed revolution's included.
    assert_eq!((r.extremes.x_min, r.extremes.x_max), (1.0, 5.0));
    assert_eq!((r.extremes.y_min, r.extremes.y_max), (-2.0, -1.0));
    assert_eq!(r.extremes.r_max, 1.5);
    assert_eq!(r.contact.steps, 2);
    assert_eq!(r.contact.force_max, 2.0 * 0.5);
}

#[test]
fn a_finished_run_keeps_its_window_and_without_casing_records_none() {
    let integ = integration(false, false);
    let mut o = observer(&integ, &[0.0; 4]);
    drive(&mut o, &integ, 4, RevolutionEnd::Last);
    let r = o.finish(&[0.0; 4]).remove(0);
    assert_eq!(r.status, Status::Ok);
    assert_eq!(r.series.len(), 6, "3 revolutions of 2 samples");
    assert!(r.casing.is_empty(), "no casing asked for");
    assert_eq!(r.poincare.len(), 3);
}

#[test]
fn the_recorded_start_and_end_name_the_revolutions_run() {
    let integ = integration(false, true);
    let start: Vec<f64> = (0..32).map(f64::from).collect();
    // Ended by its last revolution (rev 3): 4 revolutions completed.
    let mut o = observer(&integ, &start);
    drive(&mut o, &integ, 4, RevolutionEnd::Last);
    let rec = o.finish(&[0.0; 32]).remove(0).start.unwrap();
    assert_eq!(rec.start.to_vec(), start);
    assert_eq!(rec.end, [0.5; 32], "the state the last revolution ended in");
    assert_eq!(rec.start_cage, clock().cage0);
    assert_eq!(rec.end_cage, clock().cage_fixed(4, 0));
    // Never told it ended: the window's end (transient + sampled = 4), from `y`.
    let mut o = observer(&integ, &start);
    drive(&mut o, &integ, 2, RevolutionEnd::Continues);
    let rec = o.finish(&[7.0; 32]).remove(0).start.unwrap();
    assert_eq!(rec.end, [7.0; 32]);
    assert_eq!(rec.end_cage, clock().cage_fixed(4, 0));
    assert_ne!(clock().cage_fixed(4, 0), clock().cage_fixed(3, 0));
}

#[test]
fn a_chaos_window_and_a_settled_window_are_recorded_where_told() {
    let integ = integration(false, false);
    let mut o = observer(&integ, &[0.0; 4]);
    o.chaotic_window(0, 7);
    o.settled(0, 0);
    // Settled at 0: revolution 0 is sampled (its Poincaré point, its growth).
    o.end_revolution(0, 0, &[0.25; 4], RevolutionEnd::Continues);
    o.growth(0, 0, 2.0);
    let r = o.finish(&[0.0; 4]).remove(0);
    assert_eq!((r.chaotic_until_rev, r.settled_rev), (7, 0));
    assert_eq!(r.poincare, [[0.25; 4]]);
    assert_eq!(r.lyap_growth, [2.0]);
}

#[test]
fn a_ramp_enters_its_first_bin_at_its_first_revolution() {
    let integ = Integration {
        ramp_bins: 2,
        ..integration(false, false)
    };
    // Bins of ramp revolutions 0..1 and 1..3.
    let starts = [0, 1, 3];
    let lane = LaneStart {
        delta: 1.0,
        kr: 2.0,
        bin_starts: &starts,
        clock: clock(),
        initial: &[0.0; 4],
    };
    let mut o = SweepObserver::<f64>::of_lanes(&[lane], [0, 1, 2, 3], &integ);
    let casing = || (0.0, 0.0);
    let y = [0.0; 4];
    for rev in 0..4 {
        o.begin_revolution(rev, &[true]);
        if rev >= 1 {
            let view = StepView {
                rev,
                step: 0,
                y: &y,
                angle: 0.0,
                node: (rev as f64, 0.0),
                rub: 0.0,
                casing: &casing,
                rotor: (1.0, 0.0),
                rate: 1.0,
                driven: true,
            };
            o.step(&view, &[true]);
        }
    }
    let r = o.finish(&y).remove(0);
    // Bin 0 saw ramp revolution 0 (rev 1) alone; bin 1 ramp revolutions 1 and 2.
    let x_max = |b: usize| r.bins[b][4];
    assert_eq!((x_max(0), x_max(1)), (1.0, 3.0), "{:?}", r.bins);
}
