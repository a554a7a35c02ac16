//! `rotorsweep params`: the full parameter set as TOML.

use super::model_args::ModelArgs;
use clap::Args;

#[derive(Args, Debug)]
pub struct ParamsArgs {
    #[command(flatten)]
    pub model: ModelArgs,
}

pub fn run(args: ParamsArgs) -> anyhow::Result<()> {
    let p = args.model.build(None, None)?;
    crate::io::write_to(
        crate::io::Stream::Out,
        format_args!(
            "# rotorsweep {} parameter set (preset {}), SI units\n{}",
            env!("CARGO_PKG_VERSION"),
            args.model.preset,
            p.to_toml()
        ),
        false,
    );
    Ok(())
}
