//! A claim of the paper and what rotorsweep measured, with its verdict.

use serde::Serialize;

/// Agreement of a claim with the measurement.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Verdict {
    Agrees,
    Partly,
    Disagrees,
}

impl Verdict {
    pub fn name(self) -> &'static str {
        match self {
            Verdict::Agrees => "agrees",
            Verdict::Partly => "partly",
            Verdict::Disagrees => "disagrees",
        }
    }
}

/// One claim of the paper and what rotorsweep measured.
#[derive(Clone, Debug, Serialize)]
pub struct Claim {
    pub id: String,
    pub figure: String,
    /// What the paper says.
    pub paper: String,
    /// What rotorsweep measured, in words with numbers.
    pub measured: String,
    pub verdict: Verdict,
    /// How it was computed: the integrator and its steps (e.g. `RK4 f32, 864 steps/rev`).
    pub integration: String,
    /// The measured numbers.
    pub values: serde_json::Value,
}
