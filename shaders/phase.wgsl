// Shaft and cage angles from integer counters: the twin of src/model/phase.rs.

struct Phase {
    rotor_cos: real,
    rotor_sin: real,
    cage_cos: real,
    cage_sin: real,
}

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

// (cos, sin) of the cage angle at half step `half` of revolution `rev`, from the fixed-point
// clock (PhaseClock::cage_fixed, cage_sincos).
fn cage_at(rev: u32, half: u32) -> vec2<real> {
    let psi = clock.cage0 + fixed_times(clock.rev_high, clock.rev_low16, rev)
        + fixed_times(clock.half_high, clock.half_low16, half);
    let q = (psi + (1u << 29u)) >> 30u;
    let r = i32(psi - (q << 30u));
    return sincos_quadrant(q, real(r) * real(1.4629180792671596e-9));
}

// The cage angle half a step later (Rotation::rotate of PhaseClock::half_steps).
fn cage_rotate(p: vec2<real>) -> vec2<real> {
    return vec2<real>(
        p.x * coef.cage_half_cos - p.y * coef.cage_half_sin,
        p.y * coef.cage_half_cos + p.x * coef.cage_half_sin,
    );
}

// The phase at half step `half` (0 ≤ half ≤ 2N) of revolution `rev` (PhaseClock::phase).
fn phase_at(rev: u32, half: u32) -> Phase {
    let r = rotor[half];
    let c = cage_at(rev, half);
    return Phase(r.x, r.y, c.x, c.y);
}
