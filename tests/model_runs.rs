//! Model files run through the f64 reference (`instance::model_file`): a linear two-node
//! rotor's imbalance response against its closed form.

use num_complex::Complex64;
use rotorsweep::instance::model_file::reference;
use rotorsweep::integrate::rkf45::{Rkf45Options, SolveStatus};
use rotorsweep::rotor::file::parse;
use std::f64::consts::TAU;

/// A disk (5 kg) on a shaft spring (2e6 N/m) to a bearing node (2 kg) on a support spring
/// (5e6 N/m) to the ground, each node damped to the ground (800 N s/m), 1e-4 kg m of
/// imbalance on the disk: linear, isotropic, no gravity.
const TWO_NODES: &str = r#"
name = "two nodes"
gravity = false
[[node]]
name = "disk"
mass = 5.0
[[node]]
name = "bearing"
mass = 2.0
[[element]]
kind = "spring"
name = "shaft"
between = ["disk", "bearing"]
k = 2.0e6
[[element]]
kind = "spring"
name = "support"
between = ["bearing", "ground"]
k = 5.0e6
[[element]]
kind = "damper"
name = "disk_damping"
between = ["disk", "ground"]
c = 800.0
[[element]]
kind = "damper"
name = "support_damping"
between = ["bearing", "ground"]
c = 800.0
[[element]]
kind = "imbalance"
name = "unbalance"
node = "disk"
me = 1.0e-4
"#;

/// The steady response z = x + i·y = Z·e^{iωt} of each node: (K − ω²M + iωC)·Z = F with
/// F = (m·e·ω², 0), by Cramer's rule on the 2 × 2 system.
fn closed_form(omega: f64) -> [Complex64; 2] {
    let (m1, m2, k1, k2, c1, c2, me) = (5.0, 2.0, 2.0e6, 5.0e6, 800.0, 800.0, 1.0e-4);
    let i = Complex64::i();
    let a11 = k1 - omega * omega * m1 + i * omega * c1;
    let a22 = (k1 + k2) - omega * omega * m2 + i * omega * c2;
    let a12 = Complex64::new(-k1, 0.0);
    let det = a11 * a22 - a12 * a12;
    let f = me * omega * omega;
    [a22 * f / det, -a12 * f / det]
}

#[test]
fn a_linear_two_node_rotors_imbalance_response_is_its_closed_form() {
    // Below, at, between and above the two criticals (undamped 525 and 1904 rad/s, ζ 0.16
    // and 0.10): amplitude and phase of x and y of both nodes over the last revolution,
    // after 300 revolutions from rest (the slowest decay, Re λ = −84.5/s, has taken e^-53 off
    // the start's transient at the fastest speed).
    let rotor = parse(TWO_NODES).unwrap();
    let per_rev = 64;
    for omega in [200.0, 525.0, 1000.0, 1904.0, 3000.0] {
        let run = reference(&rotor, omega, 300, per_rev, &Rkf45Options::default()).unwrap();
        assert_eq!(run.status, SolveStatus::Ok, "ω {omega}");
        let last = &run.q[run.q.len() - 1 - per_rev as usize..run.q.len() - 1];
        let want = closed_form(omega);
        for node in 0..2 {
            // The 1X Fourier coefficient of x + i·y over one revolution (t = 2πk/(ω·N) from
            // a whole number of revolutions, so e^{iωt} = e^{2πik/N}): exactly Z for a pure
            // e^{iωt}.
            let z: Complex64 = last
                .iter()
                .enumerate()
                .map(|(k, q)| {
                    let turn = Complex64::from_polar(1.0, -TAU * k as f64 / per_rev as f64);
                    Complex64::new(q[2 * node], q[2 * node + 1]) * turn
                })
                .sum::<Complex64>()
                / per_rev as f64;
            let gap = (z - want[node]).norm() / want[node].norm();
            assert!(
                gap < 1e-4,
                "ω {omega}, node {node}: {z} against {} ({gap:e})",
                want[node]
            );
            // And only 1X: x and y are the same circle a quarter turn apart.
            for (k, q) in last.iter().enumerate() {
                let at = want[node] * Complex64::from_polar(1.0, TAU * k as f64 / per_rev as f64);
                let miss = (Complex64::new(q[2 * node], q[2 * node + 1]) - at).norm();
                assert!(
                    miss < 1e-4 * want[node].norm(),
                    "ω {omega}, node {node}, sample {k}"
                );
            }
        }
    }
}
