//! The modal table of docs/model.md §5 and the step limits of §8.1.

use crate::common::{params_kt, rel};
use rotorsweep::model::modal::{Direction, Modal};
use rotorsweep::model::{modal_analysis, static_equilibrium};

fn modal(kt: f64) -> Modal {
    let p = params_kt(kt);
    modal_analysis(&p, &static_equilibrium(&p).unwrap()).unwrap()
}

/// The disk-participating mode in `dir` closest to `omega`.
fn closest(m: &Modal, dir: Direction, omega: f64) -> &rotorsweep::model::modal::Mode {
    m.disk_modes()
        .filter(|mode| mode.direction == dir)
        .min_by(|a, b| rel(a.omega_n, omega).total_cmp(&rel(b.omega_n, omega)))
        .expect("a disk mode in that direction")
}

#[test]
fn modal_table_matches_section_5_within_one_percent() {
    // (kt, [(ωn x, ωn y, ζ x, disk share x)], stiffest |λ|) from docs/model.md §5.
    type Row = (f64, &'static [(f64, f64, f64, f64)], f64);
    let table: [Row; 6] = [
        (
            2.5e5,
            &[
                (105.0, 105.0, 0.67, 1.0),
                (620.0, 620.0, 0.13, 0.09),
                (2257.0, 2346.0, 0.07, 0.28),
            ],
            7528.0,
        ),
        (
            5e5,
            &[
                (145.0, 145.0, 0.47, 1.0),
                (630.0, 630.0, 0.13, 0.10),
                (2268.0, 2354.0, 0.07, 0.28),
            ],
            7533.0,
        ),
        (
            2.5e6,
            &[
                (271.0, 275.0, 0.21, 1.0),
                (714.0, 719.0, 0.11, 0.28),
                (2357.0, 2419.0, 0.07, 0.27),
            ],
            7574.0,
        ),
        (
            2.5e7,
            &[
                (381.0, 389.0, 0.13, 1.0),
                (1076.0, 1178.0, 0.05, 0.84),
                (3062.0, 3098.0, 0.05, 0.20),
            ],
            8066.0,
        ),
        (
            2.5e8,
            &[
                (397.0, 405.0, 0.12, 1.0),
                (1239.0, 1422.0, 0.03, 1.0),
                (3743.0, 4756.0, 0.03, 0.13),
            ],
            13235.0,
        ),
        (
            2.5e9,
            &[
                (398.0, 406.0, 0.12, 1.0),
                (1259.0, 1453.0, 0.03, 1.0),
                (3828.0, 5172.0, 0.03, 0.12),
            ],
            37529.0,
        ),
    ];
    for (kt, modes, stiffest) in table {
        let m = modal(kt);
        for &(wx, wy, zeta_x, share_x) in modes {
            let mx = closest(&m, Direction::X, wx);
            let my = closest(&m, Direction::Y, wy);
            assert!(
                rel(mx.omega_n, wx) < 0.01,
                "kt {kt}: x mode {} vs {wx}",
                mx.omega_n
            );
            assert!(
                rel(my.omega_n, wy) < 0.01,
                "kt {kt}: y mode {} vs {wy}",
                my.omega_n
            );
            // ζ and the share are printed with two digits.
            assert!(
                (mx.zeta - zeta_x).abs() <= 0.006,
                "kt {kt}: ζ {} vs {zeta_x}",
                mx.zeta
            );
            assert!(
                (mx.disk_share - share_x).abs() <= 0.006,
                "kt {kt}: share {}",
                mx.disk_share
            );
        }
        assert!(
            rel(m.lambda_max, stiffest) < 0.01,
            "kt {kt}: |λ|max {}",
            m.lambda_max
        );
    }
}

#[test]
fn stator_mode_and_rk4_limit() {
    let m = modal(2.5e6);
    let stator = m
        .modes
        .iter()
        .find(|mode| mode.dominant_body == "stator")
        .expect("a stator mode");
    assert!(rel(stator.omega_n, 7092.0) < 0.01);
    assert!((stator.zeta - 0.009).abs() < 0.001);
    // §8.1: static, kt ≤ 2.5e6: 2.83/|λ| ≈ 370 µs; kt 2.5e9: 75 µs.
    assert!(rel(m.rk4_max_step, 373.6e-6) < 0.01, "{}", m.rk4_max_step);
    assert!(rel(modal(2.5e9).rk4_max_step, 75.4e-6) < 0.01);
}
