//! Adapter discovery and selection, and the device of a GPU run.

pub use crate::sweep::AdapterSummary;
use crate::vocab::Precision;
use anyhow::{Context, Result, anyhow, bail};
use std::sync::{Arc, Mutex};

/// The wgpu backends named by `--gpu-backend` (comma list), or all of them.
pub fn parse_backends(name: Option<&str>) -> Result<wgpu::Backends> {
    let Some(name) = name else {
        return Ok(wgpu::Backends::from_env().unwrap_or(wgpu::Backends::all()));
    };
    let mut backends = wgpu::Backends::empty();
    for part in name.split(',') {
        backends |= match part.trim().to_ascii_lowercase().as_str() {
            "vulkan" | "vk" => wgpu::Backends::VULKAN,
            "gl" | "gles" | "opengl" => wgpu::Backends::GL,
            "metal" => wgpu::Backends::METAL,
            "dx12" | "d3d12" => wgpu::Backends::DX12,
            "all" => wgpu::Backends::all(),
            other => bail!(
                "--gpu-backend {other:?}: unknown backend (use vulkan, gl, metal, dx12 or all)"
            ),
        };
    }
    Ok(backends)
}

fn new_instance(backends: wgpu::Backends) -> wgpu::Instance {
    wgpu::Instance::new(wgpu::InstanceDescriptor {
        backends,
        ..wgpu::InstanceDescriptor::new_without_display_handle()
    })
}

fn backend_name(b: wgpu::Backend) -> String {
    match b {
        wgpu::Backend::Vulkan => "vulkan",
        wgpu::Backend::Gl => "gl",
        wgpu::Backend::Metal => "metal",
        wgpu::Backend::Dx12 => "dx12",
        wgpu::Backend::BrowserWebGpu => "webgpu",
        wgpu::Backend::Noop => "noop",
    }
    .to_string()
}

fn device_type_name(t: wgpu::DeviceType) -> &'static str {
    match t {
        wgpu::DeviceType::DiscreteGpu => "discrete",
        wgpu::DeviceType::IntegratedGpu => "integrated",
        wgpu::DeviceType::VirtualGpu => "virtual",
        wgpu::DeviceType::Cpu => "cpu",
        wgpu::DeviceType::Other => "other",
    }
}

/// Preference of `auto`: real GPUs first, then software adapters; Vulkan before GL.
fn rank(info: &wgpu::AdapterInfo) -> (u8, u8) {
    let device = match info.device_type {
        wgpu::DeviceType::DiscreteGpu => 0,
        wgpu::DeviceType::IntegratedGpu => 1,
        wgpu::DeviceType::VirtualGpu => 2,
        wgpu::DeviceType::Cpu => 3,
        wgpu::DeviceType::Other => 4,
    };
    let backend = match info.backend {
        wgpu::Backend::Vulkan => 0,
        wgpu::Backend::Metal | wgpu::Backend::Dx12 => 1,
        _ => 2,
    };
    (device, backend)
}

fn summarise(index: usize, adapter: &wgpu::Adapter) -> AdapterSummary {
    let info = adapter.get_info();
    let limits = adapter.limits();
    AdapterSummary {
        index,
        name: info.name.clone(),
        backend: backend_name(info.backend),
        device_type: device_type_name(info.device_type).to_string(),
        driver: info.driver.clone(),
        driver_info: info.driver_info.clone(),
        pci_bus_id: info.device_pci_bus_id.clone(),
        shader_f64: adapter.features().contains(wgpu::Features::SHADER_F64),
        max_storage_buffer_binding_size: limits.max_storage_buffer_binding_size,
        max_buffer_size: limits.max_buffer_size,
        max_storage_buffers_per_shader_stage: limits.max_storage_buffers_per_shader_stage,
        max_compute_workgroups_per_dimension: limits.max_compute_workgroups_per_dimension,
        max_compute_invocations_per_workgroup: limits.max_compute_invocations_per_workgroup,
    }
}

/// Every adapter of `backends`, in the order `--adapter INDEX` refers to.
pub fn enumerate(backends: wgpu::Backends) -> Vec<wgpu::Adapter> {
    let instance = new_instance(backends);
    pollster::block_on(instance.enumerate_adapters(backends))
}

/// Summaries of every adapter of `backends`.
pub fn list_adapters(backends: wgpu::Backends) -> Vec<AdapterSummary> {
    enumerate(backends)
        .iter()
        .enumerate()
        .map(|(i, a)| summarise(i, a))
        .collect()
}

/// Index of the adapter `auto` chooses.
pub fn auto_choice(adapters: &[wgpu::Adapter]) -> Option<usize> {
    (0..adapters.len()).min_by_key(|&i| rank(&adapters[i].get_info()))
}

/// `--adapter`: an index into the list, a PCI bus id, or a case-insensitive part of the name.
pub fn select(adapters: &[wgpu::Adapter], selector: &str) -> Result<usize> {
    if let Ok(i) = selector.parse::<usize>() {
        return if i < adapters.len() {
            Ok(i)
        } else {
            Err(anyhow!(
                "--adapter {i}: there are {} adapters (0..{}); see `rotorsweep info`",
                adapters.len(),
                adapters.len().saturating_sub(1)
            ))
        };
    }
    let wanted = selector.to_ascii_lowercase();
    let infos: Vec<wgpu::AdapterInfo> = adapters.iter().map(|a| a.get_info()).collect();
    let bus = pci_bus_id(selector);
    if let Some(i) = infos
        .iter()
        .position(|info| bus.is_some() && pci_bus_id(&info.device_pci_bus_id) == bus)
    {
        return Ok(i);
    }
    let matches: Vec<usize> = (0..infos.len())
        .filter(|&i| infos[i].name.to_ascii_lowercase().contains(&wanted))
        .collect();
    match matches.as_slice() {
        [] => bail!(
            "--adapter {selector:?}: no adapter has that index, PCI bus id or name (found: {})",
            infos
                .iter()
                .map(|i| format!("{:?}", i.name))
                .collect::<Vec<_>>()
                .join(", ")
        ),
        // Several backends may expose one device: take the preferred one.
        _ => Ok(*matches
            .iter()
            .min_by_key(|&&i| rank(&infos[i]))
            .expect("non-empty")),
    }
}

/// A PCI bus id `[domain:]bus:device.function` (hex) as numbers, so that nvidia-smi's
/// `00000000:17:00.0` and the driver's `0000:17:00.0` compare equal.
fn pci_bus_id(text: &str) -> Option<(u32, u32, u32, u32)> {
    let (rest, function) = text.trim().rsplit_once('.')?;
    let parts: Vec<&str> = rest.split(':').collect();
    let hex = |s: &str| u32::from_str_radix(s, 16).ok();
    let (domain, bus, device) = match parts.as_slice() {
        [d, b, v] => (hex(d)?, hex(b)?, hex(v)?),
        [b, v] => (0, hex(b)?, hex(v)?),
        _ => return None,
    };
    Some((domain, bus, device, hex(function)?))
}

/// A device ready for the sweep kernels.
pub struct GpuContext {
    pub adapter: AdapterSummary,
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    pub limits: wgpu::Limits,
    /// The first uncaptured device error (validation, out of memory, loss).
    pub errors: Arc<Mutex<Option<String>>>,
}

impl GpuContext {
    /// Opens the adapter chosen by `selector` (or `auto`) among `backends`.
    pub fn open(
        backends: wgpu::Backends,
        selector: Option<&str>,
        precision: Precision,
    ) -> Result<Self> {
        let adapters = enumerate(backends);
        if adapters.is_empty() {
            bail!(
                "no GPU adapter found (backends {backends:?}); install a driver (on Debian: apt-get install mesa-vulkan-drivers) or use --backend cpu"
            );
        }
        let index = match selector {
            Some(s) => select(&adapters, s)?,
            None => auto_choice(&adapters).expect("non-empty"),
        };
        let adapter = &adapters[index];
        let summary = summarise(index, adapter);
        let mut features = wgpu::Features::empty();
        if precision == Precision::F64 {
            if !summary.shader_f64 {
                bail!(
                    "adapter {:?} ({}) has no SHADER_F64: use --precision f32, another adapter, or --backend cpu",
                    summary.name,
                    summary.backend
                );
            }
            features |= wgpu::Features::SHADER_F64;
        }
        let limits = adapter.limits();
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("rotorsweep"),
            required_features: features,
            required_limits: limits.clone(),
            ..Default::default()
        }))
        .with_context(|| format!("cannot open adapter {:?}", summary.name))?;
        let errors = Arc::new(Mutex::new(None));
        let sink = errors.clone();
        device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
            let mut slot = sink.lock().expect("error slot");
            slot.get_or_insert_with(|| e.to_string());
        }));
        let lost = errors.clone();
        device.set_device_lost_callback(move |reason, message| {
            let mut slot = lost.lock().expect("error slot");
            slot.get_or_insert_with(|| format!("device lost ({reason:?}): {message}"));
        });
        Ok(GpuContext {
            adapter: summary,
            device,
            queue,
            limits,
            errors,
        })
    }

    /// The first device error since the context opened, if any.
    pub fn take_error(&self) -> Option<String> {
        self.errors.lock().expect("error slot").clone()
    }
}

#[cfg(test)]
mod tests {
    use super::pci_bus_id;

    #[test]
    fn pci_bus_ids_compare_by_value() {
        assert_eq!(pci_bus_id("00000000:17:00.0"), pci_bus_id("0000:17:00.0"));
        assert_eq!(pci_bus_id("17:00.0"), Some((0, 0x17, 0, 0)));
        assert_eq!(pci_bus_id("0000:3B:00.1"), Some((0, 0x3b, 0, 1)));
        assert_eq!(pci_bus_id("llvmpipe"), None);
        assert_eq!(pci_bus_id("0"), None);
    }
}
