//! Datasets of solved posture problems for learned integer strategies (chapter 7;
//! [`planners::strategies`]): a climb scenario's terrain and goal varied at random (its
//! steps' height up the wall, size and depth, its obstacles' place, the climb's height),
//! each problem solved exactly by the branch-and-bound, its θ and strategy a line of the
//! dataset. In parallel, with progress; a dataset that exists is resumed (its header must
//! match), so an interrupted generation loses only the problems in flight.

use crate::tasks::climb::posture_problem;
use crate::{Loaded, SimError};
use planners::posture::{PostureProblem, PostureSettings};
use planners::strategies::{active_rows, Dataset, Header, Sample, FORMAT};
use std::path::Path;
use worlds::{SplitMix64, Task};

/// θ of a world and a climb's height: the names and values of its steps' `v`, `height`,
/// `depth`, its obstacles' `x` and `z`, and `goal_height`.
pub fn theta_of(world: &worlds::World, height: f64) -> (Vec<String>, Vec<f64>) {
    let (mut names, mut values) = (Vec::new(), Vec::new());
    for (k, s) in world.steps.iter().enumerate() {
        names.extend([format!("step{k}_v"), format!("step{k}_height"), format!("step{k}_depth")]);
        values.extend([s.v, s.height, s.depth]);
    }
    for (k, o) in world.obstacles.iter().enumerate() {
        names.extend([format!("obstacle{k}_x"), format!("obstacle{k}_z")]);
        values.extend([o.pose.position[0], o.pose.position[2]]);
    }
    names.push("goal_height".into());
    values.push(height);
    (names, values)
}

/// The parameters θ of a scenario's family and how to sample them.
pub struct Family {
    pub base: Loaded,
    pub names: Vec<String>,
    /// Per parameter: its range.
    ranges: Vec<[f64; 2]>,
}

impl Family {
    /// The family of `base` (a climb): each step's `v` (±0.1 m), `height` (0.1-0.3 m) and
    /// `depth` (0.02-0.06 m), each obstacle's place along and up its wall (±0.1 m), and the
    /// climb's `height` (0.45-0.7 m).
    pub fn of(base: Loaded) -> Result<Family, SimError> {
        let Task::Climb(_) = &base.scenario.task else {
            return Err(SimError::field(&base.scenario, "task.kind", "a posture dataset needs a climb scenario"));
        };
        let (names, values) = theta_of(&base.world, 0.0);
        let ranges = names
            .iter()
            .zip(&values)
            .map(|(n, &v)| match n.as_str() {
                "goal_height" => [0.45, 0.7],
                n if n.ends_with("_height") => [0.1, 0.3],
                n if n.ends_with("_depth") => [0.02, 0.06],
                _ => [v - 0.1, v + 0.1], // a step's v, an obstacle's x and z
            })
            .collect();
        Ok(Family { base, names, ranges })
    }

    /// θ of problem `index` of seed `seed` (the same pair gives the same θ).
    pub fn theta(&self, seed: u64, index: usize) -> Vec<f64> {
        let mut rng = SplitMix64(seed ^ (index as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ 0x5057_5552_4553_0000);
        self.ranges.iter().map(|[a, b]| a + (b - a) * rng.unit()).collect()
    }

    /// The scenario of θ.
    pub fn at(&self, theta: &[f64]) -> Loaded {
        let mut l = self.base.clone();
        let mut t = theta.iter();
        for s in &mut l.world.steps {
            s.v = *t.next().expect("θ fits the family");
            s.height = *t.next().expect("θ fits the family");
            s.depth = *t.next().expect("θ fits the family");
        }
        for o in &mut l.world.obstacles {
            o.pose.position[0] = *t.next().expect("θ fits the family");
            o.pose.position[2] = *t.next().expect("θ fits the family");
        }
        if let Task::Climb(task) = &mut l.scenario.task {
            task.height = *t.next().expect("θ fits the family");
        }
        l
    }

    /// The posture problem of θ and its settings.
    pub fn problem(&self, theta: &[f64]) -> Result<(PostureProblem, PostureSettings), SimError> {
        let l = self.at(theta);
        let Task::Climb(task) = &l.scenario.task else { unreachable!("checked in `of`") };
        let grippers = crate::grasp::fit_grippers(&l.robot, &l.world)?;
        let stance = crate::stance::plan_stance(&l.robot, &l.world, &l.scenario, &grippers)?;
        let (p, s, _, _) = posture_problem(&l.robot, &l.world, &l.scenario, task, &stance, &grippers)?;
        Ok((p, s))
    }

    pub fn header(&self, seed: u64) -> Result<Header, SimError> {
        let (p, s) = self.problem(&self.theta(seed, 0))?;
        Ok(Header {
            format: FORMAT.into(),
            robot: self.base.robot.name.clone(),
            scenario: self.base.scenario.name.clone(),
            rounds: s.rounds,
            feet: p.start.contacts.len(),
            theta: self.names.clone(),
            seed,
        })
    }

    /// Solves problem θ exactly, with its plan's active lazy rows (`None` if its
    /// strategy's own program could not give them: the plan is kept, its rows left to a
    /// later `posture-data` run).
    pub fn solve(&self, index: usize, theta: Vec<f64>) -> Sample {
        let solved = self.problem(&theta).map_err(|e| e.to_string()).and_then(|(p, s)| Ok((p.solve(&s).map_err(|e| e.to_string())?, p, s)));
        match solved {
            Ok((plan, p, s)) => {
                let strategy = plan.strategy();
                let active = active_rows(&p, &s, &strategy).ok().flatten();
                Sample { index, theta, strategy: Some(strategy), objective: Some(plan.solution.objective), nodes: plan.solution.nodes, proven: plan.solution.proven, active }
            }
            Err(_) => Sample { index, theta, strategy: None, objective: None, nodes: 0, proven: false, active: None },
        }
    }

    /// The active lazy rows of `sample`'s strategy, found again on its θ (for a dataset
    /// written before they were kept), or why not.
    fn active_of(&self, sample: &Sample) -> Result<Vec<String>, String> {
        let strategy = sample.strategy.as_ref().expect("a solved problem");
        let (p, s) = self.problem(&sample.theta).map_err(|e| e.to_string())?;
        active_rows(&p, &s, strategy).map_err(|e| e.to_string())?.ok_or_else(|| "its strategy has no plan on its own program".to_string())
    }
}

/// Writes (or completes) the dataset of `samples` problems of `family` at `out`, on
/// `jobs` threads, with progress (`crate::dataset_job`).
pub fn generate(family: &Family, samples: usize, seed: u64, jobs: usize, out: &Path, progress: bool) -> Result<Dataset, String> {
    let header = family.header(seed).map_err(|e| e.to_string())?;
    let read = |p: &Path| Dataset::read(p).map(|d| (d.header, d.samples)).map_err(|e| e.to_string());
    let mut samples = crate::dataset_job::generate(out, &header, samples, jobs, progress, "problems", read, |index| family.solve(index, family.theta(seed, index)))?;
    // A dataset of before the active rows were kept: each sample's found again (one
    // convex program each), the file rewritten.
    let old: Vec<usize> = (0..samples.len()).filter(|&k| samples[k].strategy.is_some() && samples[k].active.is_none()).collect();
    if !old.is_empty() {
        if progress {
            eprintln!("{}: finding the active rows of {} problems solved before they were kept", out.display(), old.len());
        }
        let found = crate::dataset_job::parallel_map(&old, jobs, |&k| family.active_of(&samples[k]));
        for (k, r) in old.into_iter().zip(found) {
            match r {
                Ok(active) => samples[k].active = Some(active),
                // (Kept as it was: its plan stays, its solvers start unseeded.)
                Err(e) => eprintln!("{}: problem {}: its active rows not found: {e}", out.display(), samples[k].index),
            }
        }
        crate::dataset_job::rewrite(out, &header, &samples)?;
    }
    Ok(Dataset { path: out.to_path_buf(), header, samples })
}
