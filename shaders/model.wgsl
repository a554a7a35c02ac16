// The 32 state equations (model.md §2) in the deviation scaling: the twin of
// src/model/rhs.rs `forces` and `rhs`, with the same operations in the same order.
// Each body's (x, y) pair is a vec2 so that no array is indexed at run time (software
// adapters turn run-time-indexed private arrays into slow gathers).

// The 32 states: positions u and rates w = du/dτ of the eight bodies (model.md §1).
struct State {
    disk: vec2<real>,
    rot_r: vec2<real>,
    rot_l: vec2<real>,
    outer_r: vec2<real>,
    outer_l: vec2<real>,
    house_r: vec2<real>,
    house_l: vec2<real>,
    stator: vec2<real>,
    v_disk: vec2<real>,
    v_rot_r: vec2<real>,
    v_rot_l: vec2<real>,
    v_outer_r: vec2<real>,
    v_outer_l: vec2<real>,
    v_house_r: vec2<real>,
    v_house_l: vec2<real>,
    v_stator: vec2<real>,
}

// y + a·x, field by field (the RK4 stage combinations).
fn axpy(a: real, x: State, y: State) -> State {
    return State(
        y.disk + a * x.disk, y.rot_r + a * x.rot_r, y.rot_l + a * x.rot_l,
        y.outer_r + a * x.outer_r, y.outer_l + a * x.outer_l,
        y.house_r + a * x.house_r, y.house_l + a * x.house_l, y.stator + a * x.stator,
        y.v_disk + a * x.v_disk, y.v_rot_r + a * x.v_rot_r, y.v_rot_l + a * x.v_rot_l,
        y.v_outer_r + a * x.v_outer_r, y.v_outer_l + a * x.v_outer_l,
        y.v_house_r + a * x.v_house_r, y.v_house_l + a * x.v_house_l,
        y.v_stator + a * x.v_stator,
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
        let v = pow_3_2_positive(abs(p) - C.r0);
        return select(-v, v, p >= real(0.0));
    }
    return pow_3_2_positive(p - C.r0);
}

// Ball-bearing forces on both outer races, seed eqs. 4–10 (model.md §2.1), in the cage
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
    let h = C.hertz;
    return vec4<real>(
        h * (g.x * cc - g.y * sc),
        h * (g.x * sc + g.y * cc),
        h * (g.z * cc - g.w * sc),
        h * (g.z * sc + g.w * cc),
    );
}

// Rub force on the disk, seed eqs. 2–3 with friction sign s (model.md §2.2), branch-free.
fn rub_force(g: vec2<real>) -> vec2<real> {
    let r = sqrt(g.x * g.x + g.y * g.y);
    let factor = C.kr * max(real(1.0) - C.delta / r, real(0.0));
    return vec2<real>(-factor * (g.x - C.friction * g.y), -factor * (C.friction * g.x + g.y));
}

fn pair(a: real, b: real) -> vec2<real> {
    return vec2<real>(a, b);
}

// The generalised forces [N] on the eight bodies (rhs.rs `forces_with`).
struct Forces {
    disk: vec2<real>,
    rot_r: vec2<real>,
    rot_l: vec2<real>,
    outer_r: vec2<real>,
    outer_l: vec2<real>,
    house_r: vec2<real>,
    house_l: vec2<real>,
    stator: vec2<real>,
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
    let w2 = max(C.ramp[0] + C.ramp[1] * phi, real(0.0));
    let w = sqrt(w2);
    let k = w * C.ramp[2];
    return Drive(k, real(1.0) / (k * k), C.ramp[3] / w2,
        vec2<real>(C.ramp[4] * (w2 * rc + C.ramp[3] * rs), C.ramp[4] * (w2 * rs - C.ramp[3] * rc)));
}

// dy/dτ of the 32 states at constant speed (model.md §2; rhs.rs `rhs`).
fn rhs(s: State, ph: Phase) -> State {
    let f = forces_with(s, ph, C.unbalance * pair(ph.rotor_cos, ph.rotor_sin));
    return State(
        s.v_disk, s.v_rot_r, s.v_rot_l, s.v_outer_r, s.v_outer_l, s.v_house_r, s.v_house_l,
        s.v_stator,
        f.disk * C.inv_mass[0], f.rot_r * C.inv_mass[1], f.rot_l * C.inv_mass[2],
        f.outer_r * C.inv_mass[3], f.outer_l * C.inv_mass[4], f.house_r * C.inv_mass[5],
        f.house_l * C.inv_mass[6], f.stator * C.inv_mass[7],
    );
}

// dy/dφ under a speed ramp (model.md §10; rhs.rs `rhs_ramp`): the forces see k·w and
// dw/dφ = F·inv_mass/k² − (α/ω²)·w.
fn rhs_ramp(s: State, ph: Phase, d: Drive) -> State {
    var fast = s;
    fast.v_disk = s.v_disk * d.k;
    fast.v_rot_r = s.v_rot_r * d.k;
    fast.v_rot_l = s.v_rot_l * d.k;
    fast.v_outer_r = s.v_outer_r * d.k;
    fast.v_outer_l = s.v_outer_l * d.k;
    fast.v_house_r = s.v_house_r * d.k;
    fast.v_house_l = s.v_house_l * d.k;
    fast.v_stator = s.v_stator * d.k;
    let f = forces_with(fast, ph, d.imbalance);
    return State(
        s.v_disk, s.v_rot_r, s.v_rot_l, s.v_outer_r, s.v_outer_l, s.v_house_r, s.v_house_l,
        s.v_stator,
        f.disk * C.inv_mass[0] * d.inv_k2 - d.drag * s.v_disk,
        f.rot_r * C.inv_mass[1] * d.inv_k2 - d.drag * s.v_rot_r,
        f.rot_l * C.inv_mass[2] * d.inv_k2 - d.drag * s.v_rot_l,
        f.outer_r * C.inv_mass[3] * d.inv_k2 - d.drag * s.v_outer_r,
        f.outer_l * C.inv_mass[4] * d.inv_k2 - d.drag * s.v_outer_l,
        f.house_r * C.inv_mass[5] * d.inv_k2 - d.drag * s.v_house_r,
        f.house_l * C.inv_mass[6] * d.inv_k2 - d.drag * s.v_house_l,
        f.stator * C.inv_mass[7] * d.inv_k2 - d.drag * s.v_stator,
    );
}

// The force on the stator [N] (model.md §2; rhs.rs `stator_force`): housing–stator springs
// and dampers, the foundation, the constant forces and the rub reaction, the velocities at
// `rate` (a ramp's k).
fn stator_force(s: State, rate: real) -> vec2<real> {
    let hs_r = pair(C.kf[0], C.kf[1]) * (s.house_r - s.stator)
        + pair(C.cf[0], C.cf[1]) * (s.v_house_r - s.v_stator) * rate;
    let hs_l = pair(C.kf[2], C.kf[3]) * (s.house_l - s.stator)
        + pair(C.cf[2], C.cf[3]) * (s.v_house_l - s.v_stator) * rate;
    let p = rub_force(s.disk - s.stator + pair(C.rub_offset[0], C.rub_offset[1]));
    return hs_r + hs_l - pair(C.kc[0], C.kc[1]) * s.stator
        - pair(C.cc[0], C.cc[1]) * s.v_stator * rate + pair(C.bias[14], C.bias[15]) - p;
}

// The forces of every element (model.md §2; rhs.rs `linear_forces`, `forces_with`), with the
// imbalance force on the disk given.
fn forces_with(s: State, ph: Phase, imbalance: vec2<real>) -> Forces {
    // Shaft: k(xrp − xrR) + k(xrp − xrL) on the disk, k(xrs − xrp) on each station.
    let shaft_r = C.k * (s.disk - s.rot_r);
    let shaft_l = C.k * (s.disk - s.rot_l);
    var f_disk = -shaft_r - shaft_l - C.c * s.v_disk;
    var f_rot_r = shaft_r - C.crb * s.v_rot_r;
    var f_rot_l = shaft_l - C.crb * s.v_rot_l;
    // Flexible support + SFD, outer race − housing: kt(xw − xb) + ct(ẋw − ẋb).
    let sup_r = pair(C.kt[0], C.kt[1]) * (s.outer_r - s.house_r)
        + pair(C.ct[0], C.ct[1]) * (s.v_outer_r - s.v_house_r);
    let sup_l = pair(C.kt[2], C.kt[3]) * (s.outer_l - s.house_l)
        + pair(C.ct[2], C.ct[3]) * (s.v_outer_l - s.v_house_l);
    // Housing − stator: kf(xb − xc) + cf(ẋb − ẋc).
    let hs_r = pair(C.kf[0], C.kf[1]) * (s.house_r - s.stator)
        + pair(C.cf[0], C.cf[1]) * (s.v_house_r - s.v_stator);
    let hs_l = pair(C.kf[2], C.kf[3]) * (s.house_l - s.stator)
        + pair(C.cf[2], C.cf[3]) * (s.v_house_l - s.v_stator);
    var f_outer_r = -sup_r;
    var f_outer_l = -sup_l;
    var f_house_r = sup_r - hs_r;
    var f_house_l = sup_l - hs_l;
    // Stator on the foundation: kc·xc + cc·ẋc.
    var f_stator = hs_r + hs_l - pair(C.kc[0], C.kc[1]) * s.stator
        - pair(C.cc[0], C.cc[1]) * s.v_stator;
    // Constant forces at u = 0 (springs at the static equilibrium, gravity).
    f_disk += pair(C.bias[0], C.bias[1]);
    f_rot_r += pair(C.bias[2], C.bias[3]);
    f_rot_l += pair(C.bias[4], C.bias[5]);
    f_outer_r += pair(C.bias[6], C.bias[7]);
    f_outer_l += pair(C.bias[8], C.bias[9]);
    f_house_r += pair(C.bias[10], C.bias[11]);
    f_house_l += pair(C.bias[12], C.bias[13]);
    f_stator += pair(C.bias[14], C.bias[15]);
    // Ball bearings: +F on the outer race, −F on the inner race.
    let d_r = s.rot_r - s.outer_r + pair(C.bearing_offset[0], C.bearing_offset[1]);
    let d_l = s.rot_l - s.outer_l + pair(C.bearing_offset[2], C.bearing_offset[3]);
    let fb = bearing_forces(ph, vec4<real>(d_r, d_l));
    f_rot_r -= fb.xy;
    f_outer_r += fb.xy;
    f_rot_l -= fb.zw;
    f_outer_l += fb.zw;
    // Rub (disk − stator, from the rub centre) and imbalance on the disk.
    let p = rub_force(s.disk - s.stator + pair(C.rub_offset[0], C.rub_offset[1]));
    f_disk += p + imbalance;
    f_stator -= p;
    return Forces(f_disk, f_rot_r, f_rot_l, f_outer_r, f_outer_l, f_house_r, f_house_l, f_stator);
}
