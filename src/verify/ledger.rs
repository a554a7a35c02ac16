//! The comparisons of one check, collected as they are made, and the verdict they give.

use super::{Check, Comparison};
use crate::plan::AxisKind;
use crate::results::Results;
use crate::vocab::Status;
use anyhow::Result;

/// The comparisons of one check, collected as they are made.
pub(super) struct Ledger(pub Vec<Comparison>);

impl Ledger {
    /// The row's cells of the swept parameters beyond speed, kt and kr, exactly as the
    /// grid of the manifest gives them.
    pub fn extra_parameters(
        &mut self,
        results: &Results,
        row: usize,
        p: &crate::model::Params,
    ) -> Result<()> {
        for axis in results.plan.extra_param_axes() {
            if let AxisKind::Param(key) = &axis.kind {
                let stored = &results.instances.rows[row][results.column(&axis.name)?];
                self.exact(
                    &axis.name,
                    "manifest",
                    stored,
                    &crate::io::format_number(p.get_f64(key)?),
                );
            }
        }
        Ok(())
    }

    /// When the sweep, the twin or the reference failed: the status comparison (failed
    /// instances agree when every path failed), and true — the check ends there.
    pub fn failed_paths(&mut self, stored: Status, twin: Status, reference: Status) -> bool {
        let failed = [stored, twin, reference].map(|s| s != Status::Ok);
        if !failed.contains(&true) {
            return false;
        }
        self.push(
            &format!(
                "status (sweep {}, twin {}, reference {})",
                stored.name(),
                twin.name(),
                reference.name()
            ),
            "reference",
            if failed.contains(&false) { 1.0 } else { 0.0 },
            0.0,
        );
        true
    }
    /// The `fail_rev` cell is set exactly when the stored status is not ok.
    pub fn fail_rev(&mut self, cell: &str, ok: bool) {
        self.exact(
            "fail_rev",
            "status",
            if cell.is_empty() { "" } else { "set" },
            if ok { "" } else { "set" },
        );
    }

    /// `difference` within `bound` (a NaN difference never passes).
    pub fn push(&mut self, what: &str, against: &'static str, difference: f64, bound: f64) {
        let ok = difference <= bound;
        self.0.push(Comparison {
            what: what.into(),
            against,
            difference,
            bound,
            ok,
        });
    }
    /// `stored` equals `expected` exactly (the text of a cell).
    pub fn exact(&mut self, what: &str, against: &'static str, stored: &str, expected: &str) {
        let ok = stored == expected;
        self.0.push(Comparison {
            what: format!("{what} ({stored:?}, expected {expected:?})"),
            against,
            difference: if ok { 0.0 } else { 1.0 },
            bound: 0.0,
            ok,
        });
    }
}

/// The verdict: the check agrees when every comparison passed; the failed ones in words.
pub(super) fn finish(mut check: Check, ledger: Ledger) -> Check {
    let failed: Vec<String> = ledger
        .0
        .iter()
        .filter(|c| !c.ok)
        .map(|c| {
            format!(
                "{} against the {}: {:.3e} > {:.3e}",
                c.what, c.against, c.difference, c.bound
            )
        })
        .collect();
    check.agrees = failed.is_empty();
    check.reason = failed.join("; ");
    check.comparisons = ledger.0;
    check
}
