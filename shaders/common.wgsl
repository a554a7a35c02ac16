// Shared structs and bindings of the sweep kernels.
// `real` is f32 or f64: the host prepends `alias real = …;` (src/gpu/shader.rs).
// Keep every struct in sync with src/gpu/layout.rs (checked by tests/gpu.rs).

// Settings of one dispatch (uniform).
struct Run {
    step0: u32,           // first global step (rev·N + step) of this chunk
    steps: u32,           // steps in this chunk
    steps_per_rev: u32,   // N
    transient_revs: u32,  // revolutions before observables accumulate
    sampled_revs: u32,    // revolutions observed
    series_every: u32,    // steps between series samples (0: no series)
    series_per_rev: u32,  // series samples per revolution
    count: u32,           // instances in this batch
    bins: u32,            // ramp speed bins per instance (0: no ramp)
    active_count: u32,    // instances dispatched: `active_list` holds them (finished ones are out)
    _pad1: u32,
    _pad2: u32,
}

// Values shared by every instance of a sweep, as pipeline constants (no loads in the loop):
// the step 2π/N in scaled time, the rotation of the rotor angle by a half step, π/N, and
// the divergence bound |u| [µm].
override STEP_H: real = 0.02454369260617026;
override ROTOR_HALF_COS: real = 0.9999247018391445;
override ROTOR_HALF_SIN: real = 0.012271538285719925;
override DIVERGE_BOUND: real = 1000.0;
// Beyond this a deviation counts as non-finite (DIVERGE_BOUND · vocab.rs NONFINITE_FACTOR).
override NONFINITE_BOUND: real = 1e33;
// Largest Lyapunov exponent by Benettin's method (docs/model.md §6.2): a twin perturbed by
// LYAP_D0 [µm] in the disk x, renormalised to that distance once per revolution.
override LYAPUNOV: bool = false;
override LYAP_D0: real = 0.01;
// Speed ramps (docs/model.md §10): after the transient revolutions the drive follows the ramp;
// the shaft angle of half step j of the ramp is j·RAMP_HALF_ANGLE (π/N).
override RAMP: bool = false;
override RAMP_HALF_ANGLE: real = 0.012271846303085129;
// With the series: each sample carries the stator's scaled acceleration too (a plain sweep's
// kernel is built without it).
override CASING: bool = false;

@group(0) @binding(0) var<uniform> run: Run;
// Bindings 1 and 2, each instance's coefficients and clock, are the model's (its own
// `Coeffs` and `Clock`: shaders/hand.wgsl, or generated from a model file).
// (cos, sin) of the rotor angle πj/N at half steps j = 0 … 2N (src/model/phase.rs RotorTable).
@group(0) @binding(3) var<storage, read> rotor: array<vec2<real>>;
// STATE_LEN states per instance, resident across dispatches; with LYAPUNOV the twins follow
// (instance i's twin at run.count + i).
@group(0) @binding(4) var<storage, read_write> state: array<real>;
// OBS_REALS per instance (rk4.wgsl's slots): x min, x max, y min, y max, r max, rub force max.
@group(0) @binding(5) var<storage, read_write> obs_real: array<real>;
// OBS_U32S per instance (rk4.wgsl's slots): status (0 ok, 1 nonfinite, 2 diverged), contact
// steps, fail rev, fail step, steps done (checked by the host: some drivers cut long
// invocations short), a ramp's current speed bin.
@group(0) @binding(6) var<storage, read_write> obs_u32: array<u32>;
// sampled_revs × (u_x, u_y, w_x, w_y) per instance.
@group(0) @binding(7) var<storage, read_write> poincare: array<real>;
// sampled_revs × series_per_rev × (u_x, u_y) per instance (one element when off).
@group(0) @binding(8) var<storage, read_write> series: array<real>;
// sampled_revs per instance with LYAPUNOV: twin distance / LYAP_D0 at each revolution's end
// (the host takes the logarithms: f64 log is unreliable on some adapters).
@group(0) @binding(9) var<storage, read_write> growth: array<real>;
// Ramps: per instance and speed bin 10 accumulators (Σ x cos φ, Σ x sin φ, steps, x min,
// x max, y min, y max, r max, contact steps, rub force max), and the ramp revolution each
// bin starts at (bins + 1 per instance).
@group(0) @binding(10) var<storage, read_write> bins: array<real>;
@group(0) @binding(11) var<storage, read> bin_starts: array<u32>;
// With SETTLE: each instance's settle test (settle.wgsl's slots, one element when off).
@group(0) @binding(12) var<storage, read_write> settle_real: array<real>;
// The instances a dispatch runs (run.active_count of them): those not yet finished or failed.
@group(0) @binding(13) var<storage, read> active_list: array<u32>;
// A continuation's carry of each instance to its next value (src/instance/setup.rs `Carry`):
// STATE_LEN / 2 position shifts, then the velocity ratio (one element when the run keeps no
// states).
@group(0) @binding(14) var<storage, read> carry_rule: array<real>;

