//! A climb's first stage when it starts on the ground (section 5.3): the transition plan
//! from the stance to the wall posture of `[task.transition] goal`, and its gait. The
//! climb's own posture plan then starts from that goal, and its schedule follows the
//! transition's in one controller run.

use crate::error::Infeasibility;
use crate::stance::{plan_stance, StancePlan};
use crate::SimError;
use planners::control::gait::{GaitSettings, Phase, PhaseKind, Schedule};
use planners::force::ForceSettings;
use planners::transition::{transition_regions, Lift, TransitionPlan, TransitionProblem, TransitionSettings};
use planners::PlannerError;
use robots::RobotModel;
use worlds::{Scenario, TransitionTask, World};

/// The most rounds a transition may have.
pub const MAX_ROUNDS: usize = 12;

/// The transition planned before a climb.
#[derive(Debug, Clone)]
pub struct TransitionStage {
    pub task: TransitionTask,
    pub settings: TransitionSettings,
    pub plan: TransitionPlan,
    pub schedule: Schedule,
    /// The posture it ends in, as a stance (the climb's start).
    pub goal: StancePlan,
}

/// The goal posture as a stance: the scenario's stance with the goal's body and feet.
fn goal_stance(robot: &RobotModel, world: &World, scenario: &Scenario, task: &TransitionTask) -> Result<StancePlan, SimError> {
    posture_stance(robot, world, scenario, &task.goal, "task.transition.goal.")
}

/// A goal posture (`field` names it in errors, e.g. `task.goal.`) as a stance: the
/// scenario's stance with its body and feet.
pub fn posture_stance(robot: &RobotModel, world: &World, scenario: &Scenario, posture: &worlds::TransitionGoal, field: &str) -> Result<StancePlan, SimError> {
    let mut goal = scenario.clone();
    goal.stance.body_position = posture.body_position;
    goal.stance.feet = posture.feet.clone();
    goal.stance.jitter = 0.0;
    plan_stance(robot, world, &goal, &[]).map_err(|e| match e {
        SimError::Stance { path, field: f, message } => SimError::Stance { path, field: f.replacen("stance.", field, 1), message: format!("the goal posture is unreachable: {message}") },
        e => e,
    })
}

/// The hand-given sequence's lifts: `LEG` or `LEG:surface` per lifted leg.
fn sequence(robot: &RobotModel, scenario: &Scenario, rounds: &[Vec<String>]) -> Result<Vec<Vec<Lift>>, SimError> {
    let legs: Vec<&str> = robot.legs.iter().map(|l| l.name.as_str()).collect();
    rounds
        .iter()
        .enumerate()
        .map(|(i, group)| {
            group
                .iter()
                .map(|item| {
                    let (name, surface) = match item.split_once(':') {
                        Some((n, s)) => (n.trim(), Some(s.trim().to_string())),
                        None => (item.trim(), None),
                    };
                    let leg = legs
                        .iter()
                        .position(|l| *l == name)
                        .ok_or_else(|| SimError::field(scenario, "task.transition.sequence", format!("round {}: {} has no leg `{name}`; its legs are {legs:?}", i + 1, robot.name)))?;
                    Ok(Lift { leg, surface })
                })
                .collect()
        })
        .collect()
}

/// The transition planner's problem and settings for `task` from `stance`, checked.
pub fn transition_problem(robot: &RobotModel, world: &World, scenario: &Scenario, task: &TransitionTask, stance: &StancePlan) -> Result<(TransitionProblem, TransitionSettings, StancePlan), SimError> {
    let err = |field: &str, message: String| SimError::field(scenario, field, message);
    let settings: TransitionSettings = toml::Value::Table(task.plan.clone()).try_into().map_err(|e: toml::de::Error| err("task.transition.plan", e.message().to_string()))?;
    if settings.rounds == 0 || settings.rounds > MAX_ROUNDS {
        return Err(err("task.transition.plan.rounds", format!("{}: a transition has 1 to {MAX_ROUNDS} rounds", settings.rounds)));
    }
    for name in settings.leg_workspace.keys() {
        if !robot.legs.iter().any(|l| &l.name == name) {
            return Err(err("task.transition.plan.leg_workspace", format!("{} has no leg `{name}`", robot.name)));
        }
    }
    let goal = goal_stance(robot, world, scenario, task)?;
    let start = stance.posture(world);
    let end = goal.posture(world);
    // Each foot's workspace ball about its place midway between the start and the goal
    // (body frame).
    let nominal = start.contacts.iter().zip(&end.contacts).map(|(a, b)| nalgebra::Point3::from(((start.body.inverse() * a.point).coords + (end.body.inverse() * b.point).coords) * 0.5)).collect();
    let sequence = match &task.sequence {
        Some(s) => Some(sequence(robot, scenario, s)?),
        None => None,
    };
    let problem = TransitionProblem { start, goal: end, nominal, regions: transition_regions(world, settings.margin), sequence, assumed_mu: task.assumed_mu };
    problem.check(robot, &settings).map_err(|e| err("task.transition", e.to_string()))?;
    Ok((problem, settings, goal))
}

/// Plans the transition of `task` from `stance`: the contact sequence, the rounds, and
/// the gait's schedule (force plans at `force`, with the transition's S_μ).
pub fn plan_transition(
    robot: &RobotModel,
    world: &World,
    scenario: &Scenario,
    task: &TransitionTask,
    stance: &StancePlan,
    force: &ForceSettings,
    gait: &GaitSettings,
) -> Result<TransitionStage, SimError> {
    let err = |field: &str, message: String| SimError::field(scenario, field, message);
    let (problem, settings, goal) = transition_problem(robot, world, scenario, task, stance)?;
    let plan = problem.solve(robot, &settings).map_err(|e| match e {
        // No sequence meets the statics and the reach: what the robot cannot do.
        PlannerError::Transition(m) if m.starts_with("no ") => SimError::Infeasible { path: scenario.path.clone(), reason: Infeasibility::Kinematics, message: format!("transition: {m}") },
        e => err("task.transition", e.to_string()),
    })?;
    // The stance's force settings (S_μ 1.8) where an instant has a plan with them, else
    // the transition's S_μ.
    let margin = *force;
    let force = ForceSettings { s_mu: settings.s_mu, ..*force };
    let schedule = planners::control::transition_gait::schedule(robot, &plan, &force, Some(&margin).filter(|m| m.s_mu > force.s_mu), gait, task.assumed_mu).map_err(|e| {
        let reason = if e.is_force_infeasible() { Infeasibility::Force } else { Infeasibility::Kinematics };
        SimError::Infeasible { path: scenario.path.clone(), reason, message: format!("transition ({}): {e}", plan.groups()) }
    })?;
    Ok(TransitionStage { task: task.clone(), settings, plan, schedule, goal })
}

/// The transition's schedule followed by the climb's: the climb's phases after a ramp
/// from where the transition leaves every foot to where the climb starts them (its own
/// force plan of the same posture), its rounds and instants numbered on.
pub fn join(first: &Schedule, then: &Schedule, ramp: f64) -> Schedule {
    let mut phases = first.phases.clone();
    let rounds = phases.last().map_or(0, |p| p.round);
    let (t0, n) = (first.duration, first.instants.len());
    let mut duration = first.duration;
    if let (Some(last), Some(next)) = (first.phases.last(), then.phases.first()) {
        let pair = |a: &[nalgebra::Point3<f64>], b: &[nalgebra::Point3<f64>]| a.iter().zip(b).map(|(a, b)| [*a, *b]).collect();
        let (_, from) = last.at(1.0);
        let (_, to) = next.at(0.0);
        phases.push(Phase {
            kind: PhaseKind::Push,
            round: rounds,
            leg: last.leg,
            group: Vec::new(),
            start: t0,
            end: t0 + ramp,
            body: [last.body[1], next.body[0]],
            targets: pair(&from, &to),
            toward: next.toward.clone(),
            footholds: next.footholds.clone(),
            preload: last.preload.iter().zip(&next.preload).map(|(a, b)| [a[1].clone(), b[0].clone()]).collect(),
            airborne: false,
            open: next.open.clone(),
            forces: last.forces.iter().zip(&next.forces).map(|(a, b)| [a[1], b[0]]).collect(),
            instant: None,
        });
        duration += ramp;
    }
    for p in &then.phases {
        let mut p = p.clone();
        p.start += duration;
        p.end += duration;
        p.round += rounds;
        p.instant = p.instant.map(|i| i + n);
        phases.push(p);
    }
    let mut instants = first.instants.clone();
    instants.extend(then.instants.iter().cloned().map(|mut i| {
        i.round += rounds;
        i
    }));
    Schedule { phases, instants, start: first.start.clone(), duration: duration + then.duration, force_time: first.force_time + then.force_time }
}
