//! When an instance has settled during its transient (docs/model.md §6.3), so that its
//! sampled window may begin at once: the rule of `[integration] settle = "auto"`, kept per
//! instance in the run's precision by the CPU twin and, line for line, by the kernel
//! (`shaders/rk4.wgsl`, `settle_*`).
//!
//! Only a regular response settles early. Chaos may be a long transient that leaves for
//! another attractor after hundreds of revolutions (docs/model.md §11.1), so a response that
//! looks chaotic — or that no rule below recognises — runs its whole transient. No instance
//! settles before [`SETTLE_MIN_REVS`] revolutions. Once per revolution, from then on:
//!
//! * **periodic**: the disk's once-per-revolution returns (x, y) repeat with a period n ≤
//!   [`SETTLE_MAX_PERIOD`] for [`SETTLE_REPEATS`] consecutive periods, each within
//!   [`SETTLE_RETURN_TOL`] of the response scale (the larger disk peak-to-peak of the last
//!   revolution), and the orbit is close enough: the distance still to go after the last
//!   period's largest miss δ₀ is at most δ₀·ρ/(1 − ρ) (a geometric tail), where ρ < 1 is
//!   the contraction of one period — with λ computed, the product of the Lyapunov twin's
//!   growths over the last n revolutions (the largest Floquet multiplier's modulus bounds
//!   every direction's, and a spiralling approach, whose misses rise and fall, is bounded
//!   too); without λ, the misses' own ratio max(δ₀/δ₁, δ₁/δ₂) of the last three periods
//!   (a monotone approach only). That tail must be below [`SETTLE_RESIDUAL_TOL`] of the
//!   scale — or δ₀ is at the rounding floor ([`SETTLE_ROUNDING`]). A slowly attracting orbit (|λ| small) thus runs longer: its
//!   sampled window starts within the residual of the fully converged one, well inside
//!   `verify`'s pointwise tolerance (1e-4 of the scale).
//! * **torus** (with λ computed): at the end of each window of [`SETTLE_WINDOW`]
//!   revolutions, the window's λ and the previous window's are below −[`LAMBDA_CHAOS`]
//!   (regular, outside the marginal band: an intermittent response is regular for a window
//!   now and then); the mean and spread of its returns (x, y, w_x, w_y) agree with the
//!   previous window's within [`SETTLE_STATS_TOL`] of the scale — attractors.rs's
//!   `unsettled` rule ([`moments_agree`]), at its tolerance; and the drift still to come is
//!   small: the change Δ of the window means and spreads, continued by the window's contraction G (its
//!   growths' product, e^(λW)), Δ·G/(1 − G) within [`SETTLE_RESIDUAL_TOL`] of the scale. A
//!   strongly attracting torus settles at once; a weakly attracting one only when its
//!   window means stop moving (a large torus, whose 25 returns sample it coarsely, rarely).

use super::classify::LAMBDA_CHAOS;
use crate::model::Real;

/// No instance settles before this many revolutions.
pub const SETTLE_MIN_REVS: u32 = 50;
/// Revolutions of one statistics window (tori).
pub const SETTLE_WINDOW: u32 = 25;
/// The longest period a periodic settle recognises.
pub const SETTLE_MAX_PERIOD: usize = 16;
/// Consecutive periods that must repeat.
pub const SETTLE_REPEATS: usize = 3;
/// Returns agree within this fraction of the response scale.
pub const SETTLE_RETURN_TOL: f64 = 1e-3;
/// The distance still to go (a geometric tail) below this fraction of the scale.
pub const SETTLE_RESIDUAL_TOL: f64 = 5e-5;
/// A miss below this fraction of the scale is rounding: settled whatever its ratio.
pub const SETTLE_ROUNDING: f64 = 1e-6;
/// Window statistics agree within this fraction of the scale: attractors.rs's regular
/// tolerance, so that a response settled by it groups as a fully settled one would.
pub const SETTLE_STATS_TOL: f64 = super::attractors::REGULAR_TOLERANCE;
/// Returns kept: enough for `SETTLE_REPEATS + 1` periods of the longest.
pub const SETTLE_RING: usize = SETTLE_MAX_PERIOD * (SETTLE_REPEATS + 1);
/// Absolute floor of the scale [µm].
pub const SETTLE_SCALE_FLOOR_UM: f64 = 1e-3;

/// Whether two sets of moments (mean and spread of x, y and of ẋ, ẏ) agree: every mean and
/// spread within `tol` of its scale, `scale` for the positions and `vscale` for the
/// velocities. The one rule of attractors.rs's `unsettled` kind and of the torus settle.
pub fn moments_agree<T: Real + PartialOrd>(
    a: &([T; 4], [T; 4]),
    b: &([T; 4], [T; 4]),
    scale: T,
    vscale: T,
    tol: T,
) -> bool {
    (0..4).all(|k| {
        let s = if k < 2 { scale } else { vscale };
        (a.0[k] - b.0[k]).abs() <= tol * s && (a.1[k] - b.1[k]).abs() <= tol * s
    })
}

/// The mean and spread of each of x, y, w_x, w_y over a window.
type Moments<T> = ([T; 4], [T; 4]);

/// One window's returns, as shifted sums (about the window's first return, so that f32
/// keeps the spread of a response far from the origin).
#[derive(Clone, Copy, Debug)]
struct Window<T> {
    shift: [T; 4],
    sum: [T; 4],
    sum_sq: [T; 4],
    /// The product of the Lyapunov twin's growths (λ·W = its logarithm).
    growth: T,
    count: u32,
}

impl<T: Real> Window<T> {
    fn new() -> Self {
        Window {
            shift: [T::zero(); 4],
            sum: [T::zero(); 4],
            sum_sq: [T::zero(); 4],
            growth: T::from_f64(1.0),
            count: 0,
        }
    }

    fn add(&mut self, q: [T; 4], growth: T) {
        if self.count == 0 {
            self.shift = q;
        }
        for (k, &qk) in q.iter().enumerate() {
            let d = qk - self.shift[k];
            self.sum[k] += d;
            self.sum_sq[k] += d * d;
        }
        self.growth = self.growth * growth;
        self.count += 1;
    }

    /// Mean and spread of each coordinate.
    fn moments(&self) -> ([T; 4], [T; 4]) {
        let n = T::from_f64(self.count.max(1) as f64);
        let mean: [T; 4] = std::array::from_fn(|k| self.sum[k] / n);
        let spread = std::array::from_fn(|k| {
            (self.sum_sq[k] / n - mean[k] * mean[k])
                .max(T::zero())
                .sqrt()
        });
        (std::array::from_fn(|k| self.shift[k] + mean[k]), spread)
    }
}

/// The settle test of one instance, revolution by revolution of its transient.
#[derive(Clone, Debug)]
pub struct Settle<T> {
    /// The last returns (x, y) and the revolutions' growths, `SETTLE_RING` of them, oldest
    /// overwritten first.
    ring: [[T; 3]; SETTLE_RING],
    returns: usize,
    /// The disk extremes of the current revolution (x min, x max, y min, y max).
    extremes: [T; 4],
    window: Window<T>,
    /// The previous window's moments, and whether its λ was regular.
    previous: Option<(Moments<T>, bool)>,
    /// Whether λ is computed (the torus rule needs it).
    lyapunov: bool,
}

impl<T: Real + PartialOrd> Settle<T> {
    pub fn new(lyapunov: bool) -> Self {
        Settle {
            ring: [[T::zero(); 3]; SETTLE_RING],
            returns: 0,
            extremes: Self::no_extremes(),
            window: Window::new(),
            previous: None,
            lyapunov,
        }
    }

    fn no_extremes() -> [T; 4] {
        let (inf, ninf) = (T::from_f64(f64::INFINITY), T::from_f64(f64::NEG_INFINITY));
        [inf, ninf, inf, ninf]
    }

    /// Folds in the disk extremes (x min, x max, y min, y max) [µm] of some steps of the
    /// current transient revolution (the twin keeps them a SIMD pack at a time; min and max
    /// are exact, so in any grouping).
    #[inline(always)]
    pub fn merge_extremes(&mut self, x: [T; 4]) {
        let e = &mut self.extremes;
        e[0] = e[0].min(x[0]);
        e[1] = e[1].max(x[1]);
        e[2] = e[2].min(x[2]);
        e[3] = e[3].max(x[3]);
    }

    /// The return of the j-th last revolution (0: the last) and its growth.
    fn back(&self, j: usize) -> [T; 3] {
        self.ring[(self.returns - 1 - j) % SETTLE_RING]
    }

    /// At the end of transient revolution `rev`: the disk's return `q` (x, y, w_x, w_y in
    /// scaled units, docs/model.md §8.3: w [µm/rad] has the position's scale) and the
    /// Lyapunov twin's growth over the revolution (1 without λ). True when the instance has
    /// settled: its sampled window begins with the next revolution.
    pub fn end_revolution(&mut self, rev: u32, q: [T; 4], growth: T) -> bool {
        let e = self.extremes;
        // The next revolution's extremes start at its first point (the kernel cannot write
        // an infinity in WGSL; the host starts the first revolution at ±∞).
        self.extremes = [q[0], q[0], q[1], q[1]];
        let floor = T::from_f64(SETTLE_SCALE_FLOOR_UM);
        let scale = (e[1] - e[0]).max(e[3] - e[2]).max(floor);
        self.ring[self.returns % SETTLE_RING] = [q[0], q[1], growth];
        self.returns += 1;
        self.window.add(q, growth);
        let mut settled = false;
        if rev + 1 >= SETTLE_MIN_REVS {
            settled = self.periodic(scale);
        }
        if self.window.count == SETTLE_WINDOW {
            let now = self.window.moments();
            // λ below −LAMBDA_CHAOS over the window: the growths' product below
            // e^(−LAMBDA_CHAOS·W) (a product, not a sum of logarithms: the kernel's
            // multiplication rounds as the twin's does; it underflows only towards "regular").
            let regular =
                self.window.growth < T::from_f64((-LAMBDA_CHAOS * SETTLE_WINDOW as f64).exp());
            let tol = T::from_f64(SETTLE_STATS_TOL);
            if let Some((before, was_regular)) = &self.previous
                && self.lyapunov
                && regular
                && *was_regular
                && rev + 1 >= SETTLE_MIN_REVS
                && moments_agree(before, &now, scale, scale, tol)
                && self.drift_settled(before, &now, scale)
            {
                settled = true;
            }
            self.previous = Some((now, regular));
            self.window = Window::new();
        }
        settled
    }

    /// The largest miss of each of the last `SETTLE_REPEATS` periods of length n (the last
    /// first), if every return repeats within `tol`.
    fn misses(&self, n: usize, tol: T) -> Option<[T; SETTLE_REPEATS]> {
        if self.returns < (SETTLE_REPEATS + 1) * n {
            return None;
        }
        let mut miss = [T::zero(); SETTLE_REPEATS];
        for j in 0..SETTLE_REPEATS * n {
            let (a, b) = (self.back(j), self.back(j + n));
            let d = (a[0] - b[0]).abs().max((a[1] - b[1]).abs());
            // Written so that NaN fails (a non-finite instance never settles).
            if d.partial_cmp(&tol).is_none_or(|o| o.is_gt()) {
                return None;
            }
            miss[j / n] = miss[j / n].max(d);
        }
        Some(miss)
    }

    /// The periodic rule: some n ≤ 16 whose last periods repeat and whose geometric tail is
    /// below the residual tolerance (the shortest such n decides nothing more: any will do).
    fn periodic(&self, scale: T) -> bool {
        let tol = T::from_f64(SETTLE_RETURN_TOL) * scale;
        let rounding = T::from_f64(SETTLE_ROUNDING) * scale;
        let residual = T::from_f64(SETTLE_RESIDUAL_TOL) * scale;
        (1..=SETTLE_MAX_PERIOD).any(|n| {
            self.misses(n, tol).is_some_and(|m| {
                if m[0] <= rounding {
                    return true;
                }
                let one = T::from_f64(1.0);
                if self.lyapunov {
                    let rho = (0..n).fold(one, |p, j| p * self.back(j)[2]);
                    tail_within(&m, rho, one, residual)
                } else {
                    // ρ = max(δ₀/δ₁, δ₁/δ₂): the tail is increasing in ρ, so each ratio is
                    // bounded in turn.
                    tail_within(&m, m[0], m[1], residual) && tail_within(&m, m[1], m[2], residual)
                }
            })
        })
    }

    /// The drift still to come after the window: the change Δ of the window's statistics
    /// (the largest of a mean's or a spread's) continued by the window's contraction G (its
    /// growths' product), the tail Δ·G/(1 − G), within the residual tolerance. (The spreads
    /// see a spiralling approach, whose window means barely move.)
    fn drift_settled(&self, before: &([T; 4], [T; 4]), now: &([T; 4], [T; 4]), scale: T) -> bool {
        let delta = (0..4).fold(T::zero(), |d, k| {
            d.max((now.0[k] - before.0[k]).abs())
                .max((now.1[k] - before.1[k]).abs())
        });
        let (g, r) = (self.window.growth, T::from_f64(SETTLE_RESIDUAL_TOL) * scale);
        delta * g <= r * (T::from_f64(1.0) - g)
    }
}

/// Whether the geometric tail after each of the last periods' misses δ_k (the last first),
/// continued to now at the contraction ρ = a/b a period, is within `r`:
/// δ_k·ρ^(k+1)/(1 − ρ) ≤ r for every k. One small miss of a response that does not converge
/// (a tiny torus whose returns happen to meet) fails on the earlier periods' misses; a
/// geometric approach passes all three at once (δ_k = δ₀/ρ^k). Written as
/// δ_k·a^(k+1) ≤ r·(b − a)·b^k: no division (the kernel's may round otherwise), and false
/// unless a < b.
fn tail_within<T: Real + PartialOrd>(m: &[T; SETTLE_REPEATS], a: T, b: T, r: T) -> bool {
    let (mut ak, mut bk) = (a, T::from_f64(1.0));
    m.iter().all(|&d| {
        let within = d * ak <= r * (b - a) * bk;
        ak = ak * a;
        bk = bk * b;
        within
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A run of returns through `settle`: `point(rev)` the return (x, y, w_x, w_y), the
    /// revolution's disk extremes ±`amplitude` about it, growth `g` a revolution. The
    /// revolution it settles at, if any, within `revs`.
    fn settles(
        lyapunov: bool,
        revs: u32,
        amplitude: f64,
        g: f64,
        point: impl Fn(u32) -> [f64; 4],
    ) -> Option<u32> {
        let mut s = Settle::<f64>::new(lyapunov);
        (0..revs).find(|&rev| {
            let q = point(rev);
            s.merge_extremes([
                q[0] - amplitude,
                q[0] + amplitude,
                q[1] - amplitude,
                q[1] + amplitude,
            ]);
            s.end_revolution(rev, q, g)
        })
    }

    #[test]
    fn a_periodic_orbit_settles_once_its_distance_to_go_is_within_the_residual() {
        // P1 converging geometrically onto (3, −1), d_n = A·e^(−a n), on a 20 µm orbit
        // (residual R = 5e-5 · 20 = 1e-3 µm, return tolerance 0.02 µm, rounding floor 8e-5
        // µm). The misses δ = d_n (e^a − 1) shrink by ρ = e^(−a), so the tail δ·ρ/(1 − ρ)
        // is d_n itself: settled once A e^(−a n) ≤ R, n ≥ ln(A/R)/a. A = 1000, a = 0.2:
        // n ≥ 69.08, revolution 70 — by the misses' ratio without λ, by the growths
        // (e^(−a) a revolution) with it. (The floor would wait until 221 e^(−0.2 n) ≤ 8e-5,
        // n ≥ 74.1; the return tolerance until n ≥ 46.5.)
        let (big, a) = (1000.0, 0.2);
        let p1 = move |n: u32| [3.0 + big * (-a * n as f64).exp(), -1.0, 0.5, 0.2];
        let g = (-a).exp();
        assert_eq!(settles(false, 300, 10.0, 1.0, p1), Some(70));
        assert_eq!(settles(true, 300, 10.0, g, p1), Some(70));
        // The growths decide the tail: claimed twice as fast (e^(−2a)), the tail bound
        // δ ρ/(1 − ρ) ≤ R holds from A e^(−a n)(e^a − 1) e^(−2a)/(1 − e^(−2a)) ≤ R: n ≥ 65.1.
        assert_eq!(settles(true, 300, 10.0, g * g, p1), Some(66));
        // Fast convergence (A = 10): within the residual by n = 47, but never before the
        // minimum of 50 revolutions.
        let fast = |n: u32| [3.0 + 10.0 * (-0.2 * n as f64).exp(), -1.0, 0.0, 0.0];
        assert_eq!(
            settles(false, 300, 10.0, 1.0, fast),
            Some(SETTLE_MIN_REVS - 1)
        );
        // A P3 orbit, converged: settles at the minimum.
        let p3 = |n: u32| {
            [
                [1.0, 2.0, 0.0, 0.0],
                [-4.0, 1.0, 0.0, 0.0],
                [2.0, -3.0, 0.0, 0.0],
            ][(n % 3) as usize]
        };
        assert_eq!(
            settles(false, 300, 10.0, 1.0, p3),
            Some(SETTLE_MIN_REVS - 1)
        );
        // A period of 17 is beyond the rule (without λ nothing else settles it).
        let p17 = |n: u32| [(n % 17) as f64, 0.0, 0.0, 0.0];
        assert_eq!(settles(false, 400, 10.0, 1.0, p17), None);
        // P16 needs its four periods of returns: 64, so revolution 63.
        let p16 = |n: u32| [(n % 16) as f64, 0.0, 0.0, 0.0];
        assert_eq!(settles(false, 400, 10.0, 1.0, p16), Some(63));
    }

    #[test]
    fn a_spiralling_approach_settles_with_its_true_distance_within_the_residual() {
        // Returns spiralling in, d_n = A e^(−a n) at angle 2.1 n: the misses rise and fall
        // with the angle between returns, so neither δ nor its ratio is the distance; the
        // growths' bound δ ρ/(1 − ρ) ≥ d_n (|1 − μ| ≥ 1 − |μ|) still holds. When it
        // settles, the distance still to go is within R = 1e-3 µm of a 20 µm orbit.
        let (big, a) = (500.0, 0.1);
        let d = move |n: u32| big * (-a * n as f64).exp();
        let spiral = move |n: u32| {
            let t = 2.1 * n as f64;
            [3.0 + d(n) * t.cos(), -1.0 + d(n) * t.sin(), 0.0, 0.0]
        };
        let at = settles(true, 400, 10.0, (-a).exp(), spiral).unwrap();
        assert!(d(at) <= 1e-3 && d(at - 3) > 1e-3, "{at}: {}", d(at));
        // A slower claimed contraction than the truth (e^(−a/2)) settles later, never
        // earlier.
        let later = settles(true, 400, 10.0, (-a / 2.0).exp(), spiral).unwrap();
        assert!(later > at, "{later} {at}");
    }

    #[test]
    fn every_miss_of_the_last_periods_is_within_the_return_tolerance() {
        // A 20 µm orbit (return tolerance 0.02 µm, rounding floor 2e-5 µm) whose returns
        // wander 0.5 µm until revolution 48 and then fall onto x = 3 by a factor 100 a
        // revolution: x_n = 3 + 5·0.01^(n−49). Misses δ₅₀ = 4.95, δ₅₁ = 0.0495,
        // δ₅₂ = 4.95e-4, δ₅₃ = 4.95e-6, δ₅₄ = 4.95e-8 µm. At 52 and 53 the tail bound alone
        // would settle it (ratio 0.01), but the oldest of the three misses is above the
        // tolerance; at 54 all three are within it and the last is below the floor.
        let landing = |n: u32| {
            let x = if n < 49 {
                8.0 + 0.5 * (2.4 * n as f64).sin()
            } else {
                3.0 + 5.0 * 0.01f64.powi(n as i32 - 49)
            };
            [x, -1.0, 0.5, 0.2]
        };
        assert_eq!(settles(false, 100, 10.0, 1.0, landing), Some(54));
    }

    #[test]
    fn an_earlier_periods_miss_can_refuse_the_tail() {
        // A 20 µm orbit (residual R = 1e-3 µm, tolerance 0.02 µm): returns that wander until
        // revolution 56, then 3, 3.019, 3.029, 3.0291 at 57–60 and 3.0291 again at 61. At
        // 60 the misses (last first) are δ = 1e-4, 0.01, 0.019, all within the tolerance.
        // With a = δ₁, b = δ₂ the bound of the second miss, δ₁a² ≤ R(b − a)b — 1e-6 against
        // 1.7e-7 — fails (the first holds: δ₀a = 1e-6 ≤ R(b − a) = 9e-6): not settled at 60.
        // At 61 the last miss is 0: settled.
        let landing = |n: u32| {
            let x = match n {
                0..=56 => 8.0 + 0.5 * (2.4 * n as f64).sin(),
                57 => 3.0,
                58 => 3.019,
                59 => 3.029,
                _ => 3.0291,
            };
            [x, -1.0, 0.5, 0.2]
        };
        assert_eq!(settles(false, 100, 10.0, 1.0, landing), Some(61));
    }

    #[test]
    fn a_miss_below_the_rounding_floor_settles_whatever_its_ratio() {
        // Returns drifting by 1e-5 µm a revolution on a 20 µm orbit: misses of a constant
        // 1e-5 µm, ratio 1, so the tail bound never holds; but 1e-5 is below the rounding
        // floor 1e-6 · 20 = 2e-5 µm: settled at the minimum, revolution 49.
        let drift = |n: u32| [3.0 + 1e-5 * n as f64, -1.0, 0.5, 0.2];
        assert_eq!(settles(false, 100, 10.0, 1.0, drift), Some(49));
        // Drifting by 1e-4 µm, above the floor: never.
        let faster = |n: u32| [3.0 + 1e-4 * n as f64, -1.0, 0.5, 0.2];
        assert_eq!(settles(false, 100, 10.0, 1.0, faster), None);
    }

    #[test]
    fn the_scale_is_the_larger_extent_of_x_and_y() {
        // The approach of the test above in y, on an orbit 20 µm tall and 0.1 µm wide about
        // a static sag of −150 µm: the scale is the height, 20 µm, so the residual is 1e-3
        // µm and it settles at revolution 70 as above (a scale from the width would wait
        // for a residual of 5e-6 µm: n ≥ ln(1000/5e-6)/0.2 = 95.6).
        let mut s = Settle::<f64>::new(false);
        let settled = (0..300).find(|&n| {
            let y = -150.0 + 1000.0 * (-0.2 * n as f64).exp();
            s.merge_extremes([2.95, 3.05, y - 10.0, y + 10.0]);
            s.end_revolution(n, [3.0, y, 0.5, 0.2], 1.0)
        });
        assert_eq!(settled, Some(70));
        // The same orbit turned a quarter: 20 µm wide and 0.1 µm tall, about x = −150.
        let mut s = Settle::<f64>::new(false);
        let settled = (0..300).find(|&n| {
            let x = -150.0 + 1000.0 * (-0.2 * n as f64).exp();
            s.merge_extremes([x - 10.0, x + 10.0, 2.95, 3.05]);
            s.end_revolution(n, [x, 3.0, 0.5, 0.2], 1.0)
        });
        assert_eq!(settled, Some(70));
    }

    #[test]
    fn a_windows_moments_are_the_mean_and_standard_deviation_by_hand() {
        // Returns 1001, 1002, 1003, 1004 µm in x (far from the origin, as a response under
        // gravity is), −5 … −2 in y, a constant 7 and 0 in the rates: means 1002.5, −3.5,
        // 7, 0; population standard deviations √1.25, √1.25, 0, 0.
        let mut w = Window::<f64>::new();
        for k in 1..=4 {
            let k = k as f64;
            w.add([1000.0 + k, -6.0 + k, 7.0, 0.0], 1.0);
        }
        let (mean, spread) = w.moments();
        let close = |a: f64, b: f64| (a - b).abs() < 1e-12;
        assert!(close(mean[0], 1002.5) && close(mean[1], -3.5), "{mean:?}");
        assert!(close(mean[2], 7.0) && close(mean[3], 0.0), "{mean:?}");
        assert!(close(spread[0], 1.25f64.sqrt()), "{spread:?}");
        assert!(close(spread[1], 1.25f64.sqrt()), "{spread:?}");
        assert!(close(spread[2], 0.0) && close(spread[3], 0.0), "{spread:?}");
    }

    #[test]
    fn a_period_of_the_longest_length_is_checked_over_all_its_repeats() {
        // A P16 orbit (16 returns 0.5 µm apart) exactly periodic from revolution 60, each
        // return before it 0.3·n µm off. The rule compares the last 3 periods with the ones
        // before them: returns r − 63 … r, so the first clean 64 end at r = 60 + 63 = 123.
        // A ring shorter than 4 periods (48 or 32 returns) would wrap onto the newest
        // returns and settle at 107 or 91.
        let landing = |n: u32| {
            let x = 3.0 + 0.5 * (n % 16) as f64 + if n < 60 { 0.3 * n as f64 } else { 0.0 };
            [x, -1.0, 0.5, 0.2]
        };
        assert_eq!(settles(false, 200, 10.0, 1.0, landing), Some(123));
    }

    #[test]
    fn without_lambda_both_ratios_of_the_misses_bound_the_tail() {
        // A slow approach onto a P1 fixed point of a 20 µm orbit (residual R = 1e-3 µm,
        // return tolerance 0.02 µm, rounding floor 2e-5 µm), x_n = 3 + 2.71·0.99^n: misses
        // of about 0.015 µm shrinking by 0.99 a revolution, a tail of 99 times the last
        // miss — never settled. At revolution 60 the return happens to land 1e-4 µm from
        // the one before: δ₀ = 1e-4, δ₁ = 0.0150, δ₂ = 0.0152. The first ratio δ₀/δ₁ =
        // 0.0067 alone would bound the tail by 6.7e-7 µm and settle it there; the second,
        // δ₁/δ₂ = 0.99, bounds it by δ₀·0.99/0.01 = 0.0099 µm > R: not settled until the
        // next return repeats exactly (the rounding floor), at revolution 61.
        let x = |n: u32| 3.0 + 2.71 * 0.99f64.powi(n as i32);
        let landing = move |n: u32| {
            let v = if n < 60 { x(n) } else { x(59) + 1e-4 };
            [v, -1.0, 0.5, 0.2]
        };
        assert_eq!(settles(false, 100, 10.0, 1.0, landing), Some(61));
        // The misses there, by hand: the numbers the comment uses.
        let miss = |n: u32| (landing(n)[0] - landing(n - 1)[0]).abs();
        assert!((miss(60) - 1e-4).abs() < 1e-12);
        assert!((miss(59) - 0.0150).abs() < 2e-4 && (miss(58) - 0.0152).abs() < 2e-4);
    }

    #[test]
    fn a_return_that_misses_by_more_than_the_tolerance_does_not_settle() {
        // Returns alternating by 0.03 µm about a fixed point of a 20 µm orbit (tolerance
        // 0.02 µm): not P1 — but P2, which repeats exactly.
        let wobble = |n: u32| [3.0 + 0.03 * (n % 2) as f64, 0.0, 0.0, 0.0];
        assert_eq!(
            settles(false, 100, 10.0, 1.0, wobble),
            Some(SETTLE_MIN_REVS - 1)
        );
        // In y, not periodic at all (a drift of 0.03 µm a revolution).
        let drift = |n: u32| [3.0, 0.03 * n as f64, 0.0, 0.0];
        assert_eq!(settles(false, 200, 10.0, 1.0, drift), None);
        // On an orbit ten times larger the drift is within the return tolerance, but its
        // misses do not shrink (ρ = 1): a drift is not settled either.
        assert_eq!(settles(false, 200, 100.0, 1.0, drift), None);
        assert_eq!(settles(true, 200, 100.0, (-0.1f64).exp(), drift), None);
    }

    /// Returns on an irrationally rotating circle of radius `r` about `centre`.
    fn torus(r: f64, centre: f64) -> impl Fn(u32) -> [f64; 4] {
        move |n: u32| {
            let a = n as f64 * 2.399963;
            [centre + r * a.cos(), r * a.sin(), -r * a.sin(), r * a.cos()]
        }
    }

    #[test]
    fn a_torus_settles_only_with_lambda_below_the_chaos_threshold_at_both_ends() {
        // A section repeating every 25 returns (a torus that is never periodic within 16):
        // every window's moments identical, so λ alone decides. Below −0.02/rev (λ = −0.03:
        // G = e^(−0.75) a window) it settles at the end of the second window, revolution
        // 49; in the marginal band (λ = −0.015, G = e^(−0.375) > e^(−0.5)) never; and with a
        // window's growth exactly e^(−0.5) — λ at the threshold, not below it — never.
        let section = |n: u32| {
            let a = std::f64::consts::TAU * (n % 25) as f64 / 25.0;
            [
                3.0 + 2.0 * a.cos(),
                2.0 * a.sin(),
                -2.0 * a.sin(),
                2.0 * a.cos(),
            ]
        };
        let run = |growth: &dyn Fn(u32) -> f64| {
            let mut s = Settle::<f64>::new(true);
            (0..300).find(|&n| {
                let q = section(n);
                s.merge_extremes([q[0] - 10.0, q[0] + 10.0, q[1] - 10.0, q[1] + 10.0]);
                s.end_revolution(n, q, growth(n))
            })
        };
        assert_eq!(run(&|_| (-0.03f64).exp()), Some(49));
        assert_eq!(run(&|_| (-0.015f64).exp()), None);
        let threshold = (-crate::analysis::classify::LAMBDA_CHAOS * SETTLE_WINDOW as f64).exp();
        assert_eq!(run(&|n| if n % 25 == 0 { threshold } else { 1.0 }), None);
        // Just below it, the same window settles.
        let below = threshold * (1.0 - 1e-12);
        assert_eq!(run(&|n| if n % 25 == 0 { below } else { 1.0 }), Some(49));
    }

    #[test]
    fn a_torus_settles_by_its_window_statistics_only_with_a_negative_lambda() {
        // A torus section of radius 2 µm on a 20 µm orbit: windows of 25 returns have the
        // same mean and spread within 2 % of 20 µm (0.4 µm). With λ = −0.3/rev in both
        // windows (G = e^(−7.5) = 5.5e-4 a window, so a change of the means up to 1.8 µm
        // leaves a tail within 1e-3 µm) it settles at the end of the second window
        // (revolution 49, the minimum).
        let strong = (-0.3f64).exp();
        assert_eq!(settles(true, 300, 10.0, strong, torus(2.0, 3.0)), Some(49));
        // The same with λ in the marginal band (−0.01/rev), or chaotic, or not computed:
        // never.
        for (lyapunov, g) in [(true, (-0.01f64).exp()), (true, 1.1), (false, strong)] {
            assert_eq!(
                settles(lyapunov, 300, 10.0, g, torus(2.0, 3.0)),
                None,
                "{g}"
            );
        }
        // A torus whose centre still drifts (the transient), by 8·e^(−0.04n) µm: consecutive
        // windows' means differ by m·(1 − e^(−1)), m the earlier window's mean drift,
        // 8·e^(−0.04·62) ≈ 0.67 µm for revolutions 50–74 (a difference of 0.42 µm, beyond
        // 0.4), 0.25 µm for 75–99 (0.16 µm): settled at the end of the window 100–124.
        let drifting = |n: u32| torus(2.0, 3.0 + 8.0 * (-0.04 * n as f64).exp())(n);
        assert_eq!(settles(true, 400, 10.0, strong, drifting), Some(124));
    }

    #[test]
    fn a_weakly_attracting_torus_settles_only_when_its_means_stop_moving() {
        // λ = −0.05/rev: G = e^(−1.25) = 0.29 a window, so the means may move by at most
        // 1e-3·(1 − G)/G = 2.5e-3 µm between windows. 25 returns of a 2 µm torus (and of a
        // 0.05 µm one) sample it coarsely: their means move by more, window after window —
        // never settled, though the statistics agree within 2 %.
        let weak = (-0.05f64).exp();
        assert_eq!(settles(true, 300, 10.0, weak, torus(2.0, 3.0)), None);
        assert_eq!(settles(true, 300, 10.0, weak, torus(0.05, 3.0)), None);
        // A fixed point approached at that rate, returns 3 + 0.5·e^(−0.05n): the periodic
        // rule's tail δ·ρ/(1 − ρ) is the distance 0.5·e^(−0.05n), within 1e-3 µm from
        // n ≥ 124.3 (the rounding floor, δ ≤ 2e-5 µm, would wait until n ≥ 143). The window
        // rule does not take it first at revolution 124: the window means there still move
        // by 0.5·(e^(−0.05·87) − e^(−0.05·112))·~1 ≈ 4e-3 µm, beyond the 2.5e-3 µm allowed.
        let fixed = |n: u32| [3.0 + 0.5 * (-0.05 * n as f64).exp(), 0.0, 0.0, 0.0];
        assert_eq!(settles(true, 300, 10.0, weak, fixed), Some(125));
        // After an irregular window, the next regular one does not settle alone: a window
        // later it does.
        let mut s = Settle::<f64>::new(true);
        let q = torus(2.0, 3.0);
        let strong = (-0.3f64).exp();
        let at = (0..200).find(|&rev| {
            let (x, y) = (q(rev)[0], q(rev)[1]);
            s.merge_extremes([x - 10.0, x + 10.0, y - 10.0, y + 10.0]);
            let g = if (25..50).contains(&rev) { 1.2 } else { strong };
            s.end_revolution(rev, q(rev), g)
        });
        assert_eq!(at, Some(99));
    }

    #[test]
    fn moments_agree_at_their_tolerance_in_each_coordinate() {
        let a = ([1.0, 2.0, 3.0, 4.0], [0.5, 0.5, 0.5, 0.5]);
        for k in 0..4 {
            for (d, agree) in [(0.09, true), (0.11, false)] {
                let mut b = a;
                b.0[k] += d * if k < 2 { 1.0 } else { 2.0 };
                assert_eq!(
                    moments_agree(&a, &b, 10.0, 20.0, 0.01),
                    agree,
                    "mean {k} {d}"
                );
                let mut b = a;
                b.1[k] -= d * if k < 2 { 1.0 } else { 2.0 };
                assert_eq!(
                    moments_agree(&a, &b, 10.0, 20.0, 0.01),
                    agree,
                    "spread {k} {d}"
                );
            }
        }
    }
}
