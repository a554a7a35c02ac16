//! The right-hand side of the 32 state equations (docs/model.md §2), written once.
//!
//! The state is `y = [u, w]`, 16 coordinates and their rates, in a chosen [`Scaling`]:
//! `u = (q − q_ref)/L`, `w = du/dτ` with `τ = ωs·t`. Two scalings are used:
//!
//! * **SI** (`L = 1 m`, `ωs = 1 rad/s`, `q_ref = 0`): the equations exactly as printed, with
//!   absolute coordinates in metres and time in seconds.
//! * **Deviation** (`L = 1 µm`, `ωs = ω`, `q_ref` = static equilibrium; docs/model.md §8.3): `u` is
//!   the deviation from static equilibrium in µm and one revolution is `τ = 2π`. Every
//!   quantity is O(1e-3 … 1e3), which is what makes float32 adequate. The GPU kernels and
//!   the CPU twin use this form.
//!
//! Both are the same function with different [`Coeffs`]; `tests/` checks that they agree to
//! 1e-12 in f64. The shader `shaders/model.wgsl` transcribes [`forces`] line by line.

use super::params::{Params, RubReference};
use super::real::{Lanes, Real};

/// Number of generalised coordinates (docs/model.md §1).
pub const NQ: usize = 16;
/// Number of states.
pub const NY: usize = 2 * NQ;

/// Coordinate indices (docs/model.md §1): x at even, y at odd positions.
pub mod dof {
    pub const XRP: usize = 0;
    pub const YRP: usize = 1;
    pub const XRR: usize = 2;
    pub const YRR: usize = 3;
    pub const XRL: usize = 4;
    pub const YRL: usize = 5;
    pub const XWR: usize = 6;
    pub const YWR: usize = 7;
    pub const XWL: usize = 8;
    pub const YWL: usize = 9;
    pub const XBR: usize = 10;
    pub const YBR: usize = 11;
    pub const XBL: usize = 12;
    pub const YBL: usize = 13;
    pub const XC: usize = 14;
    pub const YC: usize = 15;
    /// Names for tables and CSV headers, in index order.
    pub const NAMES: [&str; super::NQ] = [
        "xrp", "yrp", "xrR", "yrR", "xrL", "yrL", "xwR", "ywR", "xwL", "ywL", "xbR", "ybR", "xbL",
        "ybL", "xc", "yc",
    ];
}

/// The eight bodies; coordinate `i` belongs to body `i / 2`.
pub const BODY_NAMES: [&str; 8] = [
    "disk",
    "rotor at right bearing",
    "rotor at left bearing",
    "outer race right",
    "outer race left",
    "housing right",
    "housing left",
    "stator",
];

/// Shaft and cage angles at one instant, as (cos, sin) pairs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Phase<T> {
    /// Rotor angle ωt (drives the imbalance, seed eq. 1).
    pub rotor_cos: T,
    pub rotor_sin: T,
    /// Angle θ_1 of ball 1 (seed eq. 6, docs/model.md §2.1).
    pub cage_cos: T,
    pub cage_sin: T,
}

impl Phase<f64> {
    /// From the angles in radians (continuous-time integrators).
    pub fn from_angles(rotor: f64, cage: f64) -> Self {
        Phase {
            rotor_cos: rotor.cos(),
            rotor_sin: rotor.sin(),
            cage_cos: cage.cos(),
            cage_sin: cage.sin(),
        }
    }
}

impl<T: Real> Phase<T> {
    pub fn cast<U: Real>(self, f: impl Fn(T) -> U) -> Phase<U> {
        Phase {
            rotor_cos: f(self.rotor_cos),
            rotor_sin: f(self.rotor_sin),
            cage_cos: f(self.cage_cos),
            cage_sin: f(self.cage_sin),
        }
    }
}

/// The change of variables `u = (q − q_ref)/L`, `τ = ωs t`.
#[derive(Clone, Debug, PartialEq)]
pub struct Scaling {
    /// Length unit L [m].
    pub length: f64,
    /// Time rate ωs [rad/s]: τ = ωs·t.
    pub rate: f64,
    /// Reference configuration q_ref [m] (the origin of u).
    pub reference: [f64; NQ],
    /// Rub reference centre ρ0 of disk − stator [m] (docs/model.md §4).
    pub rub_centre: [f64; 2],
}

impl Scaling {
    /// Absolute SI coordinates: L = 1 m, τ = t.
    pub fn si(rub_centre: [f64; 2]) -> Self {
        Scaling {
            length: 1.0,
            rate: 1.0,
            reference: [0.0; NQ],
            rub_centre,
        }
    }

    /// Deviation from `reference` in µm, with τ = ω t (docs/model.md §8.3).
    pub fn deviation(speed: f64, reference: [f64; NQ], rub_centre: [f64; 2]) -> Self {
        Scaling {
            length: 1e-6,
            rate: speed,
            reference,
            rub_centre,
        }
    }

    /// Absolute coordinates [m] of a scaled state's positions.
    pub fn to_si_q(&self, u: &[f64]) -> [f64; NQ] {
        std::array::from_fn(|i| self.reference[i] + self.length * u[i])
    }

    /// A scaled state from an SI state `[q (m), q̇ (m/s)]`.
    pub fn from_si(&self, y_si: &[f64; NY]) -> [f64; NY] {
        std::array::from_fn(|i| {
            if i < NQ {
                (y_si[i] - self.reference[i]) / self.length
            } else {
                y_si[i] / (self.length * self.rate)
            }
        })
    }

    /// An SI state from a scaled one.
    pub fn to_si(&self, y: &[f64; NY]) -> [f64; NY] {
        std::array::from_fn(|i| {
            if i < NQ {
                self.reference[i] + self.length * y[i]
            } else {
                y[i] * self.length * self.rate
            }
        })
    }
}

/// The coefficients of [`forces`] in one scaling. Forces come out in newtons.
///
/// Support arrays are ordered `[RH, RV, LH, LV]` (right/left bearing, horizontal/vertical);
/// stator arrays `[H, V]`. Keep in sync with `struct Coeffs` in `shaders/model.wgsl`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Coeffs<T> {
    /// 1/(m L ωs²) per body (the factor from force to scaled acceleration).
    pub inv_mass: [T; 8],
    /// Shaft stiffness k·L [N per unit u].
    pub k: T,
    pub kt: [T; 4],
    pub kf: [T; 4],
    pub kc: [T; 2],
    /// Damping c·L·ωs [N per unit w].
    pub c: T,
    pub crb: T,
    pub ct: [T; 4],
    pub cf: [T; 4],
    pub cc: [T; 2],
    /// Hertz constant Cb·L^1.5 [N].
    pub hertz: T,
    /// Bearing clearance r0/L.
    pub r0: T,
    /// Static inner − outer race offset /L, `[xR, yR, xL, yL]`.
    pub bearing_offset: [T; 4],
    /// Ball directions in the cage frame.
    pub balls: Balls<T>,
    /// Rub stiffness kr·L [N per unit u].
    pub kr: T,
    /// Rub clearance δ/L.
    pub delta: T,
    /// Signed friction coefficient s·f (docs/model.md §2.2).
    pub friction: T,
    /// (q_ref disk − q_ref stator − ρ0)/L: where u = 0 sits relative to the rub centre.
    pub rub_offset: [T; 2],
    /// Imbalance force amplitude mrp·e·ω² [N] (seed eq. 1).
    pub unbalance: T,
    /// Constant forces at u = 0 [N]: the linear springs at q_ref plus gravity.
    pub bias: [T; NQ],
    /// A speed ramp's constants [ω0², 2α, 1/ωr, α, m e] (docs/model.md §10, `ramp::RampCoeffs`);
    /// zero at constant speed.
    pub ramp: [T; 5],
}

/// Gravity force on every coordinate [N] (−m g in each y equation, docs/model.md §1).
fn gravity_forces(p: &Params) -> [f64; NQ] {
    let masses = body_masses(p);
    let g = if p.gravity { p.g } else { 0.0 };
    std::array::from_fn(|i| if i % 2 == 1 { -masses[i / 2] * g } else { 0.0 })
}

/// Masses of the eight bodies, in [`BODY_NAMES`] order.
pub fn body_masses(p: &Params) -> [f64; 8] {
    [p.mrp, p.mr_r, p.mr_l, p.mw_r, p.mw_l, p.mb_r, p.mb_l, p.mc]
}

impl Coeffs<f64> {
    /// The coefficients of `params` at rotor speed `speed` [rad/s] in `scaling`.
    pub fn new(p: &Params, speed: f64, scaling: &Scaling) -> Self {
        let l = scaling.length;
        let ws = scaling.rate;
        let masses = body_masses(p);
        let damp = |c: f64| c * l * ws;
        let r = &scaling.reference;
        let mut coeffs = Coeffs {
            inv_mass: masses.map(|m| 1.0 / (m * l * ws * ws)),
            k: p.k * l,
            kt: [p.kt_rh, p.kt_rv, p.kt_lh, p.kt_lv].map(|k| k * l),
            kf: [p.kf_rh, p.kf_rv, p.kf_lh, p.kf_lv].map(|k| k * l),
            kc: [p.kc_h, p.kc_v].map(|k| k * l),
            c: damp(p.c),
            crb: damp(p.crb),
            ct: [p.ct_rh, p.ct_rv, p.ct_lh, p.ct_lv].map(damp),
            cf: [p.cf_rh, p.cf_rv, p.cf_lh, p.cf_lv].map(damp),
            cc: [p.cc_h, p.cc_v].map(damp),
            hertz: p.cb * l.powf(1.5),
            r0: p.r0 / l,
            bearing_offset: [
                (r[dof::XRR] - r[dof::XWR]) / l,
                (r[dof::YRR] - r[dof::YWR]) / l,
                (r[dof::XRL] - r[dof::XWL]) / l,
                (r[dof::YRL] - r[dof::YWL]) / l,
            ],
            balls: Balls::new(p.nb),
            kr: p.kr * l,
            delta: p.delta / l,
            friction: p.friction_sign as f64 * p.f,
            rub_offset: [
                (r[dof::XRP] - r[dof::XC] - scaling.rub_centre[0]) / l,
                (r[dof::YRP] - r[dof::YC] - scaling.rub_centre[1]) / l,
            ],
            unbalance: p.mrp * p.e * speed * speed,
            bias: gravity_forces(p),
            ramp: [0.0; 5],
        };
        // The linear springs at q_ref, evaluated in SI units (L = 1): K·q_ref.
        let si = Coeffs {
            bias: [0.0; NQ],
            ..coeffs.with_length_scale(1.0 / l)
        };
        let mut y_ref = [0.0; NY];
        y_ref[..NQ].copy_from_slice(r);
        let springs = linear_forces(&si, &y_ref);
        for (b, s) in coeffs.bias.iter_mut().zip(springs) {
            *b += s;
        }
        coeffs
    }

    /// The same stiffnesses with lengths measured in a unit `factor` times longer.
    fn with_length_scale(&self, factor: f64) -> Self {
        let s = |x: f64| x * factor;
        Coeffs {
            k: s(self.k),
            kt: self.kt.map(s),
            kf: self.kf.map(s),
            kc: self.kc.map(s),
            ..*self
        }
    }

    /// Converts every coefficient to another number type (f32 for the twin and the GPU).
    pub fn cast<T: Real>(&self) -> Coeffs<T> {
        Coeffs::rebuild(&self.balls, |field| T::from_f64(field(self)))
    }

    /// One instance's coefficients per lane (lane i from `sets[i]`, the last set repeated
    /// when there are fewer sets than lanes), rounded as [`Coeffs::cast`] rounds them. The
    /// ball directions, shared by a batch, come from the first set.
    pub fn pack<T: Lanes>(sets: &[&Coeffs<f64>]) -> Coeffs<T> {
        let set = |i: usize| sets[i.min(sets.len() - 1)];
        Coeffs::rebuild(&sets[0].balls, |field| {
            T::from_scalars(|i| T::Scalar::from_f64(field(set(i))))
        })
    }

    /// A coefficient set in another number type: each coefficient is `value(field)`, where
    /// `field` reads that coefficient from a set in f64.
    fn rebuild<T: Real>(
        balls: &Balls<f64>,
        value: impl Fn(&dyn Fn(&Coeffs<f64>) -> f64) -> T,
    ) -> Coeffs<T> {
        let v = &value;
        fn array<T, const N: usize>(
            v: &impl Fn(&dyn Fn(&Coeffs<f64>) -> f64) -> T,
            get: impl Fn(&Coeffs<f64>) -> &[f64; N],
        ) -> [T; N] {
            std::array::from_fn(|j| v(&|c| get(c)[j]))
        }
        Coeffs {
            inv_mass: array(v, |c| &c.inv_mass),
            k: v(&|c| c.k),
            kt: array(v, |c| &c.kt),
            kf: array(v, |c| &c.kf),
            kc: array(v, |c| &c.kc),
            c: v(&|c| c.c),
            crb: v(&|c| c.crb),
            ct: array(v, |c| &c.ct),
            cf: array(v, |c| &c.cf),
            cc: array(v, |c| &c.cc),
            hertz: v(&|c| c.hertz),
            r0: v(&|c| c.r0),
            bearing_offset: array(v, |c| &c.bearing_offset),
            balls: balls.cast(T::from_f64),
            kr: v(&|c| c.kr),
            delta: v(&|c| c.delta),
            friction: v(&|c| c.friction),
            rub_offset: array(v, |c| &c.rub_offset),
            unbalance: v(&|c| c.unbalance),
            bias: array(v, |c| &c.bias),
            ramp: array(v, |c| &c.ramp),
        }
    }
}

/// The deviation-form coefficients of `p` at `speed` [rad/s] about its static equilibrium
/// `eq` (docs/model.md §8.3): what every fixed-step path and the RKF45 reference integrate.
pub fn deviation_coeffs(p: &Params, eq: &super::Equilibrium, speed: f64) -> Coeffs<f64> {
    let scaling = Scaling::deviation(speed, eq.q, rub_centre_for(p, eq.rub_centre));
    Coeffs::new(p, speed, &scaling)
}

/// Rub reference centre used when no static equilibrium applies.
pub fn rub_centre_for(p: &Params, static_centre: [f64; 2]) -> [f64; 2] {
    match (p.rub_reference, p.gravity) {
        (RubReference::Static, true) => static_centre,
        _ => [0.0, 0.0],
    }
}

/// Forces of the shaft, support, stator and damper elements at u (no bias): the linear
/// terms of every equation of docs/model.md §2, with the element signs as printed.
#[inline(always)]
pub fn linear_forces<T: Real>(c: &Coeffs<T>, y: &[T; NY]) -> [T; NQ] {
    let u = |i: usize| y[i];
    let w = |i: usize| y[NQ + i];
    let mut f = [T::zero(); NQ];
    for a in 0..2 {
        // a = 0: x (H) equations, a = 1: y (V) equations.
        let (rp, r_r, r_l, w_r, w_l, b_r, b_l, st) =
            (a, 2 + a, 4 + a, 6 + a, 8 + a, 10 + a, 12 + a, 14 + a);
        // Shaft: k(xrp − xrR) + k(xrp − xrL) on the disk, k(xrs − xrp) on each station.
        let shaft_r = c.k * (u(rp) - u(r_r));
        let shaft_l = c.k * (u(rp) - u(r_l));
        f[rp] = -shaft_r - shaft_l - c.c * w(rp);
        f[r_r] = shaft_r - c.crb * w(r_r);
        f[r_l] = shaft_l - c.crb * w(r_l);
        // Flexible support + SFD between outer race and housing: kt(xw − xb) + ct(ẋw − ẋb).
        let sup_r = c.kt[a] * (u(w_r) - u(b_r)) + c.ct[a] * (w(w_r) - w(b_r));
        let sup_l = c.kt[2 + a] * (u(w_l) - u(b_l)) + c.ct[2 + a] * (w(w_l) - w(b_l));
        // Housing − stator: kf(xb − xc) + cf(ẋb − ẋc).
        let hs_r = c.kf[a] * (u(b_r) - u(st)) + c.cf[a] * (w(b_r) - w(st));
        let hs_l = c.kf[2 + a] * (u(b_l) - u(st)) + c.cf[2 + a] * (w(b_l) - w(st));
        f[w_r] = -sup_r;
        f[w_l] = -sup_l;
        f[b_r] = sup_r - hs_r;
        f[b_l] = sup_l - hs_l;
        // Stator on the foundation: kc·xc + cc·ẋc.
        f[st] = hs_r + hs_l - c.kc[a] * u(st) - c.cc[a] * w(st);
    }
    f
}

/// The ball directions e_j = (cos 2πj/Nb, sin 2πj/Nb) in the cage frame, as the pitch
/// rotation that takes e_j to e_{j+1}: e_0 = (1, 0) and each next direction by one rotation,
/// exactly as the kernel builds them (`shaders/model.wgsl` `bearing_forces`; on software
/// adapters a table load is an 8-lane gather, so the kernel rotates and the CPU does the same).
///
/// For even Nb ball j + Nb/2 is opposite ball j (e → −e), so only the first half is visited
/// and each direction stands for the pair (`paired`): the projection p = Δ·e_j is computed
/// once for both. Keep in sync with the pipeline constants of `shaders/common.wgsl`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Balls<T> {
    /// Number of directions visited (Nb/2 when paired, else Nb).
    pub count: u32,
    pub paired: bool,
    /// The rotation by the pitch 2π/Nb between neighbouring directions.
    pub pitch_cos: T,
    pub pitch_sin: T,
}

impl Balls<f64> {
    pub fn new(nb: u32) -> Self {
        let paired = nb.is_multiple_of(2);
        let pitch = std::f64::consts::TAU / nb as f64;
        Balls {
            count: if paired { nb / 2 } else { nb },
            paired,
            pitch_cos: pitch.cos(),
            pitch_sin: pitch.sin(),
        }
    }
}

impl<T: Real> Balls<T> {
    /// The same ball set with its pitch rotation in another number type.
    pub fn cast<U: Real>(&self, f: impl Fn(T) -> U) -> Balls<U> {
        Balls {
            count: self.count,
            paired: self.paired,
            pitch_cos: f(self.pitch_cos),
            pitch_sin: f(self.pitch_sin),
        }
    }
}

/// Ball-bearing forces on the outer races of both bearings, seed eqs. 4–10 (docs/model.md §2.1):
/// `δ_j = Δx cos θ_j + Δy sin θ_j − r0`, `F = Cb Σ max(δ_j, 0)^{3/2} (cos θ_j, sin θ_j)`,
/// with Δ = `d` the inner-race displacement relative to the outer race `[xR, yR, xL, yL]`.
/// The inner races get −F.
///
/// Evaluated in the cage frame: with θ_j = θ_1 + 2π(j−1)/Nb, Δ·n_j = (R(−θ_1)Δ)·e_j, so Δ
/// is rotated once, the ball directions e_j are constants, and the sum is rotated back.
#[inline(always)]
pub fn bearing_forces<T: Real>(c: &Coeffs<T>, ph: &Phase<T>, d: [T; 4]) -> [T; 4] {
    let (cc, sc) = (ph.cage_cos, ph.cage_sin);
    // Δ in the cage frame, both bearings.
    let (xr, yr) = (d[0] * cc + d[1] * sc, d[1] * cc - d[0] * sc);
    let (xl, yl) = (d[2] * cc + d[3] * sc, d[3] * cc - d[2] * sc);
    let mut g = [T::zero(); 4];
    let b = &c.balls;
    let r0 = c.r0;
    // Net load along e_j of the ball at e_j (and, paired, of its opposite ball at −e_j).
    let load = |p: T| {
        if b.paired {
            // At most one of the pair is loaded (r0 ≥ 0): the one on p's side.
            (p.abs() - r0).pow_3_2_positive().copysign(p)
        } else {
            (p - r0).pow_3_2_positive()
        }
    };
    // e_0 = (1, 0); each next direction one pitch rotation on (the kernel's order).
    let (pc, ps) = (b.pitch_cos, b.pitch_sin);
    let (mut ec, mut es) = (T::from_f64(1.0), T::zero());
    for j in 0..b.count {
        if j > 0 {
            let t = ec * pc - es * ps;
            es = es * pc + ec * ps;
            ec = t;
        }
        let fr = load(xr * ec + yr * es);
        let fl = load(xl * ec + yl * es);
        g[0] += fr * ec;
        g[1] += fr * es;
        g[2] += fl * ec;
        g[3] += fl * es;
    }
    // Back to the fixed frame, times Cb.
    let h = c.hertz;
    [
        h * (g[0] * cc - g[1] * sc),
        h * (g[0] * sc + g[1] * cc),
        h * (g[2] * cc - g[3] * sc),
        h * (g[2] * sc + g[3] * cc),
    ]
}

/// Disk − stator displacement relative to the rub centre, in units of L (docs/model.md §2.2).
#[inline(always)]
pub fn rub_gap<T: Real>(c: &Coeffs<T>, y: &[T; NY]) -> (T, T) {
    (
        y[dof::XRP] - y[dof::XC] + c.rub_offset[0],
        y[dof::YRP] - y[dof::YC] + c.rub_offset[1],
    )
}

/// Rub force on the disk, seed eqs. 2–3 with friction sign s (docs/model.md §2.2):
/// `P = −kr(1 − δ/r)·(dx − s f dy, s f dx + dy)` for r > δ, else 0. Written branch-free:
/// `max(1 − δ/r, 0)` is zero inside the clearance (and at r = 0).
#[inline(always)]
pub fn rub_force<T: Real>(c: &Coeffs<T>, dx: T, dy: T) -> (T, T) {
    let [px, py] = rub_law(c.kr, c.delta, c.friction, dx, dy);
    (px, py)
}

/// The law of [`rub_force`] for any rub: stiffness `kr`, clearance `delta`, signed friction
/// coefficient `friction` = s·f, at (dx, dy) from the rub centre (the model files' rubs use
/// it too, `rotor::scaled`).
#[inline(always)]
pub fn rub_law<T: Real>(kr: T, delta: T, friction: T, dx: T, dy: T) -> [T; 2] {
    let r = (dx * dx + dy * dy).sqrt();
    let factor = kr * (T::from_f64(1.0) - delta / r).max(T::zero());
    [
        -factor * (dx - friction * dy),
        -factor * (friction * dx + dy),
    ]
}

/// All generalised forces [N] of docs/model.md §2 at state y and phase ph, at constant speed.
#[inline(always)]
pub fn forces<T: Real>(c: &Coeffs<T>, ph: &Phase<T>, y: &[T; NY]) -> [T; NQ] {
    let imbalance = (c.unbalance * ph.rotor_cos, c.unbalance * ph.rotor_sin);
    forces_with(c, ph, y, imbalance)
}

/// [`forces`] with the imbalance force on the disk given (a speed ramp's, docs/model.md §10).
#[inline(always)]
pub fn forces_with<T: Real>(
    c: &Coeffs<T>,
    ph: &Phase<T>,
    y: &[T; NY],
    imbalance: (T, T),
) -> [T; NQ] {
    use dof::*;
    let mut f = linear_forces(c, y);
    for (fi, b) in f.iter_mut().zip(&c.bias) {
        *fi += *b;
    }
    let [fx_r, fy_r, fx_l, fy_l] = bearing_forces(
        c,
        ph,
        [
            y[XRR] - y[XWR] + c.bearing_offset[0],
            y[YRR] - y[YWR] + c.bearing_offset[1],
            y[XRL] - y[XWL] + c.bearing_offset[2],
            y[YRL] - y[YWL] + c.bearing_offset[3],
        ],
    );
    f[XRR] -= fx_r;
    f[YRR] -= fy_r;
    f[XWR] += fx_r;
    f[YWR] += fy_r;
    f[XRL] -= fx_l;
    f[YRL] -= fy_l;
    f[XWL] += fx_l;
    f[YWL] += fy_l;
    let (gx, gy) = rub_gap(c, y);
    let (px, py) = rub_force(c, gx, gy);
    f[XRP] += px + imbalance.0;
    f[YRP] += py + imbalance.1;
    f[XC] -= px;
    f[YC] -= py;
    f
}

/// The force on the stator (casing) [N], its equation of docs/model.md §2: the housing–stator
/// springs and dampers, the foundation kc·xc + cc·ẋc, the constant forces at u = 0 and the
/// rub reaction −P. The velocities are scaled by `rate` (a ramp's k = ω/ωr, 1 at constant
/// speed), as the forces see them; F·inv_mass[7]·L·ωr² is then the stator acceleration in
/// m/s² (what a casing accelerometer measures). The kernel's twin is `stator_force` in
/// `shaders/model.wgsl`.
#[inline(always)]
pub fn stator_force<T: Real>(c: &Coeffs<T>, y: &[T; NY], rate: T) -> (T, T) {
    use dof::*;
    let u = |i: usize| y[i];
    let w = |i: usize| y[NQ + i];
    let axis = |a: usize| {
        let st = XC + a;
        let hs_r = c.kf[a] * (u(XBR + a) - u(st)) + c.cf[a] * (w(XBR + a) - w(st)) * rate;
        let hs_l = c.kf[2 + a] * (u(XBL + a) - u(st)) + c.cf[2 + a] * (w(XBL + a) - w(st)) * rate;
        hs_r + hs_l - c.kc[a] * u(st) - c.cc[a] * w(st) * rate + c.bias[st]
    };
    let (gx, gy) = rub_gap(c, y);
    let (px, py) = rub_force(c, gx, gy);
    (axis(0) - px, axis(1) - py)
}

/// dy/dτ = [w, M⁻¹ F / (L ωs²)]: the 32 state equations of docs/model.md §2.
#[inline(always)]
pub fn rhs<T: Real>(c: &Coeffs<T>, ph: &Phase<T>, y: &[T; NY], dy: &mut [T; NY]) {
    let f = forces(c, ph, y);
    for i in 0..NQ {
        dy[i] = y[NQ + i];
        dy[NQ + i] = f[i] * c.inv_mass[i / 2];
    }
}

/// dy/dφ under a speed ramp (docs/model.md §10, `ramp`): the forces see the velocities k·w, and
/// dw/dφ = F·inv_mass/k² − (α/ω²)·w.
#[inline(always)]
pub fn rhs_ramp<T: Real>(
    c: &Coeffs<T>,
    ph: &Phase<T>,
    drive: &super::ramp::Drive<T>,
    y: &[T; NY],
    dy: &mut [T; NY],
) {
    let mut fast = *y;
    for v in &mut fast[NQ..] {
        *v = *v * drive.k;
    }
    let f = forces_with(c, ph, &fast, drive.imbalance);
    for i in 0..NQ {
        dy[i] = y[NQ + i];
        dy[NQ + i] = f[i] * c.inv_mass[i / 2] * drive.inv_k2 - drive.drag * y[NQ + i];
    }
}

#[cfg(test)]
mod tests;
