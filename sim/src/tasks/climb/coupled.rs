//! A climb planned by the coupled position-force planner (section 5.2, `[task.coupled]`):
//! P1 chooses the postures knowing each instant's forces; P2 projects, and when the
//! projection it was asked for fails, the other one is tried before the climb is called
//! infeasible.

use crate::SimError;
use planners::coupled::{heuristic_envelope, CoupledPlan, CoupledProblem, CoupledSettings, Envelope, EnvelopeMode, Fallback, LimbEnvelope, Projection};
use planners::posture::{PosturePlan, PostureProblem, PostureSettings};
use robots::RobotModel;
use worlds::{ClimbTask, Scenario};

/// The coupled planner's problem and settings for a climb.
#[derive(Debug, Clone)]
pub struct Coupled {
    pub problem: CoupledProblem,
    pub settings: CoupledSettings,
    /// Where the envelope came from: its file, or "heuristic".
    pub envelope_source: String,
}

/// What the coupled planner did, for the result and `chimney plan`.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct CoupledReport {
    /// The projection asked for.
    pub projection: Projection,
    /// Why it failed, if it did: the plan is then the refinement's.
    pub projection_failure: Option<String>,
    /// Solves of the refinement (0: P2's plan is run).
    pub refinements: usize,
    pub envelope: String,
    /// P1's program and search.
    pub variables: usize,
    pub binaries: usize,
    pub constraints: usize,
    pub objective: f64,
    pub gap: f64,
    pub nodes: usize,
    pub proven: bool,
    pub instants: usize,
    /// N·m: P1's own moment imbalance (what the envelope relaxed), and the plan's with
    /// P1's forces.
    pub moment_residual: f64,
    pub projected_residual: f64,
    /// With a multi-mode envelope (section 5.2.4.3): per round (0 the start), per contact
    /// leg (as the plan's legs), the mode P1 chose (`ground`, `wall`; `None` where no
    /// instant has the leg down on that round's foothold); empty without.
    pub modes: Vec<Vec<Option<String>>>,
    /// The accurate formulation's search, if it was the fallback (`fallback = "accurate"`).
    pub accurate: Option<AccurateReport>,
    /// P1's and the refinement's wall time, s (not part of the deterministic result).
    #[serde(skip)]
    pub time: f64,
    #[serde(skip)]
    pub refine_time: f64,
}

impl CoupledReport {
    /// One line for `chimney plan` and `chimney run`.
    pub fn line(&self) -> String {
        let after = match (&self.projection_failure, self.refinements) {
            (None, _) => format!("P2 projects the {}", format!("{:?}", self.projection).to_lowercase()),
            (Some(why), _) if self.accurate.is_some() => {
                let a = self.accurate.as_ref().expect("checked");
                format!(
                    "P2 of the {} failed ({why}); P by the accurate formulation ({} cells an axis, {} binaries): gap {:.2e}{}, {} nodes",
                    format!("{:?}", self.projection).to_lowercase(),
                    a.cells,
                    a.binaries,
                    a.gap,
                    if a.proven { " (proven)" } else { " (NOT proven: node limit)" },
                    a.nodes
                )
            }
            (Some(why), n) => format!("P2 of the {:?} failed ({why}); P refined from P1 in {n} solves", self.projection).replace("Forces", "forces").replace("Positions", "positions"),
        };
        format!(
            "coupled planner (section 5.2): P1 {} variables ({} binary), {} constraints, {} instants, envelope {}; objective {:.6}, gap {:.2e}{}, {} nodes, {:.3} s; moments P1 relaxed {:.1} N·m, plan's {:.1e} N·m; {after}{}",
            self.variables,
            self.binaries,
            self.constraints,
            self.instants,
            self.envelope,
            self.objective,
            self.gap,
            if self.proven { " (proven)" } else { " (NOT proven: node limit)" },
            self.nodes,
            self.time,
            self.moment_residual,
            self.projected_residual,
            if self.projection_failure.is_some() { format!(" ({:.3} s)", self.refine_time) } else { String::new() }
        ) + &self.modes_line()
    }

    /// The modes P1 chose, round by round: `; modes: 0 ground, 1 wall ×3 + ground ×3, …`.
    fn modes_line(&self) -> String {
        if self.modes.is_empty() {
            return String::new();
        }
        let rounds: Vec<String> = self
            .modes
            .iter()
            .enumerate()
            .map(|(j, round)| {
                let chosen: Vec<&String> = round.iter().flatten().collect();
                let mut names = chosen.clone();
                names.sort();
                names.dedup();
                let parts: Vec<String> = names.iter().map(|n| if names.len() == 1 { n.to_string() } else { format!("{n} ×{}", chosen.iter().filter(|m| *m == n).count()) }).collect();
                format!("{j} {}", parts.join(" + "))
            })
            .collect();
        format!("; modes by round: {}", rounds.join(", "))
    }

    fn of(plan: &CoupledPlan, envelope: &str, modes: &[EnvelopeMode]) -> Self {
        CoupledReport {
            projection: plan.projection,
            projection_failure: None,
            refinements: 0,
            envelope: envelope.into(),
            variables: plan.variables,
            binaries: plan.binaries,
            constraints: plan.constraints,
            objective: plan.p1.objective,
            gap: plan.p1.gap,
            nodes: plan.p1.nodes,
            proven: plan.p1.proven,
            instants: plan.forces.len(),
            moment_residual: plan.moment_residual,
            projected_residual: plan.projected_residual,
            modes: plan.modes.iter().map(|round| round.iter().map(|k| k.map(|k| modes[k].name.clone())).collect()).collect(),
            accurate: None,
            time: plan.p1.time,
            refine_time: 0.0,
        }
    }
}

/// The climb's coupled problem, if `[task.coupled]` asks for it.
pub fn coupled_problem(robot: &RobotModel, scenario: &Scenario, task: &ClimbTask, problem: &PostureProblem, ps: &PostureSettings, order: &[usize]) -> Result<Option<Coupled>, SimError> {
    let Some(table) = &task.coupled else { return Ok(None) };
    let err = |field: &str, message: String| SimError::field(scenario, field, message);
    let mut table = table.clone();
    let file = table.remove("envelope");
    let settings: CoupledSettings = toml::Value::Table(table).try_into().map_err(|e: toml::de::Error| err("task.coupled", e.message().to_string()))?;
    for (field, v, ok) in [
        ("s_mu", settings.s_mu, settings.s_mu >= 1.0),
        ("s_tau", settings.s_tau, settings.s_tau >= 1.0),
        ("min_normal", settings.min_normal, settings.min_normal >= 0.0),
        ("max_normal", settings.max_normal, settings.max_normal > settings.min_normal),
        ("max_shear", settings.max_shear.unwrap_or(1.0), settings.max_shear.unwrap_or(1.0) > 0.0),
        ("w_force", settings.w_force, settings.w_force >= 0.0),
        ("gap", settings.gap, settings.gap > 0.0 && settings.gap < 1.0),
    ] {
        if !(ok && v.is_finite()) {
            let what = match field {
                "s_mu" | "s_tau" => "a safety factor, at least 1",
                "max_normal" => "a force, N, above min_normal",
                "gap" => "a relative gap in (0, 1)",
                "w_force" => "a weight, at least 0",
                _ => "a force, N, at least 0 (max_shear above 0)",
            };
            return Err(err(&format!("task.coupled.{field}"), format!("{v}: {what}")));
        }
    }
    if settings.max_nodes == 0 {
        return Err(err("task.coupled.max_nodes", "0: at least 1 node".into()));
    }
    if !(1..=16).contains(&settings.accurate_cells) {
        return Err(err("task.coupled.accurate_cells", format!("{}: 1 to 16 cells an arm axis", settings.accurate_cells)));
    }
    let legs: Vec<String> = problem.start.contacts.iter().map(|c| robot.legs[c.leg].name.clone()).collect();
    let weight = robot.total_mass * scenario.physics.gravity;
    let (envelope, modes, envelope_source) = match file {
        None => (heuristic_envelope(problem, ps, &settings, weight, &legs), Vec::new(), "heuristic".to_string()),
        Some(v) => {
            let Some(name) = v.as_str() else { return Err(err("task.coupled.envelope", format!("{v}: a file's path (TOML of McCormick boxes), relative to the scenario"))) };
            let path = scenario.path.parent().unwrap_or(std::path::Path::new(".")).join(name);
            let env = read_envelope(&path).map_err(|m| err("task.coupled.envelope", m))?;
            let bad = |m: String| err("task.coupled.envelope", format!("{}: {m}", path.display()));
            if env.robot != robot.name {
                return Err(bad(format!("robot: an envelope of `{}`, the scenario's robot is `{}`", env.robot, robot.name)));
            }
            let modes = env
                .modes
                .iter()
                .map(|m| fit(&m.limbs, &legs).map(|limbs| EnvelopeMode { name: m.name.clone(), limbs }).map_err(|e| bad(format!("modes.{}.{e}", m.name))))
                .collect::<Result<Vec<_>, _>>()?;
            let limbs = if modes.is_empty() { fit(&env.limbs, &legs).map_err(bad)? } else { planners::coupled::hull(&modes) };
            (limbs, modes, path.display().to_string())
        }
    };
    let order = problem.start.contacts.iter().map(|c| order.iter().position(|&l| l == c.leg).unwrap_or(0)).collect();
    let mut coupled = CoupledProblem::new(robot, problem.clone(), order, scenario.physics.gravity, envelope);
    if !modes.is_empty() {
        coupled = coupled.with_modes(modes);
    }
    // P1's cones keep back what the force plans do for force tracking.
    coupled.tracking = crate::stance::force_settings(scenario.stance.force_plan.as_ref(), scenario.physics.gravity).tracking;
    Ok(Some(Coupled { problem: coupled, settings, envelope_source }))
}

/// Writes an envelope file (what [`read_envelope`] reads), its first lines saying what it
/// is for: `about` (the scenario, how it was made).
pub fn write_envelope(path: &std::path::Path, env: &Envelope, about: &str) -> Result<(), String> {
    let text = format!(
        "# McCormick boxes of the coupled planner (section 5.2.2) for {about}: per leg, its toe's arm from the body\n# point (m) and its force (N), [lower, upper] per body axis.\n{}",
        toml::to_string(env).map_err(|e| e.to_string())?
    );
    std::fs::write(path, text).map_err(|e| format!("{}: cannot write: {e}", path.display()))
}

/// An envelope file: TOML with `robot`, `source` and a `[[limbs]]` table per leg, or two
/// or more `[[modes]]` (each a `name` and its `[[modes.limbs]]`).
pub fn read_envelope(path: &std::path::Path) -> Result<Envelope, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let env: Envelope = toml::from_str(&text).map_err(|e| format!("{}: {}", path.display(), e.message()))?;
    match (env.limbs.is_empty(), env.modes.len()) {
        (true, 0) => return Err(format!("{}: limbs: no boxes (give [[limbs]], or two or more [[modes]])", path.display())),
        (false, n) if n > 0 => return Err(format!("{}: modes: give [[limbs]] or [[modes]], not both", path.display())),
        (_, 1) => return Err(format!("{}: modes: one mode; a multi-mode envelope has two or more (one mode is [[limbs]])", path.display())),
        _ => {}
    }
    for (k, m) in env.modes.iter().enumerate() {
        if m.name.is_empty() || env.modes[..k].iter().any(|o| o.name == m.name) {
            return Err(format!("{}: modes[{k}].name: `{}`: each mode needs a name of its own", path.display(), m.name));
        }
    }
    let boxes = env.limbs.iter().map(|l| (String::from("limbs"), l)).chain(env.modes.iter().flat_map(|m| m.limbs.iter().map(move |l| (format!("modes.{}.limbs", m.name), l))));
    for (at, l) in boxes {
        for (what, b) in [("position", &l.position), ("force", &l.force)] {
            if let Some(k) = (0..3).find(|&k| !(b[0][k].is_finite() && b[1][k].is_finite() && b[0][k] < b[1][k])) {
                return Err(format!("{}: {at}.{}.{what}: axis {k} is [{}, {}], not [lower, upper] with lower < upper", path.display(), l.leg, b[0][k], b[1][k]));
            }
        }
    }
    Ok(env)
}

/// An envelope's (or one mode's) boxes for these contact legs, in their order: a box for
/// each, no other leg, none twice.
fn fit(limbs: &[LimbEnvelope], legs: &[String]) -> Result<Vec<LimbEnvelope>, String> {
    let mut seen = std::collections::BTreeSet::new();
    for l in limbs {
        if !legs.contains(&l.leg) {
            return Err(format!("limbs: leg `{}` is not one of the contact legs {legs:?}", l.leg));
        }
        if !seen.insert(&l.leg) {
            return Err(format!("limbs: leg `{}` has two boxes", l.leg));
        }
    }
    legs.iter()
        .map(|leg| limbs.iter().find(|l| &l.leg == leg).cloned().ok_or_else(|| format!("limbs: no box for leg `{leg}` ({} of the {} contact legs have one)", limbs.len(), legs.len())))
        .collect()
}

/// P1 → P2 with the projection asked for; when P2 of the positions finds none, the
/// refinement ([`refine`]) from the same P1 at once.
pub fn solve(c: &Coupled, robot: &RobotModel, ps: &PostureSettings, g: f64) -> Result<(PosturePlan, CoupledReport, CoupledPlan), planners::PlannerError> {
    let started = std::time::Instant::now();
    let p1 = c.problem.solve_p1(ps, &c.settings)?;
    let mut report = CoupledReport::of(&p1, &c.envelope_source, &c.problem.modes);
    // P1's wall time with its first incumbent's search.
    report.time = started.elapsed().as_secs_f64();
    report.projection = c.settings.projection;
    let plan = match c.settings.projection {
        Projection::Forces => p1.clone(),
        Projection::Positions => match c.problem.projected(ps, &c.settings, &p1) {
            Ok(plan) => {
                report.projected_residual = plan.projected_residual;
                plan
            }
            Err(e @ planners::PlannerError::Projection(_)) => refine(c, robot, ps, &p1, &mut report, e.to_string(), g)?,
            Err(e) => return Err(e),
        },
    };
    // The state kept for a later fallback is P1's, whatever P2 made of it.
    Ok((plan.plan.clone(), report, p1))
}

/// The fallback after `failure` (P2 could not project P1's plan), as `[task.coupled]
/// fallback` says: P by sequential convex programming from P1's solution
/// ([`CoupledProblem::refine`]), or the accurate formulation
/// ([`CoupledProblem::solve_accurate`]).
pub fn refine(c: &Coupled, robot: &RobotModel, ps: &PostureSettings, p1: &CoupledPlan, report: &mut CoupledReport, failure: String, g: f64) -> Result<CoupledPlan, planners::PlannerError> {
    report.projection_failure = Some(failure);
    let started = std::time::Instant::now();
    let plan = match c.settings.fallback {
        Fallback::Refine => c.problem.refine(robot, ps, &c.settings, p1, g)?,
        Fallback::Accurate => {
            let plan = c.problem.solve_accurate(ps, &c.settings, c.settings.accurate_cells)?;
            report.accurate = Some(AccurateReport { cells: c.settings.accurate_cells, binaries: plan.binaries, gap: plan.p1.gap, nodes: plan.p1.nodes, proven: plan.p1.proven });
            plan
        }
    };
    report.refinements = plan.refinements;
    report.projected_residual = plan.projected_residual;
    report.refine_time = started.elapsed().as_secs_f64();
    Ok(plan)
}

/// The accurate formulation's search when it was the fallback.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct AccurateReport {
    pub cells: usize,
    pub binaries: usize,
    pub gap: f64,
    pub nodes: usize,
    pub proven: bool,
}
