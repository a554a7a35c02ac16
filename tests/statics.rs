//! Static equilibrium targets of docs/model.md §4.

use crate::common::{params_kt, rel};
use rotorsweep::model::static_equilibrium;

#[test]
fn static_equilibrium_at_kt_2_5e6_matches_section_4() {
    let eq = static_equilibrium(&params_kt(2.5e6)).unwrap();
    let s = eq.summary();
    assert!(rel(s.disk_y_um, -158.23) < 1e-3, "disk y {}", s.disk_y_um);
    assert!(rel(s.race_offset_right_y_um, -9.88) < 1e-3);
    assert!(rel(s.race_offset_left_y_um, -9.88) < 1e-3);
    // The rub centre averaged over one ball pass: −157.65 µm, 0.05 µm off the phase-0 value.
    assert!(
        rel(s.rub_centre_y_um, -157.65) < 1e-3,
        "{}",
        s.rub_centre_y_um
    );
    assert!(s.disk_x_um.abs() < 1e-9);
    // The average computed here: the disk − stator offset of the static equilibria at 8
    // cage phases spread over one ball pitch 2π/Nb, each solved on its own. It is not the
    // phase-0 value, which lies ≈ 0.05 µm away (docs/model.md §4).
    let p = params_kt(2.5e6);
    let pitch = std::f64::consts::TAU / p.nb as f64;
    let mut sum = 0.0;
    for k in 0..8 {
        let mut at = p.clone();
        at.cage_phase0 = pitch * k as f64 / 8.0;
        sum += static_equilibrium(&at)
            .unwrap()
            .summary()
            .disk_minus_stator_y_um;
    }
    let average = sum / 8.0;
    assert!(
        (s.rub_centre_y_um - average).abs() < 1e-6,
        "rub centre {} against the 8-phase average {average}",
        s.rub_centre_y_um
    );
    let phase0 = s.disk_minus_stator_y_um;
    assert!(
        (average - phase0).abs() > 0.02,
        "the average {average} must differ from the phase-0 value {phase0}"
    );
}

#[test]
fn static_sag_over_the_support_stiffness_table() {
    // docs/model.md §4: disk y (abs), disk − stator [µm] against kt.
    for (kt, disk, disk_minus_stator) in [
        (2.5e5, -936.9, -936.4),
        (5e5, -504.3, -503.8),
        (2.5e6, -158.2, -157.7),
        (2.5e7, -80.4, -79.8),
        (2.5e8, -72.6, -72.0),
        (2.5e9, -71.8, -71.3),
    ] {
        let s = static_equilibrium(&params_kt(kt)).unwrap().summary();
        // The table is rounded to 0.1 µm.
        assert!(
            (s.disk_y_um - disk).abs() <= 0.051,
            "kt {kt}: disk {}",
            s.disk_y_um
        );
        assert!((s.disk_minus_stator_y_um - disk_minus_stator).abs() <= 0.051);
        assert!((s.stator_y_um - -0.53).abs() <= 0.006);
        assert!(rel(s.race_offset_right_y_um, -9.88) < 1e-3);
    }
}
