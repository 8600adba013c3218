//! What a run is given, constant for its life: the scenario, the robot and the world it
//! names, and the plans made from them before anything moves: the stance (footholds,
//! joint angles, its force plan) and the task's plan (a climb's postures, force plans
//! and gait schedule). One setup feeds any number of runs.

use crate::loaded::Loaded;
use crate::stance::{plan_stance, StancePlan};
use crate::tasks::TaskPlan;
use crate::SimError;
use robots::RobotModel;
use std::path::Path;
use worlds::{Scenario, World};

#[derive(Debug, Clone)]
pub struct Setup {
    pub scenario: Scenario,
    pub robot: RobotModel,
    pub world: World,
    pub stance: StancePlan,
    pub task: TaskPlan,
    /// Per `RobotModel::grippers`: its shear adhesion's GP, fitted to its dataset (none
    /// in a world without holds: nothing to grasp).
    pub grippers: Vec<planners::grasp::ShearGp>,
}

impl Setup {
    /// Loads a scenario file with its robot and world, and plans it.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, SimError> {
        Self::plan(Loaded::load(path)?)
    }

    pub fn from_scenario(scenario: Scenario) -> Result<Self, SimError> {
        Self::plan(Loaded::from_scenario(scenario)?)
    }

    /// The stance, then the task's plan from it.
    pub fn plan(loaded: Loaded) -> Result<Self, SimError> {
        let Loaded { scenario, robot, world } = loaded;
        let grippers = crate::grasp::fit_grippers(&robot, &world)?;
        let stance = plan_stance(&robot, &world, &scenario, &grippers)?;
        let task = TaskPlan::new(&robot, &world, &scenario, &stance, &grippers)?;
        Ok(Setup { scenario, robot, world, stance, task, grippers })
    }

    /// What it was planned from, to vary and plan again.
    pub fn loaded(&self) -> Loaded {
        Loaded { scenario: self.scenario.clone(), robot: self.robot.clone(), world: self.world.clone() }
    }
}
