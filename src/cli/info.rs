//! `rotorsweep info`: the adapters found, and what `--backend auto` would choose.

use crate::gpu::context::{auto_choice, enumerate, list_adapters, parse_backends};
use clap::Args;

#[derive(Args, Debug)]
pub struct InfoArgs {
    /// Only these GPU APIs (vulkan, gl, …; default all, or WGPU_BACKEND).
    #[arg(long, value_name = "API")]
    pub gpu_backend: Option<String>,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: InfoArgs) -> anyhow::Result<()> {
    let backends = parse_backends(args.gpu_backend.as_deref())?;
    let adapters = list_adapters(backends);
    let choice = auto_choice(&enumerate(backends));
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    if args.json {
        let report = serde_json::json!({
            "adapters": adapters,
            "auto": match choice {
                Some(i) => serde_json::json!({"backend": "gpu", "adapter": i}),
                None => serde_json::json!({"backend": "cpu", "threads": threads}),
            },
        });
        crate::show!("{}", serde_json::to_string_pretty(&report)?);
        return Ok(());
    }
    if adapters.is_empty() {
        crate::show!("no GPU adapter found (APIs {backends:?})");
    }
    for a in &adapters {
        crate::show!("[{}] {} ({})", a.index, a.name, a.backend);
        crate::show!(
            "    device type {}, driver {} {}",
            a.device_type,
            a.driver,
            a.driver_info
        );
        if !a.pci_bus_id.is_empty() {
            crate::show!("    PCI bus id {}", a.pci_bus_id);
        }
        crate::show!(
            "    SHADER_F64 {}, max storage binding {} MiB, max buffer {} MiB, {} storage buffers per stage, {} workgroups per dimension",
            if a.shader_f64 { "yes" } else { "no" },
            a.max_storage_buffer_binding_size >> 20,
            a.max_buffer_size >> 20,
            a.max_storage_buffers_per_shader_stage,
            a.max_compute_workgroups_per_dimension
        );
    }
    match choice {
        Some(i) => crate::show!(
            "--backend auto chooses [{i}] {} ({})",
            adapters[i].name,
            adapters[i].backend
        ),
        None => crate::show!("--backend auto chooses the CPU backend ({threads} threads)"),
    }
    Ok(())
}
