//! The transition's gait (section 5.3) as a timed schedule the climbing controller runs:
//! each round of a [`TransitionPlan`] lifts its group of legs at once (the others carry
//! the body: the lift instant), swings them to their next footholds on the ground, a
//! brick or a wall, places and loads them, then pushes the body to the round's pose with
//! every foot down. A round that lifts no leg only pushes.
//!
//! A swing lifts the foot along its surface's normal by `lift_height`, rises toward the
//! height it will approach its next foothold from (that foothold lifted along its own
//! normal) as far as the leg reaches, crosses, and places: a foot going from the ground
//! to a wall clears what stands between (a brick) rather than cutting across it.

use super::gait::{approach, check_reach, commands_into, forces_into, preloads, Builder, GaitSettings, PhaseKind, PlannedInstant, Schedule};
use crate::contact::Posture;
use crate::force::{plan_forces, ForcePlan, ForceSettings};
use crate::transition::TransitionPlan;
use crate::PlannerError;

use robots::RobotModel;

/// The schedule of `plan`, each instant's force plan made on the surfaces' own μ with
/// `margin` (a larger S_μ: more friction in reserve) where it has one, else with `force`
/// (the transition's S_μ, as the plan was made); an instant that has none even then is
/// planned on `assumed_mu` if given (what a planner that believed every surface held
/// that well would command: a hand-given sequence, as on hardware, is executed even
/// where the world cannot hold it).
pub fn schedule(robot: &RobotModel, plan: &TransitionPlan, force: &ForceSettings, margin: Option<&ForceSettings>, gait: &GaitSettings, assumed_mu: Option<f64>) -> Result<Schedule, PlannerError> {
    let started = std::time::Instant::now();
    let start_posture = plan.posture(0, None);
    let start = margin
        .and_then(|m| plan_forces(robot, &start_posture, m).ok())
        .map_or_else(|| plan_forces(robot, &start_posture, force), Ok)
        .map_err(|e| PlannerError::Round { round: 0, message: format!("start posture: {e}") })?;
    let mut b = Builder::new(robot, &start_posture, &start);
    let mut instants = Vec::new();
    for round in 1..plan.rounds.len() {
        let group = plan.lifted(round);
        let (from, to) = (plan.posture(round - 1, None), plan.posture(round, None));
        let planned = |label: String, posture: &Posture| -> Result<(String, ForcePlan, Posture), PlannerError> {
            let own = margin.and_then(|m| plan_forces(robot, posture, m).ok()).map_or_else(|| plan_forces(robot, posture, force), Ok);
            match (own, assumed_mu) {
                (Ok(fp), _) => Ok((label, fp, posture.clone())),
                (Err(_), Some(mu)) => {
                    let mut assumed = posture.clone();
                    assumed.contacts.iter_mut().for_each(|c| c.mu = mu);
                    let label = format!("{label} (mu {mu} assumed)");
                    plan_forces(robot, &assumed, force).map(|fp| (label.clone(), fp, assumed)).map_err(|e| PlannerError::Instant { round, label, source: Box::new(e) })
                }
                (Err(e), None) => Err(PlannerError::Instant { round, label, source: Box::new(e) }),
            }
        };
        let (push_label, end, to_planned) = planned(format!("push {round}"), &to)?;
        b.round = round;
        b.leg = group.first().copied().unwrap_or(0);
        b.group = Some(group.clone());
        if !group.is_empty() {
            let names: Vec<&str> = group.iter().map(|&l| robot.legs[l].name.as_str()).collect();
            let (label, lift_plan, lift) = planned(format!("lift {}", names.join(" ")), &plan.lift_instant(round, None))?;
            // Unload: the legs that stay take the load (the lift instant), the group goes
            // to touching.
            let mut ends = b.targets.clone();
            commands_into(&lift, &lift_plan, &mut ends);
            let contact = |p: &Posture, leg: usize| p.contacts.iter().find(|c| c.leg == leg).cloned().expect("every leg is in every round");
            for &leg in &group {
                ends[leg] = contact(&from, leg).point;
            }
            preloads(robot, &lift, &lift_plan, &mut b.next_preload);
            for &leg in &group {
                b.next_preload[leg].fill(0.0);
            }
            forces_into(&lift, &lift_plan, &mut b.next_forces);
            instants.push(PlannedInstant { round, label, posture: lift.clone(), plan: lift_plan });
            b.ramp(PhaseKind::Unload, gait.unload, from.body, ends);
            // Lift along the departure normal, rising to the approach height; swing
            // across; place along the arrival normal (as high as each leg reaches, down to
            // MIN_CLEARANCE).
            let body = b.body;
            let mut waypoints = Vec::new();
            for &leg in &group {
                let (a, c) = (contact(&from, leg), contact(&to, leg));
                waypoints.push((leg, approach(robot, leg, &body, &a, &c, gait), c));
            }
            let mut t = b.targets.clone();
            for (leg, (risen, _), _) in &waypoints {
                t[*leg] = *risen;
            }
            b.ramp(PhaseKind::Lift, gait.lift, body, t);
            b.ends_at(instants.len() - 1);
            let mut t = b.targets.clone();
            for (leg, (_, c_up), c) in &waypoints {
                t[*leg] = *c_up;
                b.toward[*leg] = -c.normal;
                b.footholds[*leg] = c.point;
            }
            b.ramp(PhaseKind::Swing, gait.swing, body, t);
            let mut t = b.targets.clone();
            for (leg, _, c) in &waypoints {
                t[*leg] = c.point - c.normal * gait.place_depth;
            }
            b.ramp(PhaseKind::Place, gait.place, body, t);
            // Load: pressed along the normal first (friction holds before the foot takes
            // its share), then to its planned deflection with the body where it still is
            // (the placed instant: every foot down, the body of the round before; the push
            // then carries the deflections to the round's own).
            let (placed_label, placed_plan, placed) = planned(format!("place {}", names.join(" ")), &Posture { body: from.body, contacts: to.contacts.clone() })?;
            let mut ends = b.targets.clone();
            commands_into(&placed, &placed_plan, &mut ends);
            preloads(robot, &placed, &placed_plan, &mut b.next_preload);
            let mut t = b.targets.clone();
            for (leg, _, c) in &waypoints {
                let deflection = ends[*leg] - c.point;
                t[*leg] = c.point + c.normal * deflection.dot(&c.normal).min(-gait.place_depth);
            }
            b.ramp(PhaseKind::Load, 0.5 * gait.load, body, t);
            forces_into(&placed, &placed_plan, &mut b.next_forces);
            // A placed foot stays at least half the place depth into its surface: a plan
            // can command it a little outside (the body's own deflection under the load
            // would bring it back), but a foot off its surface before the others have
            // settled never takes its load.
            for (leg, _, c) in &waypoints {
                let depth = (ends[*leg] - c.point).dot(&c.normal);
                ends[*leg] -= c.normal * (depth + 0.5 * gait.place_depth).max(0.0);
            }
            b.ramp(PhaseKind::Load, 0.5 * gait.load, body, ends);
            instants.push(PlannedInstant { round, label: placed_label, posture: placed, plan: placed_plan });
            b.ends_at(instants.len() - 1);
            preloads(robot, &to, &end, &mut b.next_preload);
            forces_into(&to, &end, &mut b.next_forces);
        } else {
            preloads(robot, &to, &end, &mut b.next_preload);
            forces_into(&to, &end, &mut b.next_forces);
        }
        let mut ends = b.targets.clone();
        commands_into(&to, &end, &mut ends);
        instants.push(PlannedInstant { round, label: push_label, posture: to_planned, plan: end });
        b.ramp(PhaseKind::Push, gait.push, to.body, ends);
        let targets = b.targets.clone();
        b.ramp(PhaseKind::Settle, gait.settle, to.body, targets);
        b.ends_at(instants.len() - 1);
    }
    check_reach(robot, &b.phases)?;
    Ok(Schedule { phases: b.phases, instants, start, duration: b.t, force_time: started.elapsed().as_secs_f64() })
}
