// Shaft and cage angles from integer counters: the twin of src/model/phase.rs.

// (cos, sin) of quadrant·π/2 + r, |r| ≤ π/4: Taylor polynomials, no transcendental builtins
// (f64 cos/sin are wrong on lavapipe). Coefficients as in SIN_COEFFS / COS_COEFFS.
fn sincos_quadrant(quadrant: u32, r: real) -> vec2<real> {
    let r2 = r * r;
    var s = real(1.0 / 355687428096000.0);
    s = s * r2 + real(-1.0 / 1307674368000.0);
    s = s * r2 + real(1.0 / 6227020800.0);
    s = s * r2 + real(-1.0 / 39916800.0);
    s = s * r2 + real(1.0 / 362880.0);
    s = s * r2 + real(-1.0 / 5040.0);
    s = s * r2 + real(1.0 / 120.0);
    s = s * r2 + real(-1.0 / 6.0);
    s = s * r2 + real(1.0);
    s = s * r;
    var c = real(-1.0 / 6402373705728000.0);
    c = c * r2 + real(1.0 / 20922789888000.0);
    c = c * r2 + real(-1.0 / 87178291200.0);
    c = c * r2 + real(1.0 / 479001600.0);
    c = c * r2 + real(-1.0 / 3628800.0);
    c = c * r2 + real(1.0 / 40320.0);
    c = c * r2 + real(-1.0 / 720.0);
    c = c * r2 + real(1.0 / 24.0);
    c = c * r2 + real(-1.0 / 2.0);
    c = c * r2 + real(1.0);
    switch (quadrant & 3u) {
        case 0u: { return vec2<real>(c, s); }
        case 1u: { return vec2<real>(-s, c); }
        case 2u: { return vec2<real>(-c, -s); }
        default: { return vec2<real>(s, -c); }
    }
}

// count · increment in 32-bit fixed point (FixedIncrement::times), exact for every u32
// count: the low part split at 2^16 so that no product overflows.
fn fixed_times(high: u32, low16: u32, count: u32) -> u32 {
    return count * high + (count >> 16u) * low16 + (((count & 0xffffu) * low16) >> 16u);
}

// One cage's integer clock (src/model/phase.rs `PhaseClock`: its phase and its rates per
// revolution and per half step, in fixed point).
struct CageClock {
    cage0: u32,
    rev_high: u32,
    rev_low16: u32,
    half_high: u32,
    half_low16: u32,
}

// (cos, sin) of the cage angle of clock `k` at half step `half` of revolution `rev`
// (PhaseClock::cage_fixed, cage_sincos).
fn cage_at(k: CageClock, rev: u32, half: u32) -> vec2<real> {
    let psi = k.cage0 + fixed_times(k.rev_high, k.rev_low16, rev)
        + fixed_times(k.half_high, k.half_low16, half);
    let q = (psi + (1u << 29u)) >> 30u;
    let r = i32(psi - (q << 30u));
    return sincos_quadrant(q, real(r) * real(1.4629180792671596e-9));
}

// The angle (cos, sin) p turned by the rotation (cos, sin) t (Rotation::rotate: a cage or the
// rotor half a step later).
fn rotate_by(p: vec2<real>, t: vec2<real>) -> vec2<real> {
    return vec2<real>(p.x * t.x - p.y * t.y, p.y * t.x + p.x * t.y);
}
