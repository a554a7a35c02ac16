//! WGSL sources, composed from `shaders/`, and their validation with naga.

use crate::vocab::Precision;

const COMMON: &str = include_str!("../../shaders/common.wgsl");
const PHASE: &str = include_str!("../../shaders/phase.wgsl");
const MODEL: &str = include_str!("../../shaders/model.wgsl");
const HAND: &str = include_str!("../../shaders/hand.wgsl");
const RK4: &str = include_str!("../../shaders/rk4.wgsl");
const SETTLE: &str = include_str!("../../shaders/settle.wgsl");

/// Entry points of the sweep module.
pub const INTEGRATE_ENTRY: &str = "integrate";
pub const PROBE_ENTRY: &str = "probe_rhs";
pub const CARRY_ENTRY: &str = "carry";

/// Workgroup size of every entry point (`@workgroup_size(64)`).
pub const WORKGROUP_SIZE: u32 = 64;

/// The sweep module's source in `precision`: `alias real = f32|f64;` and the shader files,
/// the hand-written model (model.wgsl, hand.wgsl) as the loop's model.
pub fn sweep_source(precision: Precision) -> String {
    sweep_source_of(&format!("{MODEL}\n{HAND}"), precision)
}

/// The sweep module around `model`, a model's side of the loop (the interface rk4.wgsl names
/// at its top).
pub fn sweep_source_of(model: &str, precision: Precision) -> String {
    format!(
        "{}\n{COMMON}\n{PHASE}\n{model}\n{SETTLE}\n{RK4}",
        real_alias(precision)
    )
}

/// `alias real = f32;` or `f64`: the number type every kernel is written in.
pub fn real_alias(precision: Precision) -> String {
    let real = match precision {
        Precision::F32 => "f32",
        Precision::F64 => "f64",
    };
    format!("alias real = {real};")
}

/// The naga capabilities the module needs in `precision` (and nothing else, so that a stray
/// f64 in the f32 kernel fails validation).
pub fn capabilities(precision: Precision) -> naga::valid::Capabilities {
    match precision {
        Precision::F32 => naga::valid::Capabilities::empty(),
        Precision::F64 => naga::valid::Capabilities::FLOAT64,
    }
}

/// Parses and validates the module with exactly [`capabilities`].
pub fn validate(precision: Precision) -> Result<naga::Module, String> {
    let source = sweep_source(precision);
    let module = naga::front::wgsl::parse_str(&source).map_err(|e| e.emit_to_string(&source))?;
    naga::valid::Validator::new(naga::valid::ValidationFlags::all(), capabilities(precision))
        .validate(&module)
        .map_err(|e| e.emit_to_string(&source))?;
    Ok(module)
}
