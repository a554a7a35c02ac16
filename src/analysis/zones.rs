//! Vibration severity zones A–D, the evaluation guidelines of ISO 7919 / ISO 10816 (now ISO
//! 20816) for classes of machines: where a response would sit on the scales an engineer's
//! customer signs against. They are not limits for this test rotor. Defined once, for the
//! writer and `verify`.
//!
//! * **Shaft** (relative displacement, ISO 7919-3:1996 Annex A, industrial machines): the
//!   larger peak-to-peak S_p-p of the two directions against the speed-dependent boundaries
//!   A/B = 4800/√n, B/C = 9000/√n, C/D = 13200/√n µm, n in r/min ([`SHAFT_COEFFICIENTS`]).
//! * **Casing** (bearing-housing vibration velocity, ISO 10816-3:2009 / ISO 20816-3:2022
//!   Table A.1/A.2): the larger r.m.s. velocity of the two directions, integrated from the
//!   casing acceleration in the frequency domain over the standard's band (10–1000 Hz, or
//!   2–1000 Hz at 600 r/min and below), against the boundaries of the machine group and
//!   support chosen in `[assessment]` ([`casing_boundaries`]).

use rustfft::{FftPlanner, num_complex::Complex};

/// A severity zone.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Zone {
    /// Newly commissioned machines.
    A,
    /// Acceptable for unrestricted long-term operation.
    B,
    /// Restricted operation.
    C,
    /// Damage may occur.
    D,
}

impl Zone {
    pub fn name(self) -> &'static str {
        match self {
            Zone::A => "A",
            Zone::B => "B",
            Zone::C => "C",
            Zone::D => "D",
        }
    }
}

/// The zone of `value` against the boundaries A/B, B/C, C/D (a value on a boundary lies in
/// the worse zone); `None` for NaN.
pub fn zone(value: f64, boundaries: [f64; 3]) -> Option<Zone> {
    if value.is_nan() {
        return None;
    }
    Some(if value < boundaries[0] {
        Zone::A
    } else if value < boundaries[1] {
        Zone::B
    } else if value < boundaries[2] {
        Zone::C
    } else {
        Zone::D
    })
}

/// ISO 7919-3 Annex A: the shaft's zone boundaries are these over √n [µm, n in r/min].
pub const SHAFT_COEFFICIENTS: [f64; 3] = [4800.0, 9000.0, 13200.0];

/// r/min of `speed` [rad/s].
pub fn rpm(speed: f64) -> f64 {
    speed * 60.0 / std::f64::consts::TAU
}

/// The shaft boundaries [µm p-p] at `speed` [rad/s].
pub fn shaft_boundaries(speed: f64) -> [f64; 3] {
    let root = rpm(speed).sqrt();
    SHAFT_COEFFICIENTS.map(|c| c / root)
}

/// The machine groups of ISO 10816-3 / 20816-3.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Group {
    /// Large machines, rated power above 300 kW.
    One,
    /// Medium-size machines, 15–300 kW.
    Two,
}

/// The casing boundaries [mm/s r.m.s.] of `group` on `rigid` or flexible supports
/// (ISO 10816-3:2009 Tables A.1 and A.2; the same in ISO 20816-3:2022).
pub fn casing_boundaries(group: Group, rigid: bool) -> [f64; 3] {
    match (group, rigid) {
        (Group::One, true) => [2.3, 4.5, 7.1],
        (Group::One, false) => [3.5, 7.1, 11.0],
        (Group::Two, true) => [1.4, 2.8, 4.5],
        (Group::Two, false) => [2.3, 4.5, 7.1],
    }
}

/// The measurement band [Hz] at `speed` [rad/s]: 10–1000 Hz above 600 r/min, 2–1000 Hz at
/// 600 r/min and below.
pub fn casing_band(speed: f64) -> (f64, f64) {
    if rpm(speed) > 600.0 {
        (10.0, 1000.0)
    } else {
        (2.0, 1000.0)
    }
}

/// The r.m.s. velocity [mm/s] in `band` [Hz] of an acceleration `accel` [m/s²] sampled every
/// `dt` seconds: each spectral line of the acceleration (rectangular window over the whole
/// record; a constant offset lies in the DC bin alone, which is never in a band) divided by
/// 2πf, the r.m.s. of the lines in the band, its edges included. Exact for a record of
/// whole periods of each line.
pub fn velocity_rms_mm_s(accel: &[f64], dt: f64, band: (f64, f64)) -> f64 {
    let n = accel.len();
    if n < 4 || accel.iter().any(|a| !a.is_finite()) {
        return f64::NAN;
    }
    let mut buffer: Vec<Complex<f64>> = accel.iter().map(|&a| Complex::new(a, 0.0)).collect();
    FftPlanner::new().plan_fft_forward(n).process(&mut buffer);
    let df = 1.0 / (n as f64 * dt);
    let mut square = 0.0;
    for (k, z) in buffer.iter().enumerate().take(n / 2 + 1).skip(1) {
        let f = k as f64 * df;
        if f < band.0 || f > band.1 {
            continue;
        }
        // One-sided amplitude of the line (the Nyquist bin is not doubled).
        let amp = if n.is_multiple_of(2) && k == n / 2 {
            1.0
        } else {
            2.0
        } * z.norm()
            / n as f64;
        let v = amp / (std::f64::consts::TAU * f);
        square += v * v / 2.0;
    }
    1e3 * square.sqrt()
}

/// A response's zone cells (`zone_shaft`, `zone_casing`; empty where not judged): the shaft
/// from its disk peak-to-peak `p2p` (x, y) [µm] at `speed` [rad/s]; the casing from its
/// acceleration `casing` (x, y) [m/s²], sampled `samples_per_rev` times a revolution, with
/// the group and support `classes` (`None`: not judged). A response that did not run to its
/// end (`ok` false: diverged, non-finite) is not judged at all.
pub fn zone_cells(
    ok: bool,
    speed: f64,
    p2p: (f64, f64),
    casing: &[[f64; 2]],
    samples_per_rev: u32,
    classes: Option<(Group, bool)>,
) -> [String; 2] {
    let name = |z: Option<Zone>| z.map_or(String::new(), |z| z.name().to_string());
    if !ok {
        return [String::new(), String::new()];
    }
    let shaft = zone(p2p.0.max(p2p.1), shaft_boundaries(speed));
    let housing = classes
        .filter(|_| !casing.is_empty() && samples_per_rev > 0)
        .and_then(|(group, rigid)| {
            let dt = std::f64::consts::TAU / (speed * samples_per_rev as f64);
            let band = casing_band(speed);
            let rms = |k: usize| {
                let a: Vec<f64> = casing.iter().map(|c| c[k]).collect();
                velocity_rms_mm_s(&a, dt, band)
            };
            zone(rms(0).max(rms(1)), casing_boundaries(group, rigid))
        });
    [name(shaft), name(housing)]
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::TAU;

    #[test]
    fn the_shaft_boundaries_fall_with_the_square_root_of_speed() {
        // 3600 r/min (120π rad/s): √n = 60, so 80, 150 and 220 µm.
        let b = shaft_boundaries(120.0 * std::f64::consts::PI);
        for (got, want) in b.iter().zip([80.0, 150.0, 220.0]) {
            assert!((got - want).abs() < 1e-9, "{b:?}");
        }
        assert_eq!(zone(79.9, b), Some(Zone::A));
        assert_eq!(
            zone(80.0, b),
            Some(Zone::B),
            "a boundary lies in the worse zone"
        );
        assert_eq!(zone(149.9, b), Some(Zone::B));
        assert_eq!(zone(150.0, b), Some(Zone::C));
        assert_eq!(zone(219.9, b), Some(Zone::C));
        assert_eq!(zone(220.0, b), Some(Zone::D));
        assert_eq!(zone(f64::NAN, b), None);
        assert_eq!(
            [Zone::A, Zone::B, Zone::C, Zone::D].map(Zone::name),
            ["A", "B", "C", "D"]
        );
    }

    #[test]
    fn the_casing_tables_and_band_are_the_standards() {
        assert_eq!(casing_boundaries(Group::One, true), [2.3, 4.5, 7.1]);
        assert_eq!(casing_boundaries(Group::One, false), [3.5, 7.1, 11.0]);
        assert_eq!(casing_boundaries(Group::Two, true), [1.4, 2.8, 4.5]);
        assert_eq!(casing_boundaries(Group::Two, false), [2.3, 4.5, 7.1]);
        // 600 r/min is 20π rad/s: the low band up to it, the high one above.
        let at = 20.0 * std::f64::consts::PI;
        assert_eq!(casing_band(at), (2.0, 1000.0));
        assert_eq!(casing_band(at * 1.001), (10.0, 1000.0));
    }

    #[test]
    fn the_velocity_of_a_sinusoidal_acceleration_is_its_amplitude_over_omega() {
        // a(t) = A sin(2πft): v = A/(2πf) peak, /√2 r.m.s.; 50 Hz and 2000 Hz (outside the
        // band) over whole periods.
        let (dt, n) = (1.0 / 8192.0, 8192);
        let accel: Vec<f64> = (0..n)
            .map(|j| {
                let t = j as f64 * dt;
                3.0 * (TAU * 50.0 * t).sin() + 40.0 * (TAU * 2000.0 * t).cos() + 0.5
            })
            .collect();
        let v = velocity_rms_mm_s(&accel, dt, (10.0, 1000.0));
        let want = 1e3 * 3.0 / (TAU * 50.0) / 2f64.sqrt();
        assert!((v - want).abs() < 1e-9 * want, "{v} against {want}");
        // The 2000 Hz line counts once the band reaches it; two lines add in quadrature.
        let both = velocity_rms_mm_s(&accel, dt, (10.0, 3000.0));
        let high = 1e3 * 40.0 / (TAU * 2000.0) / 2f64.sqrt();
        assert!((both - want.hypot(high)).abs() < 1e-9 * both);
        assert!(velocity_rms_mm_s(&accel[..3], dt, (10.0, 1000.0)).is_nan());
        // The band's edges are in it: 1 Hz bins, lines at 9 and 1001 Hz of 2 mm/s peak and at
        // 10 and 1000 Hz of 1 mm/s; only 10 and 1000 count.
        let v_of = |f: f64, mm_s: f64| 1e-3 * mm_s * TAU * f;
        let edges: Vec<f64> = (0..n)
            .map(|j| {
                let t = j as f64 * dt;
                [(9.0, 2.0), (10.0, 1.0), (1000.0, 1.0), (1001.0, 2.0)]
                    .iter()
                    .map(|&(f, v)| v_of(f, v) * (TAU * f * t).cos())
                    .sum::<f64>()
            })
            .collect();
        let v = velocity_rms_mm_s(&edges, dt, (10.0, 1000.0));
        assert!((v - 1.0).abs() < 1e-9, "two lines of 1 mm/s peak: {v}");
        // Lines above the Nyquist frequency (4096 Hz here) do not exist: an open band holds
        // the one-sided spectrum once.
        let open = velocity_rms_mm_s(&accel, dt, (10.0, f64::INFINITY));
        assert!((open - both).abs() < 1e-9 * both, "{open} against {both}");
        // The Nyquist bin is not doubled: ±A alternating at 8 samples of 1/2000 s (1000 Hz).
        let nyquist: Vec<f64> = (0..8)
            .map(|j| if j % 2 == 0 { 2.0 } else { -2.0 })
            .collect();
        let v = velocity_rms_mm_s(&nyquist, 1.0 / 2000.0, (10.0, 1000.0));
        let want = 1e3 * 2.0 / (TAU * 1000.0) / 2f64.sqrt();
        assert!((v - want).abs() < 1e-9 * want, "{v} against {want}");
        // Four samples are enough: a 500 Hz line of 4 samples at 1/2000 s.
        let four: Vec<f64> = (0..4)
            .map(|j| (TAU * 500.0 * j as f64 / 2000.0).sin())
            .collect();
        assert!(velocity_rms_mm_s(&four, 1.0 / 2000.0, (10.0, 1000.0)) > 0.0);
    }

    #[test]
    fn a_responses_zones_come_from_its_larger_direction() {
        // 3600 r/min: shaft boundaries 80, 150, 220 µm; y the larger p2p.
        let speed = 120.0 * std::f64::consts::PI;
        let none: [[f64; 2]; 0] = [];
        assert_eq!(
            zone_cells(true, speed, (10.0, 100.0), &none, 32, None),
            ["B", ""]
        );
        // The casing at 1X (60 Hz): x at 4 mm/s r.m.s. (group 1 rigid: zone B), y at 1.
        let spr = 32usize;
        let w = std::f64::consts::TAU * 60.0;
        let accel: Vec<[f64; 2]> = (0..spr * 10)
            .map(|j| {
                let phi = TAU * j as f64 / spr as f64;
                let amp = |v_rms: f64| 1e-3 * v_rms * 2f64.sqrt() * w;
                [amp(4.0) * phi.cos(), amp(1.0) * phi.sin()]
            })
            .collect();
        let cells = zone_cells(
            true,
            speed,
            (10.0, 10.0),
            &accel,
            spr as u32,
            Some((Group::One, true)),
        );
        assert_eq!(cells, ["A", "B"]);
        // Group 2 rigid: 4 mm/s is zone C; flexible, B.
        let g2 = |rigid| {
            zone_cells(
                true,
                speed,
                (0.0, 0.0),
                &accel,
                spr as u32,
                Some((Group::Two, rigid)),
            )
        };
        assert_eq!(g2(true)[1], "C");
        assert_eq!(g2(false)[1], "B");
        // A response that did not finish is not judged, though its values would be.
        let failed = zone_cells(
            false,
            speed,
            (100.0, 100.0),
            &accel,
            spr as u32,
            Some((Group::One, true)),
        );
        assert_eq!(failed, ["", ""]);
        // No casing record, or no sampling rate to read it at: the housing is not judged.
        let one = Some((Group::One, true));
        assert_eq!(
            zone_cells(true, speed, (10.0, 10.0), &none, 32, one),
            ["A", ""]
        );
        assert_eq!(
            zone_cells(true, speed, (10.0, 10.0), &accel, 0, one),
            ["A", ""]
        );
    }
}
