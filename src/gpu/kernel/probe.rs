//! The hand-written model's right-hand side evaluated on the device: a test probe.

use super::*;

impl GpuBackend {
    /// The right-hand side of each instance at its state, on the device (a test probe).
    pub fn probe_rhs(
        &mut self,
        batch: &Batch,
        states: &[[f64; NY]],
        rev: u32,
        half: u32,
    ) -> Result<Vec<[f64; NY]>> {
        match self.precision {
            Precision::F32 => self.probe_typed::<f32>(batch, states, rev, half),
            Precision::F64 => self.probe_typed::<f64>(batch, states, rev, half),
        }
    }

    fn probe_typed<T: GpuReal>(
        &mut self,
        batch: &Batch,
        states: &[[f64; NY]],
        rev: u32,
        half: u32,
    ) -> Result<Vec<[f64; NY]>> {
        let count = batch.instances.len();
        if states.len() != count {
            bail!("one state per instance");
        }
        self.upload::<T>(batch, &[])?;
        let b = self.buffers.as_ref().expect("buffers");
        let flat: Vec<T> = states.iter().flatten().map(|&x| T::from_f64(x)).collect();
        self.ctx
            .queue
            .write_buffer(&b.state, 0, bytemuck::cast_slice(&flat));
        self.dispatch(
            Entry::Probe,
            &[GpuRun {
                step0: rev,
                steps: half,
                steps_per_rev: batch.integration.steps_per_rev,
                count: count as u32,
                ..GpuRun::default()
            }],
        )?;
        let b = self.buffers.as_ref().expect("buffers");
        let size = (NY * count * std::mem::size_of::<T>()) as u64;
        let parts = self.read(&[(&b.series, size)])?;
        let values: Vec<T> = bytemuck::pod_collect_to_vec(&parts[0]);
        Ok(values
            .chunks(NY)
            .map(|c| std::array::from_fn(|j| c[j].into()))
            .collect())
    }
}
