//! The worst cases of a plan for the RK4 stability guard (docs/model.md §8.1), and the
//! validated plans that pass it: [`Plan::new`] refuses, before anything runs, a plan one of
//! whose instances would step above its RK4 stability limit.

use super::axes::{Axis, AxisKind};
use super::grid::SPEC_LIMIT;
use super::stability::{GuardSite, StabilityCase, dynamic_only, guard};
use super::{ModelSpec, Plan, SweepSpec};
use crate::io::sig;
use crate::model::modal::rk4_step_limit;
use crate::model::ramp::Ramp;
use crate::rotor::file::MAX_MODEL_BYTES;
use anyhow::{Context, Result};
use rayon::prelude::*;
use std::path::Path;

impl Plan {
    /// Reads and validates a spec file.
    /// A spec file is TOML, or JSON when its name ends in `.json` (what the Python package
    /// writes: any key, any Unicode, every number exactly); `-` reads standard input.
    pub fn from_file(path: &Path) -> Result<Plan> {
        let text = crate::io::read_text_limited(path, SPEC_LIMIT, "sweep spec")?;
        let parsed = if path.extension().is_some_and(|e| e == "json") {
            serde_json::from_str::<SweepSpec>(&text)
                .map_err(|e| anyhow::anyhow!(crate::io::plain_words(&e.to_string())))
        } else {
            crate::io::parse_toml(&text)
        };
        let mut spec: SweepSpec =
            parsed.with_context(|| format!("{} is not a valid sweep spec", path.display()))?;
        if let Some(ModelSpec::File(file)) = &spec.model {
            // Relative to the spec; the spec keeps the model inline from here on.
            let at = path.parent().unwrap_or(Path::new(".")).join(file);
            let text = crate::io::read_text_limited(&at, MAX_MODEL_BYTES, "model file")
                .with_context(|| format!("model = {file:?} in sweep spec {}", path.display()))?;
            let table = text
                .parse::<toml::Table>()
                .map_err(|e| anyhow::anyhow!("model file {}: {}", at.display(), e.message()))?;
            spec.model = Some(ModelSpec::Inline(table));
        }
        Plan::new(spec).with_context(|| format!("in sweep spec {}", path.display()))
    }

    /// Validates a spec: parameters, axes, integration; refuses a step above the RK4
    /// stability limit of the modal analysis. Nothing runs before this passes.
    pub fn new(spec: SweepSpec) -> Result<Plan> {
        let plan = Plan::reopen(spec)?;
        plan.check_stability()?;
        Ok(plan)
    }

    /// The slowest speed of the grid [rad/s]: of its speed axis, or of its ramp (a ramp's
    /// step dt = Δφ/ω is largest where it runs slowest).
    pub fn slowest_speed(&self) -> f64 {
        if let Some(r) = &self.spec.ramp {
            // A coast-down's last whole revolution ends just below `to`, the faster the
            // further.
            return self.ramp_rates().iter().fold(r.from.min(r.to), |w, &rate| {
                w.min(
                    Ramp {
                        rate,
                        ..self.ramp(0).expect("a ramp")
                    }
                    .end_speed(),
                )
            });
        }
        self.axes
            .iter()
            .find(|a| matches!(a.kind, AxisKind::Speed { .. }))
            .map(|a| {
                (0..a.values.len())
                    .map(|i| a.si(i))
                    .fold(f64::INFINITY, f64::min)
            })
            .expect("validated: a speed axis or a ramp")
    }

    /// The worst case of every structure for the RK4 stability guard (docs/model.md §8.1): with N
    /// steps per revolution the step 2π/(ωN) is largest at the slowest speed, and |λ|max
    /// grows with the stiffnesses: the structural parameters through the static equilibrium,
    /// the rub stiffness kr (and its friction coupling f) when the disk touches. So each
    /// distinct structure is checked at the slowest speed of the grid with the largest kr
    /// and f of the grid; if these pass, every instance of the structure passes.
    pub fn stability_cases(&self) -> Result<Vec<StabilityCase>> {
        if self.model.is_some() {
            return self.model_stability_cases();
        }
        let slowest = self.slowest_speed();
        // At every non-structural parameter axis, the index of its largest value (kr and f
        // decide; e and δ do not enter the linearisation).
        let worst_index = |a: &Axis| {
            (0..a.values.len())
                .max_by(|&i, &j| a.values[i].total_cmp(&a.values[j]))
                .unwrap_or(0)
        };
        let structural: Vec<usize> = (0..self.axes.len())
            .filter(|&k| match &self.axes[k].kind {
                AxisKind::Param(key) => !dynamic_only(key, &self.base),
                _ => false,
            })
            .collect();
        let combos: u64 = structural
            .iter()
            .map(|&k| self.axes[k].values.len() as u64)
            .product();
        (0..combos)
            .into_par_iter()
            .map(|c| {
                let mut coords: Vec<usize> = self.axes.iter().map(worst_index).collect();
                let mut rest = c;
                for &k in structural.iter().rev() {
                    let n = self.axes[k].values.len() as u64;
                    coords[k] = (rest % n) as usize;
                    rest /= n;
                }
                let g = coords
                    .iter()
                    .zip(&self.axes)
                    .fold(0u64, |g, (&i, a)| g * a.values.len() as u64 + i as u64);
                let (p, _) = self.instance(g);
                let structure = structural
                    .iter()
                    .map(|&k| {
                        let value = self.axes[k].values[coords[k]];
                        format!("{} = {}", self.axes[k].name, sig(value, 5))
                    })
                    .chain(
                        self.axes
                            .iter()
                            .zip(&coords)
                            .filter(|(a, _)| {
                                matches!(&a.kind, AxisKind::Param(k) if k == "kr" || k == "f")
                                    && dynamic_only(&a.name, &self.base)
                            })
                            .map(|(a, &i)| format!("{} = {}", a.name, sig(a.values[i], 5))),
                    )
                    .collect::<Vec<_>>()
                    .join(", ");
                let eq = (self.equilibrium(g, &p)).with_context(|| self.set_values(&structure))?;
                let limit = rk4_step_limit(&p, &eq).with_context(|| self.set_values(&structure))?;
                // A refusal names the spec's [params] too: they may be what made it stiff.
                Ok(StabilityCase {
                    speed: slowest,
                    structure: self.set_list(&structure).join(", "),
                    limit,
                })
            })
            .collect()
    }

    /// The worst cases of a model file's sweep: its linear part does not depend on the speed
    /// (no element is speed-dependent yet), so the step is largest at the slowest speed,
    /// but a field axis (a mass, a damping, a stiffness) is not monotone in |λ|max, so every
    /// corner of the field axes — each at its smallest and its largest value — is a case.
    fn model_stability_cases(&self) -> Result<Vec<StabilityCase>> {
        let slowest = self.slowest_speed();
        let fields: Vec<usize> = (0..self.axes.len())
            .filter(|&k| matches!(self.axes[k].kind, AxisKind::Field { .. }))
            .collect();
        let ends = |a: &Axis| -> [usize; 2] {
            let by = |i: &usize, j: &usize| a.values[*i].total_cmp(&a.values[*j]);
            let n = 0..a.values.len();
            [n.clone().min_by(by).unwrap_or(0), n.max_by(by).unwrap_or(0)]
        };
        let mut corners: Vec<Vec<usize>> = vec![vec![0; self.axes.len()]];
        for &k in &fields {
            let [lo, hi] = ends(&self.axes[k]);
            corners = corners
                .into_iter()
                .flat_map(|c| {
                    let ends = if lo == hi { vec![lo] } else { vec![lo, hi] };
                    ends.into_iter().map(move |i| {
                        let mut c = c.clone();
                        c[k] = i;
                        c
                    })
                })
                .collect();
        }
        corners
            .into_par_iter()
            .map(|coords| {
                let (rotor, _) = self.rotor_at(self.index_of(&coords))?;
                let structure = fields
                    .iter()
                    .map(|&k| {
                        let a = &self.axes[k];
                        format!("{} = {}", a.name, sig(a.values[coords[k]], 5))
                    })
                    .collect::<Vec<_>>()
                    .join(", ");
                let named = |e: String| anyhow::anyhow!("{e} ({})", self.set_values(&structure));
                let st = crate::rotor::statics::statics(&rotor).map_err(named)?;
                let limit = crate::rotor::guard::step_limit(&rotor, &st).map_err(named)?;
                Ok(StabilityCase {
                    speed: slowest,
                    structure: self.set_list(&structure).join(", "),
                    limit,
                })
            })
            .collect()
    }

    /// What a refusal of the model at one structure names: the spec's [params] and the
    /// structure's axis values ("with f = 1e308, kt = 2.5e7").
    fn set_values(&self, structure: &str) -> String {
        let set = self.set_list(structure);
        if set.is_empty() {
            "with the preset's values".into()
        } else {
            format!("with {}", set.join(", "))
        }
    }

    /// The spec's [params] and then the structure's axis values, each as "key = value".
    fn set_list(&self, structure: &str) -> Vec<String> {
        (self.spec.params.iter())
            .map(|(k, v)| match v {
                toml::Value::Float(x) => format!("{k} = {}", crate::io::format_number(*x)),
                other => format!("{k} = {other}"),
            })
            .chain((!structure.is_empty()).then(|| structure.to_string()))
            .collect()
    }

    /// The smallest steps per revolution with which every instance passes the RK4 stability
    /// guard (it may exceed [`MAX_STEPS_PER_REV`]).
    pub fn min_stable_steps_per_rev(&self) -> Result<u64> {
        Ok(self
            .stability_cases()?
            .iter()
            .map(|c| c.limit.min_steps_per_rev(c.speed))
            .max()
            .unwrap_or(0))
    }

    /// Refuses the sweep if any instance's step 2π/(ωN) is above its RK4 stability limit
    /// ([`guard`] over every structure's worst case).
    fn check_stability(&self) -> Result<()> {
        let site = GuardSite::Sweep {
            ramp: self.spec.ramp.is_some(),
        };
        guard(
            &self.stability_cases()?,
            self.integration.steps_per_rev,
            site,
        )
    }
}
