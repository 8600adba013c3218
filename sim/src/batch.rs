//! Batch runs and parameter sweeps (`chimney batch`): every point of a sweep, in
//! parallel, resumable, shardable across machines; results as JSON lines and CSV.

use crate::run::{run, RunOptions};
use crate::{Loaded, Setup};
use crate::error::Infeasibility;
use crate::SimError;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{mpsc, Arc};
use worlds::{Sweep, SweepMode, SweepPoint};

/// What a point came to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, PartialOrd, Ord)]
#[serde(rename_all = "kebab-case")]
pub enum PointOutcome {
    Feasible,
    InfeasibleForce,
    InfeasibleKinematics,
    Success,
    Failure,
    /// The point could not be set up (e.g. a parameter the world does not have).
    Error,
}

impl From<Infeasibility> for PointOutcome {
    fn from(r: Infeasibility) -> Self {
        match r {
            Infeasibility::Kinematics => PointOutcome::InfeasibleKinematics,
            Infeasibility::Force => PointOutcome::InfeasibleForce,
        }
    }
}

impl PointOutcome {
    pub fn good(self) -> bool {
        matches!(self, PointOutcome::Feasible | PointOutcome::Success)
    }
}

/// One row of the results.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PointResult {
    pub index: usize,
    pub mode: SweepMode,
    /// Parameter values, by name.
    pub params: BTreeMap<String, f64>,
    pub outcome: PointOutcome,
    pub reason: String,
    /// Key metrics (plan: s_tau, s_mu, total_push; simulate: creep, min height, peak torque ratio).
    pub metrics: BTreeMap<String, f64>,
    /// Wall-clock time of the point, s: kept out of the results (they are deterministic),
    /// written to `timings*.jsonl` beside them.
    #[serde(skip)]
    pub wall_time: f64,
}

/// Applies a point's parameter values to a copy of the base scenario.
pub fn apply(base: &Loaded, point: &SweepPoint) -> Result<Loaded, String> {
    let mut s = base.clone();
    let mut rebuild_chimney = false;
    for (name, v) in &point.values {
        let v = *v;
        match name.as_str() {
            "alpha_deg" | "wall_distance" => {
                let c = s.world.chimney.as_mut().ok_or_else(|| format!("`{name}` needs a world with a [chimney] (walls `left` and `right`)"))?;
                if name == "alpha_deg" {
                    c.alpha_deg = v;
                } else {
                    c.distance = v;
                }
                rebuild_chimney = true;
            }
            "mu" => s.world.walls.iter_mut().for_each(|w| w.mu = v),
            "mu_left" | "mu_right" => {
                let wall = &name[3..];
                let w = s.world.walls.iter_mut().find(|w| w.name == wall).ok_or_else(|| format!("`{name}`: no wall `{wall}`"))?;
                w.mu = v;
            }
            "payload" => {
                let body = s.robot.body_link.clone();
                let link = s.robot.urdf.links.iter_mut().find(|l| l.name == body).expect("validated");
                link.inertial.mass.value += v;
                s.robot.total_mass += v;
            }
            "p_gain" | "torque_limit" => {
                // Actuators given by their law have no registers: only Dynamixels change.
                for j in s.robot.joints.iter_mut().filter(|j| j.model_number.is_some()) {
                    if name == "p_gain" {
                        j.p_gain = v.round().clamp(1.0, 16383.0) as u16;
                    } else {
                        j.torque_limit = v;
                    }
                    let backlash = j.law.backlash;
                    j.law = robots::ServoLaw::from_registers(j.ids.len(), j.stall_torque, j.no_load_speed, j.p_gain, j.goal_pwm, j.torque_limit);
                    j.law.backlash = backlash;
                }
            }
            "packet_corruption" => s.scenario.faults.packet_corruption = v,
            "lost_status" => s.scenario.faults.lost_status = v,
            "imu_noise" => s.scenario.faults.imu_noise = v,
            "imu_drift" => s.scenario.faults.imu_drift = v,
            "encoder_noise" => s.scenario.faults.encoder_noise = v,
            "bus_jitter" => s.scenario.faults.bus_jitter = v,
            "seed" => s.scenario.seed = v.round() as u64,
            other => return Err(format!("unknown parameter `{other}`")),
        }
    }
    if rebuild_chimney {
        let (mu_l, mu_r) = (s.world.walls.iter().find(|w| w.name == "left").map(|w| w.mu), s.world.walls.iter().find(|w| w.name == "right").map(|w| w.mu));
        s.world.walls.retain(|w| w.name != "left" && w.name != "right");
        s.world.expand_and_validate(&s.scenario.world_path()).map_err(|e| e.to_string())?;
        for w in &mut s.world.walls {
            match w.name.as_str() {
                "left" => w.mu = mu_l.unwrap_or(w.mu),
                "right" => w.mu = mu_r.unwrap_or(w.mu),
                _ => {}
            }
        }
    }
    Ok(s)
}

/// Judges one point.
pub fn evaluate(base: &Loaded, sweep: &Sweep, point: &SweepPoint) -> PointResult {
    let started = std::time::Instant::now();
    let params: BTreeMap<String, f64> = point.values.iter().cloned().collect();
    let mut metrics = BTreeMap::new();
    let (outcome, reason) = match apply(base, point) {
        Err(e) => (PointOutcome::Error, e),
        Ok(setup) => match sweep.mode {
            SweepMode::Plan => plan_point(&setup, sweep, &mut metrics),
            SweepMode::Simulate => match Setup::plan(setup).and_then(|s| run(&s, &RunOptions { trace_rate: 0.0, ..Default::default() })) {
                // No plan of it exists: the planners' verdict, as in plan mode.
                Err(SimError::Infeasible { reason, message, .. }) => (reason.into(), message),
                Err(e) => (PointOutcome::Error, e.to_string()),
                Ok(r) => {
                    metrics.insert("min_body_height".into(), r.min_body_height);
                    if let Some(c) = r.creep_speed {
                        metrics.insert("creep_speed".into(), c);
                    }
                    metrics.insert("peak_torque_ratio".into(), r.joints.iter().map(|j| j.peak_torque_ratio).fold(0.0, f64::max));
                    metrics.insert("max_slip".into(), r.feet.iter().map(|f| f.max_slip).fold(0.0, f64::max));
                    metrics.insert("total_normal_force".into(), r.total_normal_force);
                    (if r.outcome.success { PointOutcome::Success } else { PointOutcome::Failure }, r.outcome.reason)
                }
            },
        },
    };
    PointResult { index: point.index, mode: sweep.mode, params, outcome, reason, metrics, wall_time: started.elapsed().as_secs_f64() }
}

/// [`evaluate`], with a panic in it (a bug) turned into an `Error` point that names it,
/// so that no point of a sweep silently disappears.
pub fn evaluate_guarded(base: &Loaded, sweep: &Sweep, point: &SweepPoint) -> PointResult {
    guard(sweep, point, || evaluate(base, sweep, point))
}

/// Runs `f` for `point`; a panic becomes the point's `Error` result, with its message.
pub fn guard(sweep: &Sweep, point: &SweepPoint, f: impl FnOnce() -> PointResult) -> PointResult {
    let started = std::time::Instant::now();
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)).unwrap_or_else(|panic| {
        let what = panic.downcast_ref::<String>().cloned().or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string())).unwrap_or_else(|| "unknown panic".into());
        PointResult {
            index: point.index,
            mode: sweep.mode,
            params: point.values.iter().cloned().collect(),
            outcome: PointOutcome::Error,
            reason: format!("the worker panicked (a bug in chimney, please report it): {what}"),
            metrics: BTreeMap::new(),
            wall_time: started.elapsed().as_secs_f64(),
        }
    })
}

fn plan_point(setup: &Loaded, sweep: &Sweep, metrics: &mut BTreeMap<String, f64>) -> (PointOutcome, String) {
    use planners::force::{plan_forces, ForceSettings};
    let grippers = match crate::grasp::fit_grippers(&setup.robot, &setup.world) {
        Ok(g) => g,
        Err(e) => return (PointOutcome::Error, e.to_string()),
    };
    let stance = match crate::stance::plan_stance(&setup.robot, &setup.world, &setup.scenario, &grippers) {
        Ok(s) => s,
        Err(SimError::Infeasible { reason: Infeasibility::Force, message, .. }) => return (PointOutcome::InfeasibleForce, message),
        Err(e) => return (PointOutcome::InfeasibleKinematics, e.to_string()),
    };
    if let worlds::Task::Climb(_) = &setup.scenario.task {
        return climb_plan_point(setup, &stance, &grippers, metrics);
    }
    let posture = stance.posture(&setup.world);
    let settings = ForceSettings { s_mu: sweep.s_mu, weight: sweep.weight, gravity: setup.scenario.physics.gravity, ..Default::default() };
    match plan_forces(&setup.robot, &posture, &settings) {
        Ok(p) => {
            metrics.insert("s_tau".into(), p.s_tau);
            metrics.insert("s_mu".into(), p.s_mu);
            metrics.insert("total_push".into(), p.forces.iter().zip(&posture.contacts).map(|(f, c)| f.dot(&c.normal)).sum());
            // The commanded feet must be reachable too.
            for (c, cmd) in posture.contacts.iter().zip(&p.commanded) {
                let leg = &setup.robot.legs[c.leg];
                let toward = posture.body.rotation.inverse() * -c.normal;
                if let Err(e) = leg.kinematics.inverse_contact(cmd, &toward) {
                    return (PointOutcome::InfeasibleKinematics, format!("planned push: {e}"));
                }
            }
            (PointOutcome::Feasible, format!("S_tau {:.2}, S_mu {:.2}", p.s_tau, p.s_mu))
        }
        Err(e) if e.is_kinematic() => (PointOutcome::InfeasibleKinematics, e.to_string()),
        Err(e) => (PointOutcome::InfeasibleForce, e.to_string()),
    }
}

/// A climb's point in plan mode: its whole plan, posture plan (footholds chosen for this
/// point's world), force plans of every critical instant and the gait's schedule, as
/// `chimney run` makes it (the scenario's own `[stance.force_plan]`; the sweep's `s_mu`
/// is for stances).
fn climb_plan_point(setup: &Loaded, stance: &crate::stance::StancePlan, grippers: &[planners::grasp::ShearGp], metrics: &mut BTreeMap<String, f64>) -> (PointOutcome, String) {
    match crate::tasks::TaskPlan::new(&setup.robot, &setup.world, &setup.scenario, stance, grippers) {
        Ok(crate::tasks::TaskPlan::Climb(plan)) => {
            let (s_tau, s_mu) = plan.schedule.lowest_safety_factors();
            metrics.insert("planned_climb".into(), plan.plan.climb());
            metrics.insert("s_tau".into(), s_tau);
            metrics.insert("s_mu".into(), s_mu);
            metrics.insert("posture_nodes".into(), plan.plan.solution.nodes as f64);
            (PointOutcome::Feasible, format!("plans {:.3} m; lowest S_tau {s_tau:.2}, S_mu {s_mu:.2}", plan.plan.climb()))
        }
        Ok(crate::tasks::TaskPlan::Hold) => (PointOutcome::Error, "a climb scenario planned as a hold".into()),
        Err(SimError::Infeasible { reason, message, .. }) => (reason.into(), message),
        Err(e) => (PointOutcome::Error, e.to_string()),
    }
}

/// Which share of the points this process runs: points with `index % count == shard`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl Shard {
    pub const ALL: Shard = Shard { index: 0, count: 1 };

    /// `K/N` (0-based K).
    pub fn parse(s: &str) -> Result<Shard, String> {
        let (k, n) = s.split_once('/').ok_or_else(|| format!("`{s}`: expected K/N, e.g. 0/4"))?;
        let (k, n): (usize, usize) = (k.trim().parse().map_err(|_| format!("`{k}` is not a shard number"))?, n.trim().parse().map_err(|_| format!("`{n}` is not a shard count"))?);
        if n == 0 || k >= n {
            return Err(format!("shard {k}/{n}: need 0 <= K < N"));
        }
        Ok(Shard { index: k, count: n })
    }

    /// From a Slurm job array (SLURM_ARRAY_TASK_ID, SLURM_ARRAY_TASK_COUNT; the array
    /// numbered from 0) or a Kubernetes indexed Job (JOB_COMPLETION_INDEX, with the
    /// count in CHIMNEY_SHARDS), if present.
    pub fn from_env() -> Result<Option<Shard>, String> {
        let get = |k: &str| std::env::var(k).ok().filter(|v| !v.is_empty());
        let (k, n) = if let Some(k) = get("SLURM_ARRAY_TASK_ID") {
            (k, get("SLURM_ARRAY_TASK_COUNT").or_else(|| get("CHIMNEY_SHARDS")))
        } else if let Some(k) = get("JOB_COMPLETION_INDEX") {
            (k, get("CHIMNEY_SHARDS"))
        } else {
            return Ok(None);
        };
        let n = n.ok_or("a shard index is set in the environment but not the count: set CHIMNEY_SHARDS")?;
        Shard::parse(&format!("{k}/{n}")).map(Some)
    }

    pub fn file_suffix(&self) -> String {
        if self.count == 1 { String::new() } else { format!(".shard-{}-of-{}", self.index, self.count) }
    }
}

/// How to run a sweep.
#[derive(Debug, Clone)]
pub struct BatchOptions {
    pub jobs: usize,
    pub shard: Shard,
    pub out_dir: PathBuf,
    /// Stop after this many new points (to split a sweep over sessions; resumable).
    pub max_points: Option<usize>,
    pub progress: bool,
}

/// What a batch did.
#[derive(Debug, Clone)]
pub struct BatchSummary {
    pub points: usize,
    pub skipped: usize,
    pub ran: usize,
    pub results: Vec<PointResult>,
    pub jsonl: PathBuf,
    pub csv: PathBuf,
}

/// Reads results from JSON lines (a line that does not parse, e.g. cut short by an
/// interruption, is dropped).
pub fn read_results(path: &Path) -> Vec<PointResult> {
    std::fs::read_to_string(path).map(|t| t.lines().filter_map(|l| serde_json::from_str(l).ok()).collect()).unwrap_or_default()
}

/// Runs (the shard of) a sweep, skipping points already in the shard's JSON lines.
pub fn run_batch(sweep: &Sweep, options: &BatchOptions) -> Result<BatchSummary, SimError> {
    let base = Loaded::load(sweep.scenario_path())?;
    let io = |e: std::io::Error, p: &Path| SimError::Stance { path: p.to_path_buf(), field: "output".into(), message: e.to_string() };
    std::fs::create_dir_all(&options.out_dir).map_err(|e| io(e, &options.out_dir))?;
    let suffix = options.shard.file_suffix();
    let jsonl = options.out_dir.join(format!("results{suffix}.jsonl"));
    let csv = options.out_dir.join(format!("results{suffix}.csv"));
    let timings = options.out_dir.join(format!("timings{suffix}.jsonl"));
    let mut done: BTreeMap<usize, PointResult> = read_results(&jsonl).into_iter().map(|r| (r.index, r)).collect();
    let all = sweep.points();
    let mine: Vec<SweepPoint> = all.into_iter().filter(|p| p.index % options.shard.count == options.shard.index).collect();
    let total = mine.len();
    let mut todo: Vec<SweepPoint> = mine.into_iter().filter(|p| !done.contains_key(&p.index)).collect();
    let skipped = total - todo.len();
    if let Some(m) = options.max_points {
        todo.truncate(m);
    }
    let n = todo.len();
    let mut file = std::fs::OpenOptions::new().create(true).append(true).open(&jsonl).map_err(|e| io(e, &jsonl))?;
    let mut timing_file = std::fs::OpenOptions::new().create(true).append(true).open(&timings).map_err(|e| io(e, &timings))?;
    // An interrupted run may have left its last line cut short: start on a new line, so
    // that the first new result is not glued to it (and lost when the file is read).
    if std::fs::read(&jsonl).map_err(|e| io(e, &jsonl))?.last().is_some_and(|&b| b != b'\n') {
        writeln!(file).map_err(|e| io(e, &jsonl))?;
    }
    let todo = Arc::new(todo);
    let next = Arc::new(AtomicUsize::new(0));
    let (tx, rx) = mpsc::channel::<PointResult>();
    let jobs = options.jobs.max(1).min(n.max(1));
    let base = Arc::new(base);
    let sweep_arc = Arc::new(sweep.clone());
    let mut handles = Vec::new();
    for _ in 0..jobs {
        let (todo, next, tx, base, sweep) = (todo.clone(), next.clone(), tx.clone(), base.clone(), sweep_arc.clone());
        handles.push(std::thread::spawn(move || loop {
            let i = next.fetch_add(1, Ordering::Relaxed);
            let Some(p) = todo.get(i) else { break };
            if tx.send(evaluate_guarded(&base, &sweep, p)).is_err() {
                break;
            }
        }));
    }
    drop(tx);
    let started = std::time::Instant::now();
    let terminal = options.progress && std::io::IsTerminal::is_terminal(&std::io::stderr());
    let mut finished = 0;
    let mut last_line = 0;
    for r in rx {
        // One line per point, flushed: an interruption loses at most the points in flight.
        writeln!(file, "{}", serde_json::to_string(&r).expect("serialisable")).map_err(|e| io(e, &jsonl))?;
        file.flush().map_err(|e| io(e, &jsonl))?;
        let _ = writeln!(timing_file, "{{\"index\":{},\"wall_time\":{}}}", r.index, r.wall_time);
        done.insert(r.index, r);
        finished += 1;
        if options.progress {
            let el = started.elapsed().as_secs_f64();
            let eta = el / finished as f64 * (n - finished) as f64;
            if terminal {
                let w = 30;
                let filled = w * finished / n.max(1);
                eprint!("\r[{}{}] {finished}/{n} points, {el:.0} s, ETA {eta:.0} s ", "#".repeat(filled), " ".repeat(w - filled));
            } else if finished * 10 / n.max(1) > last_line || finished == n {
                last_line = finished * 10 / n.max(1);
                eprintln!("{finished}/{n} points done, {el:.1} s elapsed, ETA {eta:.1} s");
            }
        }
    }
    if terminal {
        eprintln!();
    }
    for h in handles {
        let _ = h.join();
    }
    let results: Vec<PointResult> = done.into_values().collect();
    write_csv(&csv, &results).map_err(|e| io(e, &csv))?;
    Ok(BatchSummary { points: total, skipped, ran: n, results, jsonl, csv })
}

/// Writes results as CSV: index, mode, each parameter, outcome, reason, each metric, wall time.
pub fn write_csv(path: &Path, results: &[PointResult]) -> std::io::Result<()> {
    let params: Vec<String> = results.iter().flat_map(|r| r.params.keys().cloned()).collect::<std::collections::BTreeSet<_>>().into_iter().collect();
    let metrics: Vec<String> = results.iter().flat_map(|r| r.metrics.keys().cloned()).collect::<std::collections::BTreeSet<_>>().into_iter().collect();
    let mut out = String::new();
    out.push_str("index,mode,");
    for p in &params {
        out.push_str(&format!("{p},"));
    }
    out.push_str("outcome,reason,");
    for m in &metrics {
        out.push_str(&format!("{m},"));
    }
    out.pop(); // the last comma
    out.push('\n');
    for r in results {
        out.push_str(&format!("{},{},", r.index, serde_json::to_string(&r.mode).unwrap().trim_matches('"')));
        for p in &params {
            out.push_str(&r.params.get(p).map_or(String::new(), |v| format!("{v}")));
            out.push(',');
        }
        out.push_str(&format!("{},\"{}\",", serde_json::to_string(&r.outcome).unwrap().trim_matches('"'), r.reason.replace('"', "'")));
        for m in &metrics {
            out.push_str(&r.metrics.get(m).map_or(String::new(), |v| format!("{v}")));
            out.push(',');
        }
        out.pop();
        out.push('\n');
    }
    std::fs::write(path, out)
}

/// Merges the shards' (or any) result files into `results.jsonl` and `results.csv` in
/// `out_dir`, one row per point index.
pub fn merge(inputs: &[PathBuf], out_dir: &Path) -> std::io::Result<Vec<PointResult>> {
    let mut all: BTreeMap<usize, PointResult> = BTreeMap::new();
    for p in inputs {
        let files: Vec<PathBuf> = if p.is_dir() {
            let mut v: Vec<PathBuf> = std::fs::read_dir(p)?.flatten().map(|e| e.path()).filter(|f| f.extension().is_some_and(|x| x == "jsonl")).collect();
            v.sort();
            v
        } else {
            vec![p.clone()]
        };
        for f in files {
            for r in read_results(&f) {
                all.insert(r.index, r);
            }
        }
    }
    std::fs::create_dir_all(out_dir)?;
    let results: Vec<PointResult> = all.into_values().collect();
    let mut text = String::new();
    for r in &results {
        text.push_str(&serde_json::to_string(r).expect("serialisable"));
        text.push('\n');
    }
    std::fs::write(out_dir.join("results.jsonl"), text)?;
    write_csv(&out_dir.join("results.csv"), &results)?;
    Ok(results)
}
