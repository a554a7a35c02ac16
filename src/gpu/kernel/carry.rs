//! A continuation's next value carried on the device (the `carry` entry point).

use super::*;

impl GpuBackend {
    /// Carries the slots of `carried` that hold a rule from the end states in the state
    /// buffer to their next value's start, on the device (the `carry` entry point: the
    /// host's [`Carry::apply`] in the run's precision, with the same bits).
    pub(super) fn carry<T: GpuReal>(&self, carried: &[Option<Carry>]) -> Result<()> {
        let b = self.buffers.as_ref().expect("buffers");
        let mut rules: Vec<T> = vec![T::from_f64(0.0); carried.len() * CARRY_REALS];
        let mut slots: Vec<u32> = Vec::new();
        for (i, rule) in carried.iter().enumerate() {
            if let Some(rule) = rule {
                let r = &mut rules[i * CARRY_REALS..(i + 1) * CARRY_REALS];
                for (to, &shift) in r.iter_mut().zip(&rule.shift) {
                    *to = T::from_f64(shift);
                }
                r[CARRY_REALS - 1] = T::from_f64(rule.ratio);
                slots.push(i as u32);
            }
        }
        self.ctx
            .queue
            .write_buffer(&b.carry, 0, bytemuck::cast_slice(&rules));
        self.ctx
            .queue
            .write_buffer(&b.active, 0, bytemuck::cast_slice(&slots));
        let run = GpuRun {
            count: carried.len() as u32,
            active: slots.len() as u32,
            ..GpuRun::default()
        };
        self.dispatch(Entry::Carry, &[run])
            .context("while carrying the continuation's states on the device")
    }
}
