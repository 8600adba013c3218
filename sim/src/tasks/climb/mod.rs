//! The climb (section 5.1): once the stance is loaded and has held still for
//! [`HOLD_BEFORE`], the gait controller executes the plan through the bus; each critical
//! instant's foot forces are measured against their force plan as its phase ends, and
//! the climb is judged on height, rounds and force agreement.

pub mod coupled;
mod metrics;
mod plan;
pub mod transition;

pub use metrics::{percentiles, ClimbMetrics, InstantRecord, TransitionReport};
pub use plan::{exact, learned, plan_climb, posture_problem, ClimbPlan, KnnMetric, Learned, LearnedUsage, WeakHold, HOLD_AFTER, HOLD_BEFORE};

use super::{PlannedForce, Task, TaskReport};
use crate::metrics::{FailureKind, Monitor};
use crate::sensors::{BodyState, FootContact};
use crate::stance::StancePlan;
use nalgebra::{Point3, UnitQuaternion};
use planners::control::climb::ClimbController;
use planners::control::gait::PhaseKind;
use planners::control::servos::ServoGroup;
use planners::control::stance::StanceController;
use planners::control::ServoBus;
use planners::force::friction_safety;
use planners::PlannerError;
use robots::RobotModel;
use worlds::{Scenario, World};

/// A climb in progress.
pub struct Climb<'a> {
    plan: &'a ClimbPlan,
    legs: Vec<String>,
    /// Body height at the start, m.
    start_height: f64,
    /// Body position at the start, m, and the goal's horizontal direction (unit; the
    /// start body's x turned toward `goal_x`'s sign): a walk's travel is measured along it.
    start_position: nalgebra::Vector3<f64>,
    along: nalgebra::Vector3<f64>,
    /// Loads the stance, then hands over to the climber.
    stance: StanceController,
    climber: ClimbController,
    /// The critical instants measured so far, and the next phase to look at.
    instants: Vec<InstantRecord>,
    next_phase: usize,
    /// The stance's planned feet, then per critical instant its planned feet, and per
    /// gait phase the instant it leads to.
    stance_forces: Option<Vec<PlannedForce>>,
    instant_forces: Vec<Vec<PlannedForce>>,
    phase_instant: Vec<Option<usize>>,
    /// Whether the cycle in progress is the climber's, and whether the climber has taken
    /// over the servos.
    climber_cycle: bool,
    handed_over: bool,
}

impl<'a> Climb<'a> {
    pub fn new(robot: &RobotModel, world: &World, scenario: &Scenario, stance: &StancePlan, plan: &'a ClimbPlan) -> Self {
        // Replaced by the stance controller's when the climber takes over.
        let servos = ServoGroup::new(robot).with_watch(super::hold::watch(scenario));
        let start = scenario.settle_time() + HOLD_BEFORE;
        // On holds, the climber controls squared grippers, as they were planned.
        let squared = plan.on_holds.then(|| robot.squaring_grippers());
        Climb {
            plan,
            legs: robot.legs.iter().map(|l| l.name.clone()).collect(),
            start_height: stance.body_pose.translation.z,
            start_position: stance.body_pose.translation.vector,
            along: {
                let x = stance.body_pose.rotation * nalgebra::Vector3::x();
                let h = nalgebra::Vector3::new(x.x, x.y, 0.0);
                h.try_normalize(1e-9).unwrap_or_else(nalgebra::Vector3::x) * if plan.task.goal_x < 0.0 { -1.0 } else { 1.0 }
            },
            stance: super::hold::stance_controller(robot, scenario, stance),
            climber: ClimbController::new(squared.as_ref().unwrap_or(robot), plan.schedule.clone(), plan.gait, start, servos, stance.q_push.clone()),
            instants: Vec::new(),
            next_phase: 0,
            stance_forces: super::hold::stance_forces(world, stance),
            instant_forces: plan.schedule.instants.iter().map(|i| PlannedForce::of(&i.posture, &i.plan)).collect(),
            phase_instant: (0..plan.schedule.phases.len()).map(|k| plan.schedule.phases[k..].iter().find_map(|p| p.instant)).collect(),
            climber_cycle: false,
            handed_over: false,
        }
    }

    fn climbing(&self, t: f64) -> bool {
        t >= self.climber.start_time
    }

    /// The climb's metrics at run time `t`, the body having ended at `end`.
    fn metrics(&self, t: f64, end: &BodyState, monitor: &Monitor) -> ClimbMetrics {
        let (plan, c) = (self.plan, &self.climber);
        let tau = c.clock(t) - c.start_time;
        let rounds_planned = plan.plan.rounds.len() - 1 + plan.transition.as_ref().map_or(0, |t| t.plan.rounds.len() - 1);
        // A round is done when its last phase has ended.
        let phases = &plan.schedule.phases;
        let rounds_done = match phases.iter().find(|p| p.end > tau + 1e-9) {
            Some(p) => p.round - 1,
            None => rounds_planned,
        };
        let errors: Vec<f64> = self.instants.iter().flat_map(|i| i.errors.iter().copied()).collect();
        let (median, p90) = percentiles(errors);
        let peak = monitor.joint_metrics.iter().map(|j| j.peak_torque_ratio).fold(0.0, f64::max);
        let (planned_s_tau, planned_s_mu) = plan.schedule.lowest_safety_factors();
        let duration = plan.schedule.duration;
        ClimbMetrics {
            height_climbed: end.position[2] - self.start_height,
            planned_climb: plan.plan.climb(),
            advance: (nalgebra::Vector3::from(end.position) - self.start_position).dot(&self.along),
            planned_advance: plan.plan.rounds.last().map_or(0.0, |r| (nalgebra::Vector3::from(r.body_position) - self.start_position).dot(&self.along)),
            rounds_planned,
            rounds_done,
            max_slip: monitor.feet.iter().map(|f| f.max_slip).fold(0.0, f64::max),
            max_placement_error: self.instants.iter().flat_map(|i| i.placement.iter().copied()).fold(0.0, f64::max),
            peak_torque_ratio: peak,
            planned_s_tau,
            planned_s_mu,
            simulated_s_tau: 1.0 / peak.max(1e-12),
            simulated_s_mu: self.instants.iter().map(|i| i.simulated_s_mu).fold(f64::INFINITY, f64::min),
            planned_grasp_utilization: plan
                .schedule
                .instants
                .iter()
                .flat_map(|i| i.posture.contacts.iter().zip(&i.plan.forces))
                .filter(|(c, _)| c.adhesion > 0.0 || c.pull_off > 0.0)
                .map(|(c, f)| {
                    let n = f.dot(&c.normal);
                    let shear = (f - c.normal * n).norm() / (c.adhesion + c.mu * n.max(0.0));
                    let pull = if c.pull_off > 0.0 { (-n).max(0.0) / c.pull_off } else { 0.0 };
                    shear.max(pull)
                })
                .fold(0.0, f64::max),
            force_error_median: median,
            force_error_p90: p90,
            unreachable_cycles: c.unreachable.clone(),
            max_yaw_deg: plan.plan.rounds.iter().map(|r| r.rotation[2].abs()).fold(0.0, f64::max).to_degrees(),
            regions_used: plan.regions_used(self.legs.len(), &plan.plan.legs),
            speed: if duration > 0.0 { plan.plan.climb() / duration * 60.0 } else { 0.0 },
            posture_variables: plan.plan.variables,
            posture_binaries: plan.plan.binaries,
            posture_constraints: plan.plan.constraints,
            posture_solution: plan.plan.solution.clone(),
            posture_segments: plan.plan.segments,
            force_plans: plan.schedule.instants.len() + 1,
            force_plan_time: plan.schedule.force_time,
            rounds: plan.plan.rounds.clone(),
            instants: self.instants.clone(),
            transition: plan.transition.as_ref().map(|t| TransitionReport::of(&t.plan, t.task.sequence.is_some())),
            coupled: plan.coupled.clone(),
        }
    }

    /// The climb's own criteria: every round done, the height, the force agreement.
    fn judge(&self, t: f64, m: &ClimbMetrics, monitor: &mut Monitor) {
        let task = &self.plan.task;
        if m.rounds_done < m.rounds_planned {
            monitor.record(FailureKind::ClimbShort, t, format!("the run ended after {} of {} rounds", m.rounds_done, m.rounds_planned));
        }
        if m.height_climbed < task.min_climb {
            monitor.record(FailureKind::ClimbShort, t, format!("climbed {:.3} m, less than {} m", m.height_climbed, task.min_climb));
        }
        if task.min_advance > 0.0 && m.advance < task.min_advance {
            monitor.record(FailureKind::ClimbShort, t, format!("went {:.3} m across, less than {} m", m.advance, task.min_advance));
        }
        if m.force_error_median > task.max_force_error {
            monitor.record(
                FailureKind::ForceMismatch,
                t,
                format!("simulated foot forces {:.1} % off the plan (median), more than {:.1} %", 100.0 * m.force_error_median, 100.0 * task.max_force_error),
            );
        }
    }
}

impl Task for Climb<'_> {
    fn holds_still(&self) -> bool {
        false
    }

    fn counts_on_grasps(&self) -> bool {
        self.plan.on_holds
    }

    fn end_time(&self) -> Option<f64> {
        Some(self.climber.start_time + self.climber.schedule.duration + HOLD_AFTER)
    }

    fn goals(&mut self, t: f64, imu: UnitQuaternion<f64>) -> Vec<f64> {
        if self.climbing(t) {
            self.climber.goals(t, Some(imu))
        } else {
            self.stance.goals(t)
        }
    }

    /// The stance controller's until the climb starts, then the climber's.
    fn servos(&self) -> &ServoGroup {
        if self.handed_over {
            &self.climber.servos
        } else {
            &self.stance.servos
        }
    }

    /// The stance controller's cycles until the climb starts, then the climber's; a
    /// cycle is the climber's if its first half was.
    fn send(&mut self, t: f64, imu: UnitQuaternion<f64>, buses: &mut [&mut dyn ServoBus]) -> Result<(), PlannerError> {
        self.climber_cycle = self.climbing(t);
        if self.climber_cycle {
            if !self.handed_over {
                // The climber takes over the stance controller's servos as they are.
                self.handed_over = true;
                self.climber.take_over(t, self.stance.servos.clone(), self.stance.held.clone());
            }
            self.climber.send(t, Some(imu), buses)
        } else {
            self.stance.send(t, buses)
        }
    }

    fn receive(&mut self, t: f64, buses: &mut [&mut dyn ServoBus]) -> Result<(), PlannerError> {
        if self.climber_cycle {
            self.climber.receive(t, buses)
        } else {
            self.stance.receive(t, buses)
        }
    }

    /// Off its foothold from the unload until it is loaded again: the moving leg.
    fn footholds(&self, t: f64) -> Option<Vec<bool>> {
        let c = &self.climber;
        let tau = c.clock(t) - c.start_time;
        let phase = &c.schedule.phases[c.schedule.phase_index(tau)?];
        (tau >= 0.0).then(|| {
            (0..self.legs.len())
                .map(|li| !(phase.moves(li) && matches!(phase.kind, PhaseKind::Unload | PhaseKind::Release | PhaseKind::Lift | PhaseKind::Swing | PhaseKind::Place | PhaseKind::Grasp | PhaseKind::Load)))
                .collect()
        })
    }

    /// The forces of each critical instant whose phase just ended.
    fn observe(&mut self, t: f64, feet: &[(FootContact, Point3<f64>)]) {
        let schedule = &self.climber.schedule;
        let tau = self.climber.clock(t) - self.climber.start_time;
        if schedule.phase_index(tau).is_none() {
            return;
        }
        while self.next_phase < schedule.phases.len() && schedule.phases[self.next_phase].end <= tau {
            let p = &schedule.phases[self.next_phase];
            self.next_phase += 1;
            let Some(i) = p.instant else { continue };
            let inst = &schedule.instants[i];
            let (mut planned, mut simulated, mut errors, mut placement) = (vec![], vec![], vec![], vec![]);
            let mut s_mu = f64::INFINITY;
            for (ci, contact) in inst.posture.contacts.iter().enumerate() {
                let fp = inst.plan.forces[ci];
                let f = feet[contact.leg].0.force();
                errors.push((f - fp).norm() / fp.norm().max(1e-9));
                let off = feet[contact.leg].1 - contact.point;
                placement.push((off - contact.normal * off.dot(&contact.normal)).norm());
                planned.push(fp.into());
                simulated.push(f.into());
                if contact.adhesion == 0.0 && contact.pull_off == 0.0 {
                    s_mu = s_mu.min(friction_safety(&f, &contact.normal, contact.mu));
                }
            }
            self.instants.push(InstantRecord {
                round: inst.round,
                label: inst.label.clone(),
                time: t,
                legs: inst.posture.contacts.iter().map(|c| self.legs[c.leg].clone()).collect(),
                planned,
                simulated,
                errors,
                placement,
                planned_s_mu: inst.plan.s_mu,
                simulated_s_mu: s_mu,
                planned_s_tau: inst.plan.s_tau,
            });
        }
    }

    /// The wrists' force/torque sensors to the climber's admittance (eq 3.1).
    fn sense(&mut self, _t: f64, readings: &crate::sensors::Readings) {
        let forces: Vec<[f64; 3]> = readings.force_torque.iter().map(|w| w.force).collect();
        self.climber.sense(&readings.imu, &forces);
    }

    fn activity(&self, t: f64) -> Option<usize> {
        if self.climbing(t) {
            self.climber.schedule.phase_index(self.climber.clock(t) - self.climber.start_time)
        } else {
            None
        }
    }

    fn planned_forces(&self, t: f64) -> Option<&[PlannedForce]> {
        match self.activity(t) {
            Some(k) => self.phase_instant[k].map(|i| self.instant_forces[i].as_slice()),
            None => self.stance_forces.as_deref(),
        }
    }

    fn describe(&self, activity: usize) -> String {
        let p = &self.climber.schedule.phases[activity];
        format!("round {}: {} {:?}", p.round, self.legs[p.leg], p.kind)
    }

    fn finish(&self, t: f64, end: &BodyState, monitor: &mut Monitor) -> TaskReport {
        let m = self.metrics(t, end, monitor);
        if !monitor.must_stop() {
            self.judge(t, &m, monitor);
        }
        TaskReport::Climb(Box::new(m))
    }
}
