//! Datasets of solved posture problems for learned integer strategies (chapter 7;
//! [`planners::strategies`]): a climb scenario's terrain and goal varied at random (its
//! steps' height up the wall, size and depth, its obstacles' place, the climb's height),
//! each problem solved exactly by the branch-and-bound, its θ and strategy a line of the
//! dataset. In parallel, with progress; a dataset that exists is resumed (its header must
//! match), so an interrupted generation loses only the problems in flight.

use crate::tasks::climb::posture_problem;
use crate::{Loaded, SimError};
use planners::posture::{PostureProblem, PostureSettings};
use planners::strategies::{Dataset, Header, Sample, FORMAT};
use std::io::Write;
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

    /// Solves problem θ exactly.
    pub fn solve(&self, index: usize, theta: Vec<f64>) -> Sample {
        let solved = self.problem(&theta).map_err(|e| e.to_string()).and_then(|(p, s)| p.solve(&s).map_err(|e| e.to_string()));
        match solved {
            Ok(plan) => Sample { index, theta, strategy: Some(plan.strategy()), objective: Some(plan.solution.objective), nodes: plan.solution.nodes, proven: plan.solution.proven },
            Err(_) => Sample { index, theta, strategy: None, objective: None, nodes: 0, proven: false },
        }
    }
}

/// Writes (or completes) the dataset of `samples` problems of `family` at `out`, on
/// `jobs` threads; `progress` prints a line a few times a second's worth of problems.
pub fn generate(family: &Family, samples: usize, seed: u64, jobs: usize, out: &Path, progress: bool) -> Result<Dataset, String> {
    let header = family.header(seed).map_err(|e| e.to_string())?;
    let mut done = std::collections::BTreeSet::new();
    if out.exists() {
        let d = Dataset::read(out).map_err(|e| e.to_string())?;
        if d.header != header {
            return Err(format!("{}: a dataset of other problems is there ({:?}); give another --out", out.display(), d.header));
        }
        done.extend(d.samples.iter().map(|s| s.index));
    } else {
        std::fs::write(out, serde_json::to_string(&header).expect("serializable") + "\n").map_err(|e| format!("{}: {e}", out.display()))?;
    }
    let todo: Vec<usize> = (0..samples).filter(|i| !done.contains(i)).collect();
    let file = std::sync::Mutex::new(std::fs::OpenOptions::new().append(true).open(out).map_err(|e| format!("{}: {e}", out.display()))?);
    let next = std::sync::atomic::AtomicUsize::new(0);
    let finished = std::sync::atomic::AtomicUsize::new(0);
    let started = std::time::Instant::now();
    let failure = std::sync::Mutex::new(None::<String>);
    std::thread::scope(|scope| {
        for _ in 0..jobs.max(1) {
            scope.spawn(|| loop {
                let k = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                let Some(&index) = todo.get(k) else { break };
                let sample = family.solve(index, family.theta(seed, index));
                let line = serde_json::to_string(&sample).expect("serializable") + "\n";
                let mut f = file.lock().expect("a writer panicked");
                if let Err(e) = f.write_all(line.as_bytes()).and_then(|_| f.flush()) {
                    *failure.lock().expect("poisoned") = Some(format!("{}: {e}", out.display()));
                    break;
                }
                let n = finished.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
                if progress && (n % 10 == 0 || n == todo.len()) {
                    let t = started.elapsed().as_secs_f64();
                    eprintln!("{n}/{} problems solved, {t:.1} s elapsed, ETA {:.0} s", todo.len(), t / n as f64 * (todo.len() - n) as f64);
                }
            });
        }
    });
    if let Some(e) = failure.into_inner().expect("poisoned") {
        return Err(e);
    }
    // In index order, whatever the jobs: the same bytes for the same samples and seed.
    let mut d = Dataset::read(out).map_err(|e| e.to_string())?;
    d.samples.sort_by_key(|s| s.index);
    let mut text = serde_json::to_string(&d.header).expect("serializable") + "\n";
    for s in &d.samples {
        text += &(serde_json::to_string(s).expect("serializable") + "\n");
    }
    let tmp = out.with_extension("jsonl.tmp");
    std::fs::write(&tmp, text).and_then(|_| std::fs::rename(&tmp, out)).map_err(|e| format!("{}: {e}", out.display()))?;
    Ok(d)
}
