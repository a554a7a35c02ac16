//! The device resources of the kernels: the bind-group layout and pipelines (per ball set,
//! N and Lyapunov switch) and the buffers of a batch (sized by [`DeviceBytes`]), in the
//! binding order of `shaders/common.wgsl`.

use super::layout::{GpuRun, KernelKey, pipeline_constants};
use super::memory::DeviceBytes;
use super::shader::{CARRY_ENTRY, INTEGRATE_ENTRY, PROBE_ENTRY};
use crate::analysis::lyapunov;
use crate::model::rhs::NY;
use crate::vocab::{DIVERGE_UM, Integration, Precision};

/// Byte stride of the uniform slots (the largest min_uniform_buffer_offset_alignment).
pub(super) const RUN_SLOT: u64 = 256;
/// Dispatches encoded into one submit at most (one uniform slot each).
pub(super) const MAX_DISPATCHES_PER_SUBMIT: u32 = 64;

pub(super) struct Pipelines {
    pub key: KernelKey,
    /// The generated model's source the pipelines run (None: the hand-written model's).
    pub model: Option<String>,
    pub layout: wgpu::BindGroupLayout,
    pub integrate: wgpu::ComputePipeline,
    /// The hand-written model's right-hand side probe (a generated model is probed by its
    /// own module, `model_wgsl::probe_source`).
    pub probe: Option<wgpu::ComputePipeline>,
    /// A continuation's carry on the device (`Carry`, in `rk4.wgsl`).
    pub carry: wgpu::ComputePipeline,
}

pub(super) struct Buffers {
    pub capacity: usize,
    pub run: wgpu::Buffer,
    pub coeffs: wgpu::Buffer,
    pub clocks: wgpu::Buffer,
    pub state: wgpu::Buffer,
    pub obs_real: wgpu::Buffer,
    pub obs_u32: wgpu::Buffer,
    pub poincare: wgpu::Buffer,
    pub series: wgpu::Buffer,
    pub rotor: wgpu::Buffer,
    pub growth: wgpu::Buffer,
    pub bins: wgpu::Buffer,
    pub bin_starts: wgpu::Buffer,
    pub settle: wgpu::Buffer,
    pub active: wgpu::Buffer,
    pub carry: wgpu::Buffer,
    pub readback: wgpu::Buffer,
    pub bind_group: wgpu::BindGroup,
    pub integration: Integration,
    /// What each instance takes.
    pub per: DeviceBytes,
}

impl Pipelines {
    /// The layout and the entry points of `module` for `key` (balls, N, the features):
    /// the hand-written model's when `model` is None, else the generated model's of that
    /// source (which has no ball-set constants and no probe).
    pub fn new(
        device: &wgpu::Device,
        module: &wgpu::ShaderModule,
        precision: Precision,
        key: KernelKey,
        integ: &Integration,
        model: Option<String>,
    ) -> Self {
        let storage = |binding: u32, read_only: bool| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Storage { read_only },
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        };
        let mut entries = vec![wgpu::BindGroupLayoutEntry {
            binding: 0,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                has_dynamic_offset: true,
                min_binding_size: wgpu::BufferSize::new(std::mem::size_of::<GpuRun>() as u64),
            },
            count: None,
        }];
        entries.extend((1..=3).map(|b| storage(b, true)));
        entries.extend((4..=10).map(|b| storage(b, false)));
        entries.push(storage(11, true));
        entries.push(storage(12, false));
        entries.push(storage(13, true));
        entries.push(storage(14, true));
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("rotorsweep sweep"),
            entries: &entries,
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("rotorsweep sweep"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let d0 = integ.lyapunov.then(|| lyapunov::d0_um(precision));
        let mut constants = pipeline_constants(&key, DIVERGE_UM, d0).to_vec();
        if model.is_some() {
            // The ball set is a hand-written-model constant; a generated model inlines its own.
            constants.retain(|(name, _)| !name.starts_with("BALL"));
        }
        let make = |entry: &str| {
            device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(entry),
                layout: Some(&pipeline_layout),
                module,
                entry_point: Some(entry),
                compilation_options: wgpu::PipelineCompilationOptions {
                    constants: &constants,
                    zero_initialize_workgroup_memory: false,
                },
                cache: None,
            })
        };
        Pipelines {
            key,
            layout,
            integrate: make(INTEGRATE_ENTRY),
            probe: model.is_none().then(|| make(PROBE_ENTRY)),
            carry: make(CARRY_ENTRY),
            model,
        }
    }
}

impl Buffers {
    /// Every buffer for `count` instances of `integ` that take `per` each, bound to `layout`.
    pub fn new(
        device: &wgpu::Device,
        layout: &wgpu::BindGroupLayout,
        per: DeviceBytes,
        count: usize,
        integ: &Integration,
    ) -> Self {
        let real = per.real;
        let make = |label: &str, size: u64, usage: wgpu::BufferUsages| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: size.max(16).next_multiple_of(4),
                usage,
                mapped_at_creation: false,
            })
        };
        use wgpu::BufferUsages as U;
        let n = count as u64;
        let storage_in = U::STORAGE | U::COPY_DST;
        let storage_out = U::STORAGE | U::COPY_DST | U::COPY_SRC;
        // The probe writes 32 reals per instance into `series`.
        let series_size = (per.series * n).max(NY as u64 * real * n);
        let run = make(
            "run",
            RUN_SLOT * MAX_DISPATCHES_PER_SUBMIT as u64,
            U::UNIFORM | U::COPY_DST,
        );
        let coeffs = make("coeffs", per.coeffs * n, storage_in);
        let clocks = make("clocks", per.clock * n, storage_in);
        let state = make("state", per.state * n, storage_out);
        let obs_real = make("obs_real", per.obs_real * n, storage_out);
        let obs_u32 = make("obs_u32", per.obs_u32 * n, storage_out);
        let poincare = make("poincare", per.poincare * n, storage_out);
        let series = make("series", series_size, storage_out);
        let rotor = make(
            "rotor",
            2 * (2 * integ.steps_per_rev as u64 + 1) * real,
            storage_in,
        );
        let growth = make("growth", per.growth * n, storage_out);
        let bins = make("bins", per.bins * n, storage_out);
        let bin_starts = make("bin_starts", per.bin_starts * n, storage_in);
        let settle = make("settle", per.settle * n, storage_in);
        let active = make("active", per.active * n, storage_in);
        let carry = make("carry", per.carry * n, storage_in);
        let readback_size =
            (per.state + per.obs_real + per.obs_u32 + per.poincare + per.growth + per.bins) * n
                + series_size;
        let readback = make("readback", readback_size, U::MAP_READ | U::COPY_DST);
        fn entry(binding: u32, buffer: &wgpu::Buffer) -> wgpu::BindGroupEntry<'_> {
            wgpu::BindGroupEntry {
                binding,
                resource: buffer.as_entire_binding(),
            }
        }
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("rotorsweep sweep"),
            layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                        buffer: &run,
                        offset: 0,
                        size: wgpu::BufferSize::new(std::mem::size_of::<GpuRun>() as u64),
                    }),
                },
                entry(1, &coeffs),
                entry(2, &clocks),
                entry(3, &rotor),
                entry(4, &state),
                entry(5, &obs_real),
                entry(6, &obs_u32),
                entry(7, &poincare),
                entry(8, &series),
                entry(9, &growth),
                entry(10, &bins),
                entry(11, &bin_starts),
                entry(12, &settle),
                entry(13, &active),
                entry(14, &carry),
            ],
        });
        Buffers {
            capacity: count,
            run,
            coeffs,
            clocks,
            state,
            obs_real,
            obs_u32,
            poincare,
            series,
            rotor,
            growth,
            bins,
            bin_starts,
            settle,
            active,
            carry,
            readback,
            bind_group,
            integration: *integ,
            per,
        }
    }
}
