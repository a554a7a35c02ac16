//! The columns of an instance's row that follow from its stored arrays and λ alone:
//! `poincare_clusters` and `class` (docs/model.md §6.2), and with the series the strongest
//! lines of the disk x spectrum and the amplitudes at chosen orders. Defined once, for the
//! writer and for `verify`, which checks a stored row against its stored arrays.

use super::classify::classify;
use super::spectrum::order_lines;
use crate::io::format_number;

/// How the derived cells of a sweep's rows are computed.
pub struct Derived {
    /// Series samples per revolution (0: no series, no spectral cells).
    pub series_per_rev: u32,
    /// The orders of the amplitude columns.
    pub orders: Vec<f64>,
    /// The strongest lines listed.
    pub listed_lines: usize,
}

impl Derived {
    /// The cells, from the disk (x, y) Poincaré points [µm], the x peak-to-peak, λ (NaN when
    /// not computed) and the series' disk x [µm]: clusters, class, then with the series
    /// (order, amplitude) of each listed line (empty when there is none) and the amplitude
    /// at each order (`nan` when the instance failed or the series is too short).
    pub fn cells(
        &self,
        ok: bool,
        points: &[[f64; 2]],
        p2p_x: f64,
        lambda: f64,
        series_x: &[f64],
    ) -> Vec<String> {
        let (clusters, class) =
            classify(!ok, points, p2p_x, Some(lambda).filter(|l| l.is_finite()));
        let mut row = vec![clusters.to_string(), class.name()];
        if self.series_per_rev > 0 {
            let lines = (ok && series_x.len() >= 8).then(|| {
                order_lines(
                    series_x,
                    self.series_per_rev,
                    &self.orders,
                    self.listed_lines,
                )
            });
            for k in 0..self.listed_lines {
                let line = lines.as_ref().and_then(|l| l.strongest.get(k));
                row.push(line.map_or(String::new(), |l| format_number(l.0)));
                row.push(line.map_or(String::new(), |l| format_number(l.1)));
            }
            for k in 0..self.orders.len() {
                row.push(
                    lines
                        .as_ref()
                        .map_or("nan".into(), |l| format_number(l.at_orders[k])),
                );
            }
        }
        row
    }
}
