// The settle test of `[integration] settle = "auto"`: src/analysis/settle.rs `Settle`, line
// for line, per instance in `settle_real` (SETTLE_REALS reals) and the OBS_SETTLE_* slots of
// obs_u32. The constants are settle.rs's, set by the host (src/gpu/layout.rs).
override SETTLE: bool = false;
override SETTLE_MIN_REVS: u32 = 50u;
override SETTLE_WINDOW: u32 = 25u;
override SETTLE_MAX_PERIOD: u32 = 16u;
override SETTLE_REPEATS: u32 = 3u;
override SETTLE_RETURN_TOL: real = 0.001;
override SETTLE_STATS_TOL: real = 0.005;
override SETTLE_SCALE_FLOOR: real = 0.001;
override SETTLE_RESIDUAL_TOL: real = 5e-5;
override SETTLE_ROUNDING: real = 1e-6;
// e^(−LAMBDA_CHAOS · SETTLE_WINDOW): a window's growth product below it is regular.
override SETTLE_REGULAR_GROWTH: real = 0.6065306597126334;

// settle_real per instance: the ring of returns (x, y, growth) × SETTLE_RING, the current
// revolution's disk extremes (x min, x max, y min, y max), the window's shift, sums and
// sums of squares (4 each) and growth product, the previous window's mean and spread.
const SETTLE_RING: u32 = 64u;
const SETTLE_EXTREMES: u32 = 192u;
const SETTLE_SHIFT: u32 = 196u;
const SETTLE_SUM: u32 = 200u;
const SETTLE_SUM_SQ: u32 = 204u;
const SETTLE_GROWTH: u32 = 208u;
const SETTLE_PREV_MEAN: u32 = 209u;
const SETTLE_PREV_SPREAD: u32 = 213u;
const SETTLE_REALS: u32 = 217u;

// settle.rs `Settle::back`: the return of the j-th last revolution and its growth.
fn settle_back(b: u32, returns: u32, j: u32) -> vec3<real> {
    let k = (returns - 1u - j) % SETTLE_RING;
    return vec3<real>(settle_real[b + 3u * k], settle_real[b + 3u * k + 1u], settle_real[b + 3u * k + 2u]);
}

// settle.rs `Settle::misses`: the largest miss of each of the last SETTLE_REPEATS (3)
// periods of length n, or a negative first miss where some return misses by more than tol.
fn settle_misses(b: u32, returns: u32, n: u32, tol: real) -> vec3<real> {
    var miss = vec3<real>(real(0.0));
    if (returns < (SETTLE_REPEATS + 1u) * n) {
        return vec3<real>(real(-1.0));
    }
    for (var j = 0u; j < SETTLE_REPEATS * n; j++) {
        let a = settle_back(b, returns, j);
        let c = settle_back(b, returns, j + n);
        let d = max(abs(a.x - c.x), abs(a.y - c.y));
        if (!(d <= tol)) {
            return vec3<real>(real(-1.0));
        }
        miss[j / n] = max(miss[j / n], d);
    }
    return miss;
}

// settle.rs `tail_within`: δ_k·a^(k+1) ≤ r·(b − a)·b^k for the misses m of the last three
// periods.
fn settle_tail_within(m: vec3<real>, a: real, b: real, r: real) -> bool {
    var ak = a;
    var bk = real(1.0);
    for (var k = 0u; k < 3u; k++) {
        if (!(m[k] * ak <= r * (b - a) * bk)) {
            return false;
        }
        ak = ak * a;
        bk = bk * b;
    }
    return true;
}

// settle.rs `Settle::periodic`.
fn settle_periodic(b: u32, returns: u32, scale: real) -> bool {
    let tol = SETTLE_RETURN_TOL * scale;
    let rounding = SETTLE_ROUNDING * scale;
    let r = SETTLE_RESIDUAL_TOL * scale;
    for (var n = 1u; n <= SETTLE_MAX_PERIOD; n++) {
        let m = settle_misses(b, returns, n, tol);
        if (m.x < real(0.0)) {
            continue;
        }
        if (m.x <= rounding) {
            return true;
        }
        if (LYAPUNOV) {
            var rho = real(1.0);
            for (var j = 0u; j < n; j++) {
                rho = rho * settle_back(b, returns, j).z;
            }
            if (settle_tail_within(m, rho, real(1.0), r)) {
                return true;
            }
        } else if (settle_tail_within(m, m.x, m.y, r) && settle_tail_within(m, m.y, m.z, r)) {
            return true;
        }
    }
    return false;
}

// settle.rs `Settle::end_revolution`, for instance i at the end of transient revolution
// `rev`: its return q = (x, y, w_x, w_y), the twin's growth g (1 without λ), the revolution's
// extremes e. The u32 slots (returns, window count, previous window) live in obs_u32.
fn settle_end_revolution(i: u32, cu: u32, rev: u32, q: vec4<real>, g: real, e: vec4<real>) -> bool {
    let b = SETTLE_REALS * i;
    let scale = max(max(e.y - e.x, e.w - e.z), SETTLE_SCALE_FLOOR);
    let returns = obs_u32[cu + OBS_SETTLE_RETURNS];
    let k = returns % SETTLE_RING;
    settle_real[b + 3u * k] = q.x;
    settle_real[b + 3u * k + 1u] = q.y;
    settle_real[b + 3u * k + 2u] = g;
    let now_returns = returns + 1u;
    obs_u32[cu + OBS_SETTLE_RETURNS] = now_returns;
    // Window::add.
    var count = obs_u32[cu + OBS_SETTLE_COUNT];
    if (count == 0u) {
        for (var c = 0u; c < 4u; c++) {
            settle_real[b + SETTLE_SHIFT + c] = q[c];
            settle_real[b + SETTLE_SUM + c] = real(0.0);
            settle_real[b + SETTLE_SUM_SQ + c] = real(0.0);
        }
        settle_real[b + SETTLE_GROWTH] = real(1.0);
    }
    for (var c = 0u; c < 4u; c++) {
        let d = q[c] - settle_real[b + SETTLE_SHIFT + c];
        settle_real[b + SETTLE_SUM + c] += d;
        settle_real[b + SETTLE_SUM_SQ + c] += d * d;
    }
    settle_real[b + SETTLE_GROWTH] = settle_real[b + SETTLE_GROWTH] * g;
    count += 1u;
    obs_u32[cu + OBS_SETTLE_COUNT] = count;
    var settled = false;
    if (rev + 1u >= SETTLE_MIN_REVS) {
        settled = settle_periodic(b, now_returns, scale);
    }
    if (count == SETTLE_WINDOW) {
        // Window::moments, then moments_agree against the previous window.
        let n = real(count);
        var agree = true;
        // settle.rs `Settle::drift_settled`: Δ, the largest change of a window mean or spread.
        var delta = real(0.0);
        let regular = settle_real[b + SETTLE_GROWTH] < SETTLE_REGULAR_GROWTH;
        let tol = SETTLE_STATS_TOL;
        for (var c = 0u; c < 4u; c++) {
            let mean = settle_real[b + SETTLE_SUM + c] / n;
            let spread = sqrt(max(settle_real[b + SETTLE_SUM_SQ + c] / n - mean * mean, real(0.0)));
            let m = settle_real[b + SETTLE_SHIFT + c] + mean;
            let pm = settle_real[b + SETTLE_PREV_MEAN + c];
            let ps = settle_real[b + SETTLE_PREV_SPREAD + c];
            if (!(abs(pm - m) <= tol * scale && abs(ps - spread) <= tol * scale)) {
                agree = false;
            }
            delta = max(max(delta, abs(m - pm)), abs(spread - ps));
            settle_real[b + SETTLE_PREV_MEAN + c] = m;
            settle_real[b + SETTLE_PREV_SPREAD + c] = spread;
        }
        // OBS_SETTLE_PREVIOUS: 0 no previous window, 1 one with λ not regular, 2 regular.
        let was_regular = obs_u32[cu + OBS_SETTLE_PREVIOUS] == 2u;
        if (was_regular && LYAPUNOV && regular && rev + 1u >= SETTLE_MIN_REVS && agree
            && delta * settle_real[b + SETTLE_GROWTH] <= SETTLE_RESIDUAL_TOL * scale * (real(1.0) - settle_real[b + SETTLE_GROWTH])) {
            settled = true;
        }
        obs_u32[cu + OBS_SETTLE_PREVIOUS] = select(1u, 2u, regular);
        obs_u32[cu + OBS_SETTLE_COUNT] = 0u;
    }
    return settled;
}
