//! Flags that build a parameter set: preset → file → --kt/--kr → --set, then validation.

use crate::model::Params;
use anyhow::{Context, Result, bail};
use clap::Args;
use std::path::PathBuf;

#[derive(Args, Debug, Clone)]
pub struct ModelArgs {
    /// Parameter preset: paper_printed, paper_fig5, paper_literal_friction, fig6a … fig6f.
    #[arg(long, default_value = "paper_printed", value_name = "NAME")]
    pub preset: String,
    /// Parameter file (TOML, or JSON with extension .json) applied on top of the preset;
    /// keys as `rotorsweep params` prints them.
    #[arg(long, value_name = "FILE")]
    pub params: Option<PathBuf>,
    /// Override one parameter, e.g. --set f=0.12 --set gravity=off (repeatable, applied last).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
}

impl ModelArgs {
    /// The validated parameter set; `kt`/`kr` (if given) apply before `--set`.
    pub fn build(&self, kt: Option<f64>, kr: Option<f64>) -> Result<Params> {
        let mut p = Params::preset(&self.preset)?;
        if let Some(path) = &self.params {
            p.apply_file(path)?;
        }
        if let Some(kt) = kt {
            p.set_f64("kt", kt)?;
        }
        if let Some(kr) = kr {
            p.set_f64("kr", kr)?;
        }
        let mut pairs = Vec::new();
        for item in &self.set {
            let Some((key, value)) = item.split_once('=') else {
                bail!("--set {item:?}: expected KEY=VALUE");
            };
            pairs.push((item, key.trim(), value));
        }
        // The command line as one set of keys (--kt, --kr and every --set).
        let flags = [kt.map(|_| "kt"), kr.map(|_| "kr")].into_iter().flatten();
        Params::check_distinct(flags.chain(pairs.iter().map(|(_, k, _)| *k)))
            .context("on the command line")?;
        for (item, key, value) in pairs {
            p.set_str(key, value)
                .with_context(|| format!("in --set {item}"))?;
        }
        p.validate()?;
        Ok(p)
    }
}
