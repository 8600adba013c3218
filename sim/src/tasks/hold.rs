//! Hold the stance (section 4.2): ramp every foot into its wall and keep it there; the
//! run is judged by the monitor's criteria alone (slip, lost feet, over-torque, fall,
//! and creep: the body must hold still).

use super::{PlannedForce, Task, TaskReport};
use crate::metrics::Monitor;
use crate::sensors::BodyState;
use crate::stance::StancePlan;
use nalgebra::UnitQuaternion;
use planners::control::stance::StanceController;
use planners::control::servos::ServoGroup;
use planners::control::ServoBus;
use planners::PlannerError;
use robots::RobotModel;
use worlds::{Scenario, World};

/// The controller that loads a stance: from goals that hold each leg's weight to the
/// pushed goals over the scenario's push ramp.
pub fn stance_controller(robot: &RobotModel, scenario: &Scenario, stance: &StancePlan) -> StanceController {
    let mut c = StanceController::new(robot, stance.q_hover.clone(), stance.q_push.clone(), scenario.stance.push_ramp);
    c.servos.watch = watch(scenario);
    c
}

/// How the scenario's controllers keep watch over their servos.
pub fn watch(scenario: &Scenario) -> planners::control::servos::Watch {
    planners::control::servos::Watch { torque_every: scenario.controller.torque_watch, silent_after: scenario.controller.silent_after }
}

/// The stance's force plan as planned feet, when it has one.
pub fn stance_forces(world: &World, stance: &StancePlan) -> Option<Vec<PlannedForce>> {
    stance.force_plan.as_ref().map(|plan| PlannedForce::of(&stance.posture(world), plan))
}

pub struct Hold {
    stance: StanceController,
    planned: Option<Vec<PlannedForce>>,
}

impl Hold {
    pub fn new(robot: &RobotModel, world: &World, scenario: &Scenario, stance: &StancePlan) -> Self {
        Hold { stance: stance_controller(robot, scenario, stance), planned: stance_forces(world, stance) }
    }
}

impl Task for Hold {
    fn holds_still(&self) -> bool {
        true
    }

    fn end_time(&self) -> Option<f64> {
        None
    }

    fn goals(&mut self, t: f64, _imu: UnitQuaternion<f64>) -> Vec<f64> {
        self.stance.goals(t)
    }

    fn servos(&self) -> &ServoGroup {
        &self.stance.servos
    }

    fn send(&mut self, t: f64, _imu: UnitQuaternion<f64>, buses: &mut [&mut dyn ServoBus]) -> Result<(), PlannerError> {
        self.stance.send(t, buses)
    }

    fn receive(&mut self, t: f64, buses: &mut [&mut dyn ServoBus]) -> Result<(), PlannerError> {
        self.stance.receive(t, buses)
    }

    fn planned_forces(&self, _t: f64) -> Option<&[PlannedForce]> {
        self.planned.as_deref()
    }

    fn finish(&self, _t: f64, _end: &BodyState, _monitor: &mut Monitor) -> TaskReport {
        TaskReport::Hold
    }
}
