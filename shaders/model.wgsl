// The 32 state equations (docs/model.md §2) in the deviation scaling: the twin of
// src/model/rhs.rs `forces` and `rhs`, with the same operations in the same order.
// Each body's (x, y) pair is a vec2 so that no array is indexed at run time (software
// adapters turn run-time-indexed private arrays into slow gathers).

// The 32 states: positions u and rates w = du/dτ of the eight bodies (docs/model.md §1),
// named by the paper's symbols as src/model/rhs.rs `dof` names them: rp the disk (xrp, yrp),
// rR/rL the rotor at the right/left bearing (inner race), wR/wL the outer races, bR/bL the
// bearing housings, c the stator (casing); v_ the rates.
struct State {
    rp: vec2<real>,
    rR: vec2<real>,
    rL: vec2<real>,
    wR: vec2<real>,
    wL: vec2<real>,
    bR: vec2<real>,
    bL: vec2<real>,
    c: vec2<real>,
    v_rp: vec2<real>,
    v_rR: vec2<real>,
    v_rL: vec2<real>,
    v_wR: vec2<real>,
    v_wL: vec2<real>,
    v_bR: vec2<real>,
    v_bL: vec2<real>,
    v_c: vec2<real>,
}

// y + a·x, field by field (the RK4 stage combinations).
fn axpy(a: real, x: State, y: State) -> State {
    return State(
        y.rp + a * x.rp, y.rR + a * x.rR, y.rL + a * x.rL,
        y.wR + a * x.wR, y.wL + a * x.wL,
        y.bR + a * x.bR, y.bL + a * x.bL, y.c + a * x.c,
        y.v_rp + a * x.v_rp, y.v_rR + a * x.v_rR, y.v_rL + a * x.v_rL,
        y.v_wR + a * x.v_wR, y.v_wL + a * x.v_wL,
        y.v_bR + a * x.v_bR, y.v_bL + a * x.v_bL,
        y.v_c + a * x.v_c,
    );
}

// max(d, 0)^{3/2}: the Hertz law (Real::pow_3_2_positive).
fn pow_3_2_positive(d: real) -> real {
    let m = max(d, real(0.0));
    return m * sqrt(m);
}

// Net load along a ball direction with projection p (bearing_forces' `load`).
fn ball_load(p: real) -> real {
    if (BALLS_PAIRED) {
        // At most one ball of an opposite pair is loaded (r0 ≥ 0): the one on p's side.
        let v = pow_3_2_positive(abs(p) - coef.r0);
        return select(-v, v, p >= real(0.0));
    }
    return pow_3_2_positive(p - coef.r0);
}

// Ball-bearing forces on both outer races, seed eqs. 4–10 (docs/model.md §2.1), in the cage
// frame; d = inner − outer race displacement [xR, yR, xL, yL]. Returns [FxR, FyR, FxL, FyL].
fn bearing_forces(ph: Phase, d: vec4<real>) -> vec4<real> {
    let cc = ph.cage_cos;
    let sc = ph.cage_sin;
    let xr = d.x * cc + d.y * sc;
    let yr = d.y * cc - d.x * sc;
    let xl = d.z * cc + d.w * sc;
    let yl = d.w * cc - d.z * sc;
    var g = vec4<real>(real(0.0));
    // Ball directions e_j by rotating e_0 = (1, 0) by the pitch (rhs.rs `Balls`, the same
    // rotation on the CPU): no table loads (on software adapters each load of a table entry
    // is an 8-lane gather).
    var ec = real(1.0);
    var es = real(0.0);
    let pc = BALL_PITCH_COS;
    let ps = BALL_PITCH_SIN;
    for (var j = 0u; j < BALL_DIRECTIONS; j++) {
        if (j > 0u) {
            let t = ec * pc - es * ps;
            es = es * pc + ec * ps;
            ec = t;
        }
        let fr = ball_load(xr * ec + yr * es);
        let fl = ball_load(xl * ec + yl * es);
        g += vec4<real>(fr * ec, fr * es, fl * ec, fl * es);
    }
    let h = coef.hertz;
    return vec4<real>(
        h * (g.x * cc - g.y * sc),
        h * (g.x * sc + g.y * cc),
        h * (g.z * cc - g.w * sc),
        h * (g.z * sc + g.w * cc),
    );
}

// Rub force on the disk, seed eqs. 2–3 with friction sign s (docs/model.md §2.2), branch-free.
fn rub_force(g: vec2<real>) -> vec2<real> {
    let r = sqrt(g.x * g.x + g.y * g.y);
    let factor = coef.kr * max(real(1.0) - coef.delta / r, real(0.0));
    return vec2<real>(-factor * (g.x - coef.friction * g.y), -factor * (coef.friction * g.x + g.y));
}

fn pair(a: real, b: real) -> vec2<real> {
    return vec2<real>(a, b);
}

// The generalised forces [N] on the eight bodies (rhs.rs `forces_with`).
struct Forces {
    rp: vec2<real>,
    rR: vec2<real>,
    rL: vec2<real>,
    wR: vec2<real>,
    wL: vec2<real>,
    bR: vec2<real>,
    bL: vec2<real>,
    c: vec2<real>,
}

// The drive of one RK4 stage of a ramp (src/model/ramp.rs `Drive`).
struct Drive {
    k: real,
    inv_k2: real,
    drag: real,
    imbalance: vec2<real>,
}

// Drive::at: ω² = ω0² + 2αφ, k = ω/ωr, 1/k², α/ω², m e (ω² cos φ + α sin φ, ω² sin φ − α cos φ).
fn drive_at(phi: real, rc: real, rs: real) -> Drive {
    let w2 = max(coef.ramp[0] + coef.ramp[1] * phi, real(0.0));
    let w = sqrt(w2);
    let k = w * coef.ramp[2];
    return Drive(k, real(1.0) / (k * k), coef.ramp[3] / w2,
        vec2<real>(coef.ramp[4] * (w2 * rc + coef.ramp[3] * rs), coef.ramp[4] * (w2 * rs - coef.ramp[3] * rc)));
}

// dy/dτ of the 32 states at constant speed (docs/model.md §2; rhs.rs `rhs`).
fn rhs(s: State, ph: Phase) -> State {
    let f = forces_with(s, ph, coef.unbalance * pair(ph.rotor_cos, ph.rotor_sin));
    return State(
        s.v_rp, s.v_rR, s.v_rL, s.v_wR, s.v_wL, s.v_bR, s.v_bL,
        s.v_c,
        f.rp * coef.inv_mass[0], f.rR * coef.inv_mass[1], f.rL * coef.inv_mass[2],
        f.wR * coef.inv_mass[3], f.wL * coef.inv_mass[4], f.bR * coef.inv_mass[5],
        f.bL * coef.inv_mass[6], f.c * coef.inv_mass[7],
    );
}

// dy/dφ under a speed ramp (docs/model.md §10; rhs.rs `rhs_ramp`): the forces see k·w and
// dw/dφ = F·inv_mass/k² − (α/ω²)·w.
fn rhs_ramp(s: State, ph: Phase, d: Drive) -> State {
    var fast = s;
    fast.v_rp = s.v_rp * d.k;
    fast.v_rR = s.v_rR * d.k;
    fast.v_rL = s.v_rL * d.k;
    fast.v_wR = s.v_wR * d.k;
    fast.v_wL = s.v_wL * d.k;
    fast.v_bR = s.v_bR * d.k;
    fast.v_bL = s.v_bL * d.k;
    fast.v_c = s.v_c * d.k;
    let f = forces_with(fast, ph, d.imbalance);
    return State(
        s.v_rp, s.v_rR, s.v_rL, s.v_wR, s.v_wL, s.v_bR, s.v_bL,
        s.v_c,
        f.rp * coef.inv_mass[0] * d.inv_k2 - d.drag * s.v_rp,
        f.rR * coef.inv_mass[1] * d.inv_k2 - d.drag * s.v_rR,
        f.rL * coef.inv_mass[2] * d.inv_k2 - d.drag * s.v_rL,
        f.wR * coef.inv_mass[3] * d.inv_k2 - d.drag * s.v_wR,
        f.wL * coef.inv_mass[4] * d.inv_k2 - d.drag * s.v_wL,
        f.bR * coef.inv_mass[5] * d.inv_k2 - d.drag * s.v_bR,
        f.bL * coef.inv_mass[6] * d.inv_k2 - d.drag * s.v_bL,
        f.c * coef.inv_mass[7] * d.inv_k2 - d.drag * s.v_c,
    );
}

// The force on the stator [N] (docs/model.md §2; rhs.rs `stator_force`): housing–stator springs
// and dampers, the foundation, the constant forces and the rub reaction, the velocities at
// `rate` (a ramp's k).
fn stator_force(s: State, rate: real) -> vec2<real> {
    let hs_r = pair(coef.kf[0], coef.kf[1]) * (s.bR - s.c)
        + pair(coef.cf[0], coef.cf[1]) * (s.v_bR - s.v_c) * rate;
    let hs_l = pair(coef.kf[2], coef.kf[3]) * (s.bL - s.c)
        + pair(coef.cf[2], coef.cf[3]) * (s.v_bL - s.v_c) * rate;
    let p = rub_force(s.rp - s.c + pair(coef.rub_offset[0], coef.rub_offset[1]));
    return hs_r + hs_l - pair(coef.kc[0], coef.kc[1]) * s.c
        - pair(coef.cc[0], coef.cc[1]) * s.v_c * rate + pair(coef.bias[14], coef.bias[15]) - p;
}

// The forces of every element (docs/model.md §2; rhs.rs `linear_forces`, `forces_with`), with the
// imbalance force on the disk given.
fn forces_with(s: State, ph: Phase, imbalance: vec2<real>) -> Forces {
    // Shaft: k(xrp − xrR) + k(xrp − xrL) on the disk, k(xrs − xrp) on each station.
    let shaft_r = coef.k * (s.rp - s.rR);
    let shaft_l = coef.k * (s.rp - s.rL);
    var f_rp = -shaft_r - shaft_l - coef.c * s.v_rp;
    var f_rR = shaft_r - coef.crb * s.v_rR;
    var f_rL = shaft_l - coef.crb * s.v_rL;
    // Flexible support + SFD, outer race − housing: kt(xw − xb) + ct(ẋw − ẋb).
    let sup_r = pair(coef.kt[0], coef.kt[1]) * (s.wR - s.bR)
        + pair(coef.ct[0], coef.ct[1]) * (s.v_wR - s.v_bR);
    let sup_l = pair(coef.kt[2], coef.kt[3]) * (s.wL - s.bL)
        + pair(coef.ct[2], coef.ct[3]) * (s.v_wL - s.v_bL);
    // Housing − stator: kf(xb − xc) + cf(ẋb − ẋc).
    let hs_r = pair(coef.kf[0], coef.kf[1]) * (s.bR - s.c)
        + pair(coef.cf[0], coef.cf[1]) * (s.v_bR - s.v_c);
    let hs_l = pair(coef.kf[2], coef.kf[3]) * (s.bL - s.c)
        + pair(coef.cf[2], coef.cf[3]) * (s.v_bL - s.v_c);
    var f_wR = -sup_r;
    var f_wL = -sup_l;
    var f_bR = sup_r - hs_r;
    var f_bL = sup_l - hs_l;
    // Stator on the foundation: kc·xc + cc·ẋc.
    var f_c = hs_r + hs_l - pair(coef.kc[0], coef.kc[1]) * s.c
        - pair(coef.cc[0], coef.cc[1]) * s.v_c;
    // Constant forces at u = 0 (springs at the static equilibrium, gravity).
    f_rp += pair(coef.bias[0], coef.bias[1]);
    f_rR += pair(coef.bias[2], coef.bias[3]);
    f_rL += pair(coef.bias[4], coef.bias[5]);
    f_wR += pair(coef.bias[6], coef.bias[7]);
    f_wL += pair(coef.bias[8], coef.bias[9]);
    f_bR += pair(coef.bias[10], coef.bias[11]);
    f_bL += pair(coef.bias[12], coef.bias[13]);
    f_c += pair(coef.bias[14], coef.bias[15]);
    // Ball bearings: +F on the outer race, −F on the inner race.
    let d_r = s.rR - s.wR + pair(coef.bearing_offset[0], coef.bearing_offset[1]);
    let d_l = s.rL - s.wL + pair(coef.bearing_offset[2], coef.bearing_offset[3]);
    let fb = bearing_forces(ph, vec4<real>(d_r, d_l));
    f_rR -= fb.xy;
    f_wR += fb.xy;
    f_rL -= fb.zw;
    f_wL += fb.zw;
    // Rub (disk − stator, from the rub centre) and imbalance on the disk.
    let p = rub_force(s.rp - s.c + pair(coef.rub_offset[0], coef.rub_offset[1]));
    f_rp += p + imbalance;
    f_c -= p;
    return Forces(f_rp, f_rR, f_rL, f_wR, f_wL, f_bR, f_bL, f_c);
}
