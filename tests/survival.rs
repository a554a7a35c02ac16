//! The escape rate as a statistic (analysis::escape, docs/model.md §11.2), tested from
//! outside: synthetic starts whose escape times are drawn from a known exponential, passed
//! through the same 25-revolution chaos windows and window rule as a sweep's instances, with
//! the same truncation and censoring. The 90 % interval must contain the true rate about 90 %
//! of the time, and the estimate must not move when only the run's length changes.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rotorsweep::analysis::classify::LAMBDA_CHAOS;
use rotorsweep::analysis::escape::{ChaosWindows, Observation, StartRecord, escape};

/// A chaotic saddle's per-revolution Lyapunov growth scatters widely (λ over a window ±0.06
/// about +0.09/rev at 1047.6 rad/s), the torus's less (±0.03 about −0.07/rev): per
/// revolution, normal with these means and deviations.
const CHAOS: (f64, f64) = (0.09, 0.3);
const TORUS: (f64, f64) = (-0.07, 0.15);

fn normal(rng: &mut ChaCha8Rng) -> f64 {
    // Box–Muller.
    let (u, v): (f64, f64) = (1.0 - rng.random::<f64>(), rng.random::<f64>());
    (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
}

/// One start of a run of `transient` + `sampled` revolutions that leaves the chaotic set at
/// a time drawn from e^(−κ n): its record as a sweep writes it.
fn start(rng: &mut ChaCha8Rng, kappa: f64, transient: u32, sampled: u32) -> StartRecord {
    let leaves = -(1.0 - rng.random::<f64>()).ln() / kappa;
    let mut windows = ChaosWindows::<f64>::default();
    let revs = transient + sampled;
    for rev in 0..revs {
        // The share of this revolution spent in chaos.
        let chaotic = (leaves - rev as f64).clamp(0.0, 1.0);
        let per_rev = |(mean, sd): (f64, f64), rng: &mut ChaCha8Rng| mean + sd * normal(rng);
        let lambda = chaotic * per_rev(CHAOS, rng) + (1.0 - chaotic) * per_rev(TORUS, rng);
        windows.end_revolution(rev, lambda.exp());
    }
    StartRecord::new(windows.chaotic_until, transient, revs, false)
}

struct Trials {
    /// Share of the trials whose interval held κ.
    coverage: f64,
    /// The median estimate over the true κ.
    median: f64,
    /// Escapes per trial, on average.
    escapes: f64,
}

fn trials(kappa: f64, transient: u32, starts: usize, seed: u64) -> Trials {
    let sampled = 150;
    let o = Observation::of(transient, sampled);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (mut held, mut rates, mut escapes, n) = (0, Vec::new(), 0, 1000);
    for _ in 0..n {
        let records: Vec<StartRecord> = (0..starts)
            .map(|_| start(&mut rng, kappa, transient, sampled))
            .collect();
        let e = escape(&records, &o).expect("starts at risk");
        held += usize::from(e.lo <= kappa && kappa <= e.hi);
        rates.push(e.rate);
        escapes += e.escapes;
    }
    rates.sort_by(f64::total_cmp);
    Trials {
        coverage: held as f64 / n as f64,
        median: rates[n / 2] / kappa,
        escapes: escapes as f64 / n as f64,
    }
}

/// The documented point's rate (κ ≈ 0.006/rev) at the transients of the table, and a
/// fast escape (κ = 0.02/rev, about half a window's escape probability per revolution…)
/// where the window's resolution matters most; enough starts that ≥ 20 escapes are
/// expected in each trial.
#[test]
fn the_escape_rate_interval_holds_the_true_rate_as_often_as_it_claims() {
    for (kappa, transient, starts, seed) in [
        (0.006, 100, 180, 1),
        (0.006, 300, 60, 2),
        (0.006, 600, 45, 3),
        (0.02, 100, 280, 4),
    ] {
        let t = trials(kappa, transient, starts, seed);
        println!(
            "κ {kappa}, transient {transient}, {starts} starts: {:.1} escapes a trial, coverage {:.1} %, median {:.3} κ",
            t.escapes,
            100.0 * t.coverage,
            t.median
        );
        assert!(
            t.escapes >= 20.0,
            "κ {kappa}, transient {transient}: {} escapes a trial",
            t.escapes
        );
        assert!(
            (0.86..=0.94).contains(&t.coverage),
            "κ {kappa}, transient {transient}: the 90 % interval held κ in {:.1} % of 1000 trials",
            100.0 * t.coverage
        );
        // The estimate does not move with the run's length: its median within 4 % of κ
        // at each (its mean lies above by the maximum likelihood's small-sample bias, about
        // 1/k for k escapes).
        assert!(
            (t.median - 1.0).abs() < 0.04,
            "κ {kappa}, transient {transient}: median estimate {:.3} κ",
            t.median
        );
    }
}

/// A chaotic attractor that no start leaves, weakly chaotic as at 1015.9 rad/s, kr 4.06e7
/// (window λ ±0.05 about +0.06/rev): its windows' dips below the threshold must not read as
/// escapes. 24 starts, 300 + 150 revolutions, 200 runs: at most one escape in ten runs.
#[test]
fn a_weakly_chaotic_attractor_shows_almost_no_escape() {
    let o = Observation::of(300, 150);
    let mut rng = ChaCha8Rng::seed_from_u64(6);
    let mut escapes = 0;
    for _ in 0..200 {
        let records: Vec<StartRecord> = (0..24)
            .map(|_| {
                let mut windows = ChaosWindows::<f64>::default();
                for rev in 0..450 {
                    windows.end_revolution(rev, (0.06 + 0.25 * normal(&mut rng)).exp());
                }
                StartRecord::new(windows.chaotic_until, 300, 450, false)
            })
            .collect();
        escapes += escape(&records, &o).expect("at risk").escapes;
    }
    println!("{escapes} escapes in 200 runs of 24 starts");
    assert!(escapes <= 20, "{escapes} escapes in 200 runs");
}

/// The same trials through the rule this replaced — escapes counted only before the second
/// half of the window while every chaotic start's exposure ran to its run's end, the escape
/// at its window's end — miss the true rate: the test above can tell a biased rule.
#[test]
fn the_old_rule_with_uncensored_exposure_fails_the_coverage_test() {
    let (kappa, transient, sampled) = (0.006, 100, 150);
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let (mut held, n) = (0, 1000);
    for _ in 0..n {
        let (mut k, mut exposure) = (0.0, 0.0);
        for _ in 0..180 {
            let s = start(&mut rng, kappa, transient, sampled);
            let half = transient + sampled / 2;
            if s.chaotic_until > half {
                exposure += (s.revs - 100) as f64;
            } else if s.chaotic_until > 100 {
                k += 1.0;
                exposure += (s.chaotic_until - 100) as f64;
            }
        }
        // The Poisson interval on k over that exposure.
        use statrs::distribution::{ChiSquared, ContinuousCDF};
        let q = |p: f64, dof: f64| ChiSquared::new(dof).unwrap().inverse_cdf(p);
        let lo = if k > 0.0 {
            q(0.05, 2.0 * k) / (2.0 * exposure)
        } else {
            0.0
        };
        let hi = q(0.95, 2.0 * k + 2.0) / (2.0 * exposure);
        held += usize::from(lo <= kappa && kappa <= hi);
    }
    let coverage = held as f64 / n as f64;
    assert!(coverage < 0.86, "{coverage}");
}

/// A value and its derivative along one direction: forward-mode differentiation of the
/// model's right-hand side, written here apart from the library's [`Dual`] and its twin, so
/// that RK4 over it integrates the tangent-linear equations — Benettin's method without a
/// finite-difference twin.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Tangent {
    v: f64,
    d: f64,
}

mod tangent_ops {
    use super::Tangent;
    use std::ops::{Add, AddAssign, Div, Mul, Neg, Sub, SubAssign};
    impl Add for Tangent {
        type Output = Tangent;
        fn add(self, o: Tangent) -> Tangent {
            Tangent {
                v: self.v + o.v,
                d: self.d + o.d,
            }
        }
    }
    impl Sub for Tangent {
        type Output = Tangent;
        fn sub(self, o: Tangent) -> Tangent {
            Tangent {
                v: self.v - o.v,
                d: self.d - o.d,
            }
        }
    }
    impl Mul for Tangent {
        type Output = Tangent;
        fn mul(self, o: Tangent) -> Tangent {
            Tangent {
                v: self.v * o.v,
                d: self.d * o.v + self.v * o.d,
            }
        }
    }
    impl Div for Tangent {
        type Output = Tangent;
        fn div(self, o: Tangent) -> Tangent {
            let v = self.v / o.v;
            Tangent {
                v,
                d: (self.d - v * o.d) / o.v,
            }
        }
    }
    impl Neg for Tangent {
        type Output = Tangent;
        fn neg(self) -> Tangent {
            Tangent {
                v: -self.v,
                d: -self.d,
            }
        }
    }
    impl AddAssign for Tangent {
        fn add_assign(&mut self, o: Tangent) {
            *self = *self + o;
        }
    }
    impl SubAssign for Tangent {
        fn sub_assign(&mut self, o: Tangent) {
            *self = *self - o;
        }
    }
}

impl rotorsweep::model::Real for Tangent {
    fn from_f64(x: f64) -> Self {
        Tangent { v: x, d: 0.0 }
    }
    fn sqrt(self) -> Self {
        let v = self.v.sqrt();
        // Only reached at 0 through max(δ, 0), whose derivative is 0 there.
        Tangent {
            v,
            d: if v > 0.0 { 0.5 * self.d / v } else { 0.0 },
        }
    }
    fn max(self, o: Self) -> Self {
        if self.v > o.v { self } else { o }
    }
    fn min(self, o: Self) -> Self {
        if self.v < o.v { self } else { o }
    }
    fn abs(self) -> Self {
        if self.v < 0.0 { -self } else { self }
    }
    fn copysign(self, sign: Self) -> Self {
        if (self.v < 0.0) != (sign.v < 0.0) {
            -self
        } else {
            self
        }
    }
}

use rotorsweep::model::{NY, Params, phase::phase_at_tau, rhs::rhs};

/// An independent Benettin run in f64: RK4 at `steps_per_rev` over the tangent-linear
/// equations from `setup`'s start, the tangent renormalised every revolution; returns each
/// revolution's growth and the disk (x, y) at its end.
fn tangent_benettin(
    setup: &rotorsweep::instance::InstanceSetup,
    p: &Params,
    revs: u32,
    steps_per_rev: u32,
) -> (Vec<f64>, Vec<[f64; 2]>) {
    let c = setup.coeffs.cast::<Tangent>();
    let mut y: [Tangent; NY] = std::array::from_fn(|i| Tangent {
        v: setup.initial[i],
        // Along the disk x, as the sweep's twin is displaced.
        d: if i == 0 { 1.0 } else { 0.0 },
    });
    let h = std::f64::consts::TAU / steps_per_rev as f64;
    let f = |tau: f64, y: &[Tangent; NY]| {
        let ph = phase_at_tau(p, tau).cast(|x| Tangent { v: x, d: 0.0 });
        let mut dy = [Tangent { v: 0.0, d: 0.0 }; NY];
        rhs(&c, &ph, y, &mut dy);
        dy
    };
    let axpy = |a: f64, k: &[Tangent; NY], y: &[Tangent; NY]| -> [Tangent; NY] {
        std::array::from_fn(|i| Tangent {
            v: y[i].v + a * k[i].v,
            d: y[i].d + a * k[i].d,
        })
    };
    let (mut growth, mut disk) = (Vec::new(), Vec::new());
    for rev in 0..revs {
        for step in 0..steps_per_rev {
            let tau = std::f64::consts::TAU * rev as f64 + h * step as f64;
            let k1 = f(tau, &y);
            let k2 = f(tau + h / 2.0, &axpy(h / 2.0, &k1, &y));
            let k3 = f(tau + h / 2.0, &axpy(h / 2.0, &k2, &y));
            let k4 = f(tau + h, &axpy(h, &k3, &y));
            for i in 0..NY {
                let sum = |g: fn(&Tangent) -> f64| {
                    (g(&k1[i]) + 2.0 * g(&k2[i]) + 2.0 * g(&k3[i]) + g(&k4[i])) * h / 6.0
                };
                y[i].v += sum(|t| t.v);
                y[i].d += sum(|t| t.d);
            }
        }
        let norm = y.iter().map(|t| t.d * t.d).sum::<f64>().sqrt();
        growth.push(norm);
        y.iter_mut().for_each(|t| t.d /= norm);
        disk.push([y[0].v, y[1].v]);
    }
    (growth, disk)
}

/// The largest distance between two samples' empirical distributions (Kolmogorov–Smirnov).
fn ks_distance(a: &[f64], b: &[f64]) -> f64 {
    let cdf = |s: &[f64], x: f64| s.iter().filter(|&&v| v <= x).count() as f64 / s.len() as f64;
    a.iter()
        .chain(b)
        .map(|&x| (cdf(a, x) - cdf(b, x)).abs())
        .fold(0.0, f64::max)
}

/// A start's chaos windows and spell end from its per-revolution growths, by the sweep's
/// window rule.
fn windows_of(growth: &[f64]) -> (Vec<f64>, u32) {
    let mut w = ChaosWindows::<f64>::default();
    for (rev, &g) in growth.iter().enumerate() {
        w.end_revolution(rev as u32, g);
    }
    let lambdas = growth
        .chunks_exact(25)
        .map(|c| c.iter().map(|g| g.ln()).sum::<f64>() / 25.0)
        .collect();
    (lambdas, w.chaotic_until)
}

/// `chaotic_until_rev` checked from outside the twin (docs/model.md §11.2): the sweep's f32
/// twin against an independent f64 Benettin run of the tangent-linear equations at twice
/// the step rate, from the same 48 starts at 1047.6 rad/s (transient chaos). While their
/// trajectories agree, each window's λ is the same and so is its side of the threshold
/// where the window is clear of it; after they part (the chaotic starts within 100–300
/// revolutions), the escape times of the two agree in distribution — and the same test
/// tells the chaos at 1015.9 rad/s, kr 4.06e7 (which no start leaves) apart.
#[test]
fn the_chaos_windows_agree_with_an_independent_benettin_run() {
    use rayon::prelude::*;
    use rotorsweep::instance::InstanceSetup;
    use rotorsweep::instance::twin::integrate_instance;
    use rotorsweep::plan::Plan;
    let revs = 450;
    let spec = |speed: f64, kr: f64| {
        format!(
            "preset = \"paper_literal_friction\"\n[axes]\nspeed = [{speed}]\nkr = [{kr:e}]\n\
             kt = [2.5e7]\n[initial]\nsamples = 48\nseed = 9\ndisk_um = 60.0\ndisk_mm_s = 100.0\n\
             [integration]\nsteps_per_rev = 256\ntransient_revs = 300\nsampled_revs = 150\n\
             [outputs]\nlyapunov = true\n"
        )
    };
    let escape_times = |speed: f64, kr: f64, compare_windows: bool| -> (Vec<f64>, Vec<f64>) {
        let plan = Plan::new(toml::from_str(&spec(speed, kr)).unwrap()).unwrap();
        let whole = rotorsweep::vocab::Integration {
            transient_revs: 0,
            sampled_revs: revs,
            settle: false,
            ..plan.integration
        };
        let c = Observation::of(300, 150).until as f64;
        let runs: Vec<(f64, f64, [usize; 3])> = (0..plan.count)
            .into_par_iter()
            .map(|g| {
                let setup = InstanceSetup::of_plan(&plan, g).unwrap();
                let (p, _) = plan.instance(g);
                let twin = integrate_instance::<f32>(&setup, &whole, 1e-2);
                assert_eq!(twin.lyap_growth.len(), revs as usize);
                let (ours, until_twin) = windows_of(&twin.lyap_growth);
                assert_eq!(
                    until_twin, twin.chaotic_until_rev,
                    "the sweep's own windows"
                );
                let (growth, disk) = tangent_benettin(&setup, &p, revs, 512);
                let (theirs, until) = windows_of(&growth);
                // Where the two trajectories agree: the disk within 1e-3 of the orbit.
                let scale = disk
                    .iter()
                    .map(|d| d[0].abs().max(d[1].abs()))
                    .fold(1.0, f64::max);
                let agree = twin
                    .poincare
                    .iter()
                    .zip(&disk)
                    .take_while(|(a, b)| {
                        (a[0] - b[0]).abs().max((a[1] - b[1]).abs()) <= 1e-3 * scale
                    })
                    .count();
                let (mut clear, mut chaotic, mut same) = (0, 0, 0);
                if compare_windows {
                    for (k, (l_twin, l_ref)) in ours.iter().zip(&theirs).enumerate() {
                        if (k + 1) * 25 > agree {
                            break;
                        }
                        // Clear of the threshold by more than the two estimates of a
                        // regular window differ (up to ±0.05/rev here: the twin's and the
                        // tangent's directions in the slow subspace of the torus differ).
                        if (l_ref - LAMBDA_CHAOS).abs() > 0.03 {
                            clear += 1;
                            chaotic += usize::from(*l_ref > LAMBDA_CHAOS);
                            same +=
                                usize::from((*l_twin > LAMBDA_CHAOS) == (*l_ref > LAMBDA_CHAOS));
                        }
                    }
                }
                (
                    (twin.chaotic_until_rev as f64).min(c),
                    (until as f64).min(c),
                    [clear, chaotic, same],
                )
            })
            .collect();
        if compare_windows {
            let [clear, chaotic, same] = (0..3)
                .map(|k| runs.iter().map(|r| r.2[k]).sum::<usize>())
                .collect::<Vec<_>>()[..]
            else {
                unreachable!()
            };
            println!(
                "{speed} rad/s: {clear} windows clear of the threshold while the trajectories agree ({chaotic} chaotic), {same} on the same side"
            );
            assert!(
                clear >= 48 * 4 && chaotic >= 20,
                "{clear} windows compared, {chaotic} chaotic"
            );
            assert_eq!(same, clear);
        }
        (
            runs.iter().map(|r| r.0).collect(),
            runs.iter().map(|r| r.1).collect(),
        )
    };
    let (twin, tangent) = escape_times(1047.6, 6.8e7, true);
    // Kolmogorov–Smirnov at 1 %: the critical distance 1.628·√(2/48).
    let critical = 1.628 * (2.0f64 / 48.0).sqrt();
    let d = ks_distance(&twin, &tangent);
    println!("escape times, twin against tangent: KS distance {d:.3} (critical {critical:.3})");
    assert!(
        d < critical,
        "the escape times differ in distribution: {d:.3}"
    );
    // The test can tell: at 1015.9 rad/s the chaos stays.
    let (attractor, _) = escape_times(1015.9, 4.06e7, false);
    let d = ks_distance(&attractor, &tangent);
    assert!(d > critical, "1015.9 against 1047.6 rad/s: {d:.3}");
}
