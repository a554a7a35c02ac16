// Fixed-step RK4 with on-device observables: the twin of src/integrate/rk4.rs and
// src/sweep/cpu.rs (`integrate_lanes`), with the observables of src/analysis/observe.rs and
// the divergence rule of src/vocab.rs. One instance per invocation.
//
// Where the kernel and its CPU twin differ, and why:
// * The CPU reads the rotor angle of every stage from its table and rotates it; so does the
//   kernel. Both rotate the cage angle from its integer value at the step start.
// * The kernel keeps each body's (x, y) in a vec2 (software adapters gather run-time-indexed
//   private arrays slowly); the CPU indexes an array. The operations and their order are
//   the same; adapters may fuse a multiply and an add (the CPU never does), a difference of
//   rounding only (≈ 1e-6 of p2p in f32, tests/gpu.rs).
// * NaN detection: max() drops NaN on some adapters, so the kernel tests a sum of the
//   positions where the CPU tests each value (the same verdict).

// RK4 as a subdiagonal tableau, low-storage (tableau.rs `low_storage_step`):
// y_i = y + h a_{i,i−1} k_{i−1}; y_new = y + h Σ b_i k_i.
// One stage's right-hand side: under the ramp's drive once the ramp has started.
fn stage(s: State, ph: Phase, driven: bool, half: u32) -> State {
    if (driven) {
        return rhs_ramp(s, ph, drive_at(real(half) * RAMP_HALF_ANGLE, ph.rotor_cos, ph.rotor_sin));
    }
    return rhs(s, ph);
}

fn rk4_step(y0: State, rev: u32, step: u32) -> State {
    let h = STEP_H;
    // The three stage phases (PhaseClock::stage_phases).
    let j = 2u * step;
    let c0 = cage_at(rev, j);
    let c1 = cage_rotate(c0);
    let c2 = cage_rotate(c1);
    // Rotor angle from the table at the step start, rotated by the exact half step.
    let r0 = rotor[j];
    let r1 = vec2<real>(r0.x * ROTOR_HALF_COS - r0.y * ROTOR_HALF_SIN, r0.y * ROTOR_HALF_COS + r0.x * ROTOR_HALF_SIN);
    let r2 = vec2<real>(r1.x * ROTOR_HALF_COS - r1.y * ROTOR_HALF_SIN, r1.y * ROTOR_HALF_COS + r1.x * ROTOR_HALF_SIN);
    let p0 = Phase(r0.x, r0.y, c0.x, c0.y);
    let p1 = Phase(r1.x, r1.y, c1.x, c1.y);
    let p2 = Phase(r2.x, r2.y, c2.x, c2.y);
    let b0 = h * real(1.0 / 6.0);
    let b1 = h * real(1.0 / 3.0);
    let a1 = h * real(0.5);
    // Ramps: the half steps since the ramp began (src/sweep/cpu.rs `integrate_lanes`, `half`).
    let driven = RAMP && rev >= run.transient_revs;
    let half = select(0u, ((rev - run.transient_revs) * run.steps_per_rev + step) * 2u, driven);
    var k = stage(y0, p0, driven, half);
    var acc = axpy(b0, k, y0);
    k = stage(axpy(a1, k, y0), p1, driven, half + 1u);
    acc = axpy(b1, k, acc);
    k = stage(axpy(a1, k, y0), p1, driven, half + 1u);
    acc = axpy(b1, k, acc);
    k = stage(axpy(h, k, y0), p2, driven, half + 2u);
    return axpy(b0, k, acc);
}

// 0 while every deviation is finite and within the bound; else 1 (non-finite) or 2: the
// divergence rule of src/vocab.rs `failure` (bound DIVERGE_UM, non-finite beyond
// NONFINITE_FACTOR · bound), on the 16 positions at each revolution's end. NaN is caught
// through a sum (max() drops NaN on some adapters).
fn failure(s: State) -> u32 {
    let m = max(max(max(abs(s.disk), abs(s.rot_r)), max(abs(s.rot_l), abs(s.outer_r))),
        max(max(abs(s.outer_l), abs(s.house_r)), max(abs(s.house_l), abs(s.stator))));
    let t = s.disk + s.rot_r + s.rot_l + s.outer_r + s.outer_l + s.house_r + s.house_l + s.stator;
    if (t.x != t.x || t.y != t.y || !(m.x <= NONFINITE_BOUND && m.y <= NONFINITE_BOUND)) {
        return 1u;
    }
    if (m.x > DIVERGE_BOUND || m.y > DIVERGE_BOUND) {
        return 2u;
    }
    return 0u;
}

// Euclidean distance over the 32 scaled states (µm and µm/rad: model.md §6.2's
// ‖Δq‖/L ⊕ ‖Δv‖/(Lω)), summed in state order.
fn distance_between(a: State, b: State) -> real {
    let d = axpy(real(-1.0), a, b);
    var s = real(0.0);
    let v = array<vec2<real>, 16>(
        d.disk, d.rot_r, d.rot_l, d.outer_r, d.outer_l, d.house_r, d.house_l, d.stator,
        d.v_disk, d.v_rot_r, d.v_rot_l, d.v_outer_r, d.v_outer_l, d.v_house_r, d.v_house_l,
        d.v_stator,
    );
    for (var j = 0u; j < 16u; j++) {
        s += v[j].x * v[j].x;
        s += v[j].y * v[j].y;
    }
    return sqrt(s);
}

fn pair_at(base: u32) -> vec2<real> {
    return vec2<real>(state[base], state[base + 1u]);
}

fn load_state(i: u32) -> State {
    let b = 32u * i;
    return State(
        pair_at(b), pair_at(b + 2u), pair_at(b + 4u), pair_at(b + 6u),
        pair_at(b + 8u), pair_at(b + 10u), pair_at(b + 12u), pair_at(b + 14u),
        pair_at(b + 16u), pair_at(b + 18u), pair_at(b + 20u), pair_at(b + 22u),
        pair_at(b + 24u), pair_at(b + 26u), pair_at(b + 28u), pair_at(b + 30u),
    );
}

fn store_pair(base: u32, v: vec2<real>) {
    state[base] = v.x;
    state[base + 1u] = v.y;
}

fn store_state(i: u32, s: State) {
    let b = 32u * i;
    store_pair(b, s.disk);
    store_pair(b + 2u, s.rot_r);
    store_pair(b + 4u, s.rot_l);
    store_pair(b + 6u, s.outer_r);
    store_pair(b + 8u, s.outer_l);
    store_pair(b + 10u, s.house_r);
    store_pair(b + 12u, s.house_l);
    store_pair(b + 14u, s.stator);
    store_pair(b + 16u, s.v_disk);
    store_pair(b + 18u, s.v_rot_r);
    store_pair(b + 20u, s.v_rot_l);
    store_pair(b + 22u, s.v_outer_r);
    store_pair(b + 24u, s.v_outer_l);
    store_pair(b + 26u, s.v_house_r);
    store_pair(b + 28u, s.v_house_l);
    store_pair(b + 30u, s.v_stator);
}

@compute @workgroup_size(64)
fn integrate(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if (i >= run.count) {
        return;
    }
    if (obs_u32[5u * i] != 0u) {
        return; // failed earlier: this instance has stopped
    }
    C = coeffs[i];
    K = clocks[i];
    var y = load_state(i);
    var z = y;
    if (LYAPUNOV) {
        z = load_state(run.count + i);
    }
    var x_min = obs_real[6u * i];
    var x_max = obs_real[6u * i + 1u];
    var y_min = obs_real[6u * i + 2u];
    var y_max = obs_real[6u * i + 3u];
    var r_max = obs_real[6u * i + 4u];
    var force_max = obs_real[6u * i + 5u];
    var contact = select(obs_u32[5u * i + 1u], 0u, RAMP);
    var done = obs_u32[5u * i + 4u];
    var status = 0u;
    var fail_rev = 0u;
    var fail_step = 0u;
    let n = run.steps_per_rev;
    // Global steps [run.step0, run.step0 + run.steps), in spans that end at a revolution's
    // end or the chunk's; a chunk may end mid-revolution. The failure check runs at each
    // revolution's end, so it does not depend on where chunks end.
    var rev = run.step0 / n;
    var step = run.step0 % n;
    // An instance stops after its own revolutions (ramps differ in length).
    var left = min(run.steps, (K.total_revs * n) - min(run.step0, K.total_revs * n));
    var bin = obs_u32[5u * i + 1u];
    while (left > 0u) {
        let span = min(n - step, left);
        if (rev < run.transient_revs) {
            for (var s = 0u; s < span; s++) {
                y = rk4_step(y, rev, step + s);
                if (LYAPUNOV) {
                    z = rk4_step(z, rev, step + s);
                }
            }
        } else {
            let sampled = rev - run.transient_revs;
            for (var s = 0u; s < span; s++) {
                let st = step + s;
                y = rk4_step(y, rev, st);
                if (LYAPUNOV) {
                    z = rk4_step(z, rev, st);
                }
                // observe.rs: rub_distance, Extremes::record, RubContact::record.
                let gap = y.disk - y.stator + vec2<real>(C.rub_offset[0], C.rub_offset[1]);
                let r = sqrt(gap.x * gap.x + gap.y * gap.y);
                x_min = min(x_min, y.disk.x);
                x_max = max(x_max, y.disk.x);
                y_min = min(y_min, y.disk.y);
                y_max = max(y_max, y.disk.y);
                r_max = max(r_max, r);
                if (r > C.delta && C.kr > real(0.0)) {
                    contact += 1u;
                    force_max = max(force_max, C.kr * (r - C.delta));
                }
                if (run.series_every != 0u && (st + 1u) % run.series_every == 0u) {
                    let k = (i * run.sampled_revs + sampled) * run.series_per_rev
                        + (st + 1u) / run.series_every - 1u;
                    let width = 2u + 2u * run.casing;
                    series[width * k] = y.disk.x;
                    series[width * k + 1u] = y.disk.y;
                    if (run.casing != 0u) {
                        // cpu.rs: the stator's scaled acceleration, the velocities at the
                        // step end's rate k under a ramp (1 at constant speed).
                        var rate = real(1.0);
                        if (RAMP) {
                            // The step end's drive (the last stage of rk4_step).
                            let half = (sampled * n + st) * 2u + 2u;
                            rate = drive_at(real(half) * RAMP_HALF_ANGLE, real(0.0), real(0.0)).k;
                        }
                        let a = stator_force(y, rate) * C.inv_mass[7];
                        series[width * k + 2u] = a.x;
                        series[width * k + 3u] = a.y;
                    }
                }
                if (RAMP) {
                    // The speed bin of this ramp revolution (cpu.rs `BinAccumulator`).
                    let starts = (run.bins + 1u) * i;
                    while (bin < run.bins && sampled >= bin_starts[starts + bin + 1u]) {
                        bin += 1u;
                    }
                    if (bin < run.bins && sampled >= bin_starts[starts + bin]) {
                        let b = 10u * (i * run.bins + bin);
                        let rot = rotor[2u * st + 2u];
                        bins[b] += y.disk.x * rot.x;
                        bins[b + 1u] += y.disk.x * rot.y;
                        bins[b + 2u] += real(1.0);
                        bins[b + 3u] = min(bins[b + 3u], y.disk.x);
                        bins[b + 4u] = max(bins[b + 4u], y.disk.x);
                        bins[b + 5u] = min(bins[b + 5u], y.disk.y);
                        bins[b + 6u] = max(bins[b + 6u], y.disk.y);
                        bins[b + 7u] = max(bins[b + 7u], r);
                        if (r > C.delta && C.kr > real(0.0)) {
                            bins[b + 8u] += real(1.0);
                            bins[b + 9u] = max(bins[b + 9u], C.kr * (r - C.delta));
                        }
                    }
                }
            }
        }
        done += span;
        left -= span;
        step += span;
        if (step == n) {
            status = failure(y);
            if (status != 0u) {
                fail_rev = rev;
                fail_step = n;
                break;
            }
            if (!RAMP && rev >= run.transient_revs) {
                let p = 4u * (i * run.sampled_revs + rev - run.transient_revs);
                poincare[p] = y.disk.x;
                poincare[p + 1u] = y.disk.y;
                poincare[p + 2u] = y.v_disk.x;
                poincare[p + 3u] = y.v_disk.y;
            }
            if (LYAPUNOV) {
                let d = distance_between(y, z);
                if (rev >= run.transient_revs) {
                    growth[i * run.sampled_revs + rev - run.transient_revs] = d / LYAP_D0;
                }
                z = axpy(LYAP_D0 / d, axpy(real(-1.0), y, z), y);
            }
            step = 0u;
            rev += 1u;
        }
    }
    store_state(i, y);
    if (LYAPUNOV) {
        store_state(run.count + i, z);
    }
    obs_real[6u * i] = x_min;
    obs_real[6u * i + 1u] = x_max;
    obs_real[6u * i + 2u] = y_min;
    obs_real[6u * i + 3u] = y_max;
    obs_real[6u * i + 4u] = r_max;
    obs_real[6u * i + 5u] = force_max;
    obs_u32[5u * i] = status;
    // Ramps keep their rub contact per bin; this slot then holds the current bin.
    obs_u32[5u * i + 1u] = select(contact, bin, RAMP);
    obs_u32[5u * i + 2u] = fail_rev;
    obs_u32[5u * i + 3u] = fail_step;
    obs_u32[5u * i + 4u] = done;
}

// The right-hand side once per instance at (rev, half) = (run.step0, run.steps), from
// `state`, into `series` (32 per instance): the probe that tests compare with the CPU.
@compute @workgroup_size(64)
fn probe_rhs(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if (i >= run.count) {
        return;
    }
    C = coeffs[i];
    K = clocks[i];
    let dy = rhs(load_state(i), phase_at(run.step0, run.steps));
    // Write through the state layout into `series`.
    let b = 32u * i;
    let v = array<vec2<real>, 16>(
        dy.disk, dy.rot_r, dy.rot_l, dy.outer_r, dy.outer_l, dy.house_r, dy.house_l, dy.stator,
        dy.v_disk, dy.v_rot_r, dy.v_rot_l, dy.v_outer_r, dy.v_outer_l, dy.v_house_r,
        dy.v_house_l, dy.v_stator,
    );
    for (var j = 0u; j < 16u; j++) {
        series[b + 2u * j] = v[j].x;
        series[b + 2u * j + 1u] = v[j].y;
    }
}
