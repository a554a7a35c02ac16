//! A refined map (`[refine]`, plan/refine.rs) run on a backend: level by level from the
//! coarse grid, each level a stage persisted whole as it finishes (`level-NN.bin` beside the
//! shard's parts; a killed run recomputes only the stage it was in), then every fine point
//! written in grid order, computed or filled from its source.

use super::parts::PartWriter;
use super::progress::progress_bar;
use crate::analysis::attractors::group;
use crate::analysis::classify::positions;
use crate::analysis::derived::response_class;
use crate::instance::InstanceResult;
use crate::plan::refine::Quadtree;
use crate::plan::{Plan, Refine, RefineOn};
use crate::results::shard::{GridAt, ShardReader};
use crate::results::writer::attractor_response;
use crate::sweep::Backend;
use anyhow::{Context, Result};
use std::path::PathBuf;
use std::sync::Arc;

/// What refinement compares at one point of the map: over every instance of the point
/// (every value of the other axes and every start), in grid order.
#[derive(Clone, Debug, PartialEq)]
enum Label {
    /// The class of each instance (`on = "class"`), or the sorted classes of the attractors
    /// of each parameter point (`on = "attractors"`).
    Classes(Vec<Vec<String>>),
    /// λ of each instance (`on = "lyapunov"`; NaN where it failed).
    Lambdas(Vec<f64>),
}

/// Whether two points' labels differ (their cell must be subdivided).
fn differ(a: &Label, b: &Label, tolerance: f64) -> bool {
    match (a, b) {
        (Label::Lambdas(x), Label::Lambdas(y)) => x
            .iter()
            .zip(y)
            .any(|(p, q)| p.is_nan() != q.is_nan() || (p - q).abs() > tolerance),
        _ => a != b,
    }
}

/// The label of one point from the results of its instances (grid order).
fn label(plan: &Plan, refine: &Refine, members: &[u64], results: &[&InstanceResult]) -> Label {
    let class = |r: &InstanceResult| {
        let ok = r.status == crate::vocab::Status::Ok;
        response_class(ok, &positions(&r.poincare), r.p2p().0, r.lyapunov_per_rev()).1
    };
    match refine.on {
        RefineOn::Class => Label::Classes(vec![results.iter().map(|r| class(r).name()).collect()]),
        RefineOn::Lyapunov => Label::Lambdas(
            results
                .iter()
                .map(|r| {
                    if r.status == crate::vocab::Status::Ok {
                        r.lyapunov_per_rev()
                    } else {
                        f64::NAN
                    }
                })
                .collect(),
        ),
        RefineOn::Attractors => {
            // One parameter point per block of starts.
            let block = plan.point_block() as usize;
            let points = members
                .chunks(block)
                .zip(results.chunks(block))
                .map(|(gs, rs)| {
                    let speed = plan.speed(gs[0]);
                    let classes: Vec<_> = rs.iter().map(|r| class(r)).collect();
                    let responses: Vec<_> = rs
                        .iter()
                        .zip(&classes)
                        .map(|(r, &c)| attractor_response(r, c, speed, plan))
                        .collect();
                    // Each attractor by its representative's class and its kind.
                    let grouping = group(&responses);
                    let mut classes: Vec<String> = grouping
                        .members
                        .iter()
                        .zip(&grouping.kinds)
                        .map(|(g, kind)| format!("{} {}", classes[g[0]].name(), kind.name()))
                        .collect();
                    classes.sort();
                    classes
                })
                .collect();
            Label::Classes(points)
        }
    }
}

/// One shard's refined map (a refined map runs in one process).
pub(super) struct Refinement<'a> {
    pub plan: &'a Plan,
    pub writer: &'a PartWriter<'a>,
    /// The position ranges of the final parts still to write.
    pub todo: &'a [(u64, u64)],
    pub batch_size: usize,
    /// The error context that says what is kept and how to continue.
    pub keep: &'a dyn Fn(String) -> String,
}

impl Refinement<'_> {
    /// Runs the levels not yet persisted, then writes the final parts of `todo`. Returns the
    /// instances computed and the instance-steps integrated (now, not by an earlier run).
    pub fn run(&self, backend: &mut dyn Backend, progress: bool) -> Result<(u64, u64)> {
        let plan = self.plan;
        let refine = plan.refine.expect("a refined plan");
        let [ka, kb] = refine.axes;
        let n = [plan.axes[ka].values.len(), plan.axes[kb].values.len()];
        let point_of = |g: u64| {
            let c = plan.coords(g);
            c[ka] * n[1] + c[kb]
        };
        // The instances of each point of the map, in grid order.
        let mut members: Vec<Vec<u64>> = vec![Vec::new(); n[0] * n[1]];
        for g in 0..plan.count {
            members[point_of(g)].push(g);
        }
        let mut tree = Quadtree::new(n, refine.levels);
        let mut labels: Vec<Option<Label>> = vec![None; n[0] * n[1]];
        // Where each computed instance is stored: its stage file and position there.
        let mut stored: Vec<Option<(usize, u64)>> = vec![None; plan.count as usize];
        let mut stages: Vec<(PathBuf, GridAt)> = Vec::new();
        let (mut computed, mut steps) = (0u64, 0u64);
        let mut points = tree.coarse();
        for stage in 0..=refine.levels as usize {
            let list: Arc<Vec<u64>> = Arc::new({
                let mut l: Vec<u64> = points.iter().flat_map(|&p| members[p].clone()).collect();
                l.sort_unstable();
                l
            });
            let grid_at: GridAt = {
                let list = list.clone();
                Arc::new(move |k| list.get(k as usize).copied().unwrap_or(u64::MAX))
            };
            let name = format!("level-{stage:02}.bin");
            let path = self.writer.parts.join(&name);
            let results = if path.exists() {
                let results = read_all(&path, grid_at.clone(), self.writer.hash)?;
                if results.len() != list.len() {
                    anyhow::bail!(
                        "{}: {} instances, level {stage} of this map has {}: remove it to recompute the level",
                        path.display(),
                        results.len(),
                        list.len()
                    );
                }
                results
            } else {
                let results = self.compute(backend, &list, stage, progress)?;
                computed += list.len() as u64;
                steps += super::executed_steps(plan, &results);
                let records: Vec<(u64, &InstanceResult)> =
                    list.iter().copied().zip(&results).collect();
                self.writer
                    .write_stage(&name, &records)
                    .with_context(|| (self.keep)(format!("level {stage} could not be stored")))?;
                results
            };
            for (k, &g) in list.iter().enumerate() {
                stored[g as usize] = Some((stage, k as u64));
            }
            for &p in &points {
                let rs: Vec<&InstanceResult> = members[p]
                    .iter()
                    .map(|g| &results[list.binary_search(g).expect("a member computed")])
                    .collect();
                labels[p] = Some(label(plan, &refine, &members[p], &rs));
            }
            stages.push((path, grid_at));
            if stage < refine.levels as usize {
                let level = refine.levels - stage as u32;
                points = tree.refine(level, |p, q| {
                    let (a, b) = (labels[p].as_ref(), labels[q].as_ref());
                    differ(a.expect("labelled"), b.expect("labelled"), refine.tolerance)
                });
            }
        }
        self.fill(&tree, &stored, &stages, point_of)?;
        Ok((computed, steps))
    }

    /// The instances `list` of stage `stage`, in batches.
    fn compute(
        &self,
        backend: &mut dyn Backend,
        list: &[u64],
        stage: usize,
        progress: bool,
    ) -> Result<Vec<InstanceResult>> {
        let bar = progress_bar(list.len() as u64 * self.plan.integration.steps(), progress);
        let mut done_steps = 0u64;
        let mut results = Vec::with_capacity(list.len());
        for chunk in list.chunks(self.batch_size.max(1)) {
            let out = super::run_batch(self.plan, backend, chunk, &mut |s| {
                done_steps += s;
                bar.set_position(done_steps);
            })
            .with_context(|| {
                (self.keep)(format!(
                    "level {stage} of the refined map stopped in instances {}..{} on {}",
                    chunk[0],
                    chunk[chunk.len() - 1],
                    backend.info().name
                ))
            })?;
            results.extend(out);
        }
        bar.finish_and_clear();
        Ok(results)
    }

    /// Writes every fine instance of `todo` in grid order: a computed one as stored, a
    /// filled one as its source's result with `filled_from` set.
    fn fill(
        &self,
        tree: &Quadtree,
        stored: &[Option<(usize, u64)>],
        stages: &[(PathBuf, GridAt)],
        point_of: impl Fn(u64) -> usize,
    ) -> Result<()> {
        let plan = self.plan;
        let [ka, kb] = plan.refine.expect("a refined plan").axes;
        let nb = plan.axes[kb].values.len();
        let mut readers = stages
            .iter()
            .map(|(path, grid_at)| ShardReader::open(path, grid_at.clone()))
            .collect::<Result<Vec<_>>>()?;
        for &(from, to) in self.todo {
            let mut k0 = from;
            while k0 < to {
                let k1 = (k0 + self.batch_size.max(1) as u64).min(to);
                let mut results = Vec::with_capacity((k1 - k0) as usize);
                for g in k0..k1 {
                    let source = tree.source(point_of(g));
                    let mut c = plan.coords(g);
                    (c[ka], c[kb]) = (source / nb, source % nb);
                    let s = plan.index_of(&c);
                    let (stage, position) = stored[s as usize].expect("a source is computed");
                    let reader = &mut readers[stage];
                    reader.seek_position(position)?;
                    let (found, mut r) = reader.next_record()?.context("a stored instance")?;
                    debug_assert_eq!(found, s);
                    r.filled_from = (s != g).then_some(s);
                    results.push(r);
                }
                let records: Vec<(u64, &InstanceResult)> = (k0..k1).zip(&results).collect();
                self.writer
                    .write(k0..k1, &records)
                    .with_context(|| (self.keep)("a finished batch could not be stored".into()))?;
                k0 = k1;
            }
        }
        Ok(())
    }
}

/// Every record of a stage file of the sweep `hash`, checked against its list.
fn read_all(path: &std::path::Path, grid_at: GridAt, hash: &str) -> Result<Vec<InstanceResult>> {
    let mut reader = ShardReader::open(path, grid_at)?;
    if reader.header.hash != hash {
        anyhow::bail!("{} belongs to another sweep", path.display());
    }
    let mut out = Vec::with_capacity(reader.header.count as usize);
    while let Some((_, r)) = reader.next_record()? {
        out.push(r);
    }
    Ok(out)
}
