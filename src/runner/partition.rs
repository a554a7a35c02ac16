//! Which grid indices a shard owns, and the order its records are stored in: one rule for
//! the runner, its persisted batches, resume and the merge.
//!
//! A plain sweep is strided: shard I of N owns g ≡ I (mod N), in increasing g. A
//! continuation owns whole chains (its values depend on each other): shard I of N owns the
//! chains whose ordinal o ≡ I (mod N), and stores them step-major, position k·C + c for step
//! k of its c-th chain (C chains owned). One step of a run of consecutive chains is then one
//! contiguous range of positions, so a batch is persisted as it finishes, whatever the batch
//! size, and a killed run resumes every chain at its first step not yet stored.

use super::Shard;
use crate::plan::Plan;
use crate::results::shard::GridAt;
use std::sync::Arc;

/// The grid indices of one shard by position.
#[derive(Clone, Debug)]
pub struct Partition {
    shard: Shard,
    count: u64,
    /// A continuation's chains owned by this shard, in ordinal order (each in walk order).
    chains: Option<Arc<Vec<Vec<u64>>>>,
}

impl Partition {
    pub fn of(plan: &Plan, shard: Shard) -> Partition {
        let mut all = Partition::all(plan, shard.count);
        all.swap_remove(shard.index as usize)
    }

    /// The partitions of every shard of `shards` (a continuation's chains listed once).
    pub fn all(plan: &Plan, shards: u64) -> Vec<Partition> {
        let mut owned: Vec<Option<Vec<Vec<u64>>>> = (0..shards)
            .map(|_| plan.continuation.map(|_| Vec::new()))
            .collect();
        if plan.continuation.is_some() {
            for (o, chain) in plan.chains().into_iter().enumerate() {
                if let Some(chains) = &mut owned[o % shards as usize] {
                    chains.push(chain);
                }
            }
        }
        owned
            .into_iter()
            .enumerate()
            .map(|(index, chains)| Partition {
                shard: Shard {
                    index: index as u64,
                    count: shards,
                },
                count: plan.count,
                chains: chains.map(Arc::new),
            })
            .collect()
    }

    /// How many grid indices this shard owns.
    pub fn owned(&self) -> u64 {
        match &self.chains {
            None => self.shard.len(self.count),
            Some(chains) => chains.iter().map(|c| c.len() as u64).sum(),
        }
    }

    /// The grid index at position `p`.
    pub fn grid(&self, p: u64) -> u64 {
        match &self.chains {
            None => self.shard.grid(p),
            Some(chains) => {
                let n = chains.len() as u64;
                chains[(p % n) as usize][(p / n) as usize]
            }
        }
    }

    /// [`Partition::grid`] as the shard reader checks its records with.
    pub fn grid_at(&self) -> GridAt {
        let me = self.clone();
        Arc::new(move |p| me.grid(p))
    }

    /// A continuation's chains owned by this shard (each in walk order).
    pub fn chains(&self) -> Option<&[Vec<u64>]> {
        self.chains.as_deref().map(Vec::as_slice)
    }

    /// The position of step `step` of owned chain `c` (continuations).
    pub fn chain_position(&self, c: usize, step: usize) -> u64 {
        let n = self.chains().map_or(1, <[_]>::len) as u64;
        step as u64 * n + c as u64
    }
}

/// Where grid index `g` of `plan` is stored when it runs in `shards` shards: the shard and
/// the position there (the inverse of [`Partition::grid`]).
pub fn locate(plan: &Plan, shards: u64, g: u64) -> (u64, u64) {
    match plan.chain_of(g) {
        None => (g % shards, g / shards),
        Some((ordinal, step)) => {
            let owner = Shard {
                index: ordinal % shards,
                count: shards,
            };
            let owned = owner.len(plan.chain_count());
            (owner.index, step * owned + ordinal / shards)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plan(toml: &str) -> Plan {
        Plan::new(toml::from_str(toml).unwrap()).unwrap()
    }

    /// Every grid index is owned once, and `locate` finds it where `grid` put it.
    fn tiles(plan: &Plan, shards: u64) {
        let mut seen = vec![false; plan.count as usize];
        for index in 0..shards {
            let part = Partition::of(
                plan,
                Shard {
                    index,
                    count: shards,
                },
            );
            for p in 0..part.owned() {
                let g = part.grid(p);
                assert!(!seen[g as usize], "{g} owned twice");
                seen[g as usize] = true;
                assert_eq!(locate(plan, shards, g), (index, p), "g = {g}");
            }
        }
        assert!(seen.iter().all(|&s| s), "every instance owned");
    }

    #[test]
    fn a_plain_sweep_is_strided() {
        let p = plan("[axes]\nspeed = [900.0, 1000.0, 1100.0]\nkr = [1e7, 2e7]\n");
        let part = Partition::of(&p, Shard { index: 1, count: 4 });
        assert_eq!(part.owned(), 2);
        assert_eq!((part.grid(0), part.grid(1)), (1, 5));
        for n in 1..=6 {
            tiles(&p, n);
        }
    }

    #[test]
    fn a_continuation_shard_owns_whole_chains_step_major() {
        let p = plan(
            "[axes]\nspeed = [900.0, 1000.0, 1100.0]\nkr = [1e7, 2e7, 3e7]\n\
             [continuation]\naxis = \"speed\"\ndirection = \"both\"\n",
        );
        assert_eq!(p.chain_count(), 6); // 3 kr × 2 branches
        let chains = p.chains();
        let part = Partition::of(&p, Shard { index: 1, count: 2 });
        let owned = part.chains().unwrap();
        assert_eq!(
            owned,
            &[chains[1].clone(), chains[3].clone(), chains[5].clone()]
        );
        // Step-major: the first step of every owned chain, then the second…
        assert_eq!(part.grid(0), chains[1][0]);
        assert_eq!(part.grid(2), chains[5][0]);
        assert_eq!(part.grid(3), chains[1][1]);
        assert_eq!(part.chain_position(2, 1), 5);
        // A down branch's first step is the axis's last value.
        for (o, chain) in chains.iter().enumerate() {
            for (step, &g) in chain.iter().enumerate() {
                assert_eq!(p.chain_of(g), Some((o as u64, step as u64)));
            }
        }
        for n in 1..=6 {
            tiles(&p, n);
        }
    }
}
