// The element laws of a model file in the deviation scaling: the twins of src/rotor/scaled.rs
// `spring`, `ball_bearing` and src/model/rhs.rs `rub_law`, src/rotor/forces.rs
// `sliding_friction`, with the same operations in the same order. A generated model
// (src/gpu/model_wgsl.rs) calls them term by term; `real` is f32 or f64.

// The force of a spring (or, with velocities, a damper) [kxx, kyy, kxy, kyx] on its first
// node at relative displacement d: −k·d.
fn spring(k: vec4<real>, d: vec2<real>) -> vec2<real> {
    return vec2<real>(-(k.x * d.x + k.z * d.y), -(k.w * d.x + k.y * d.y));
}

// max(d, 0)^{3/2}: the Hertz law (Real::pow_3_2_positive).
fn hertz_3_2(d: real) -> real {
    let m = max(d, real(0.0));
    return m * sqrt(m);
}

// The ball bearing's force on its inner node at inner − outer displacement d (docs/model.md
// §2.1): d turned into the cage frame once, the `count` ball directions one pitch rotation
// (pc, ps) apart, opposite balls paired when `paired`, the sum turned back.
fn ball_bearing(hertz: real, r0: real, count: u32, paired: bool, pc: real, ps: real,
                cage: vec2<real>, d: vec2<real>) -> vec2<real> {
    let cc = cage.x;
    let sc = cage.y;
    let x = d.x * cc + d.y * sc;
    let y = d.y * cc - d.x * sc;
    var ec = real(1.0);
    var es = real(0.0);
    var gx = real(0.0);
    var gy = real(0.0);
    for (var j = 0u; j < count; j++) {
        if (j > 0u) {
            let t = ec * pc - es * ps;
            es = es * pc + ec * ps;
            ec = t;
        }
        let p = x * ec + y * es;
        var fj: real;
        if (paired) {
            // At most one of the pair is loaded (r0 ≥ 0): the one on p's side.
            let v = hertz_3_2(abs(p) - r0);
            fj = select(-v, v, p >= real(0.0));
        } else {
            fj = hertz_3_2(p - r0);
        }
        gx += fj * ec;
        gy += fj * es;
    }
    return vec2<real>(-(hertz * (gx * cc - gy * sc)), -(hertz * (gx * sc + gy * cc)));
}

// The rub force on the rotor node at gap d from the rub centre (docs/model.md §2.2),
// branch-free: −kr(1 − δ/r)⁺·(dx − μ dy, μ dx + dy).
fn rub_law(kr: real, delta: real, friction: real, d: vec2<real>) -> vec2<real> {
    let r = sqrt(d.x * d.x + d.y * d.y);
    let factor = kr * max(real(1.0) - delta / r, real(0.0));
    return vec2<real>(-factor * (d.x - friction * d.y), -factor * (friction * d.x + d.y));
}

// The signed friction coefficient on the sliding velocity (docs/model-file.md §Forces):
// f·σ(v), σ(v) = v/√(v² + v_ε²), v = s·ω·R + ḋ·t with t the counter-clockwise tangent.
fn sliding_friction(f: real, surface: real, slip: real, d: vec2<real>, v: vec2<real>) -> real {
    // f32's and f64's smallest normal alike keep 0/0 out at r = 0 (the host's MIN_POSITIVE
    // of its own type).
    let r = max(sqrt(d.x * d.x + d.y * d.y), REAL_MIN_POSITIVE);
    let sliding = surface + (v.y * d.x - v.x * d.y) / r;
    return f * sliding / sqrt(sliding * sliding + slip * slip);
}
