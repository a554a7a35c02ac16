use super::*;

#[test]
fn a_ramps_summary_cells_are_its_peaks_and_rub_speeds_blank_where_it_did_not_rub_or_failed() {
    let sum = runup::Summary {
        peak_p2p_x: 42.5,
        peak_speed: 1250.0,
        peak_amp_1x: 20.25,
        rub_onset_speed: 1210.5,
        rub_end_speed: f64::NAN,
    };
    // Rubbing from 1210.5 rad/s to the end of the ramp (no end speed).
    assert_eq!(
        ramp_summary_cells(&sum, true),
        ["42.5", "1250", "20.25", "1210.5", ""].map(String::from)
    );
    // A failed instance: its peaks are nan, its rub speeds blank.
    assert_eq!(
        ramp_summary_cells(&sum, false),
        ["nan", "nan", "nan", "", ""].map(String::from)
    );
    let no_rub = runup::Summary {
        rub_onset_speed: f64::NAN,
        rub_end_speed: f64::NAN,
        ..sum
    };
    assert_eq!(
        ramp_summary_cells(&no_rub, true)[3..],
        ["", ""].map(String::from)
    );
}
