//! A climb's plan, made before it starts: the scenario's stance, then the posture plan
//! (section 5.1.3), the force plan of every critical instant (section 5.1.4) and the
//! gait's schedule that executes them.

use crate::stance::StancePlan;
use crate::SimError;
use nalgebra::{Isometry3, Translation3, UnitQuaternion};
use planners::control::gait::{self, GaitSettings, Schedule};
use planners::posture::{hold_regions, wall_regions, PosturePlan, PostureProblem, PostureSettings};
use planners::grasp::ShearGp;
use robots::RobotModel;
use worlds::{ClimbTask, Scenario, World};

/// How long the climber holds still before its first move, s after the stance settles.
pub const HOLD_BEFORE: f64 = 0.5;
/// And after its last, s.
pub const HOLD_AFTER: f64 = 1.0;

/// Everything planned for a climb before it starts.
#[derive(Debug, Clone)]
pub struct ClimbPlan {
    pub task: ClimbTask,
    pub posture_settings: PostureSettings,
    pub gait: GaitSettings,
    pub order: Vec<usize>,
    pub plan: PosturePlan,
    pub schedule: Schedule,
    /// Whether it climbs from hold to hold (its grippers squared, grasping).
    pub on_holds: bool,
}

fn settings<T: serde::de::DeserializeOwned>(scenario: &Scenario, field: &str, table: &toml::Table) -> Result<T, SimError> {
    toml::Value::Table(table.clone()).try_into().map_err(|e: toml::de::Error| SimError::field(scenario, field, e.message()))
}

/// The most rounds a posture plan may have (each adds its variables and a round of gait).
pub const MAX_ROUNDS: usize = 200;

/// The gait's durations and distances are usable: the field at fault and why, if not.
fn check_gait(g: &GaitSettings) -> Result<(), (&'static str, String)> {
    for (field, v) in [("unload", g.unload), ("lift", g.lift), ("swing", g.swing), ("place", g.place), ("load", g.load), ("push", g.push), ("settle", g.settle), ("release", g.release), ("grasp", g.grasp)] {
        if !(v > 0.0 && v <= 60.0) {
            return Err((field, format!("{v}: a phase lasts more than 0 and at most 60 s")));
        }
    }
    if !(g.lift_height > 0.0 && g.lift_height < 0.5) {
        return Err(("lift_height", format!("{}: must be in (0, 0.5) m", g.lift_height)));
    }
    if !(g.place_depth >= 0.0 && g.place_depth < 0.05) {
        return Err(("place_depth", format!("{}: must be in [0, 0.05) m", g.place_depth)));
    }
    if !(g.admittance >= 0.0 && g.admittance.is_finite()) {
        return Err(("admittance", format!("{}: a damping must be >= 0 N·s/m (0: off)", g.admittance)));
    }
    if !(g.admittance_limit > 0.0 && g.admittance_limit <= 0.05) {
        return Err(("admittance_limit", format!("{}: must be in (0, 0.05] m", g.admittance_limit)));
    }
    for (field, v) in [("imu_kp", g.imu_kp), ("imu_ki", g.imu_ki)] {
        if !(v >= 0.0 && v.is_finite()) {
            return Err((field, format!("{v}: a gain must be >= 0")));
        }
    }
    Ok(())
}

/// The posture planner's problem and settings for `task` from the stance.
/// On holds, `grippers` (the robot's grippers' GPs) give what each gripper may count on
/// at each hold.
pub fn posture_problem(robot: &RobotModel, world: &World, scenario: &Scenario, task: &ClimbTask, stance: &StancePlan, grippers: &[ShearGp]) -> Result<(PostureProblem, PostureSettings, GaitSettings, Vec<usize>), SimError> {
    let err = |field: &str, message: String| SimError::field(scenario, field, message);
    let posture_settings: PostureSettings = settings(scenario, "task.posture", &task.posture)?;
    let gait: GaitSettings = settings(scenario, "task.gait", &task.gait)?;
    if posture_settings.rounds == 0 {
        return Err(err("task.posture.rounds", "must be at least 1".into()));
    }
    if posture_settings.rounds > MAX_ROUNDS {
        return Err(err("task.posture.rounds", format!("{} rounds is more than the {MAX_ROUNDS} a plan may have", posture_settings.rounds)));
    }
    check_gait(&gait).map_err(|(field, message)| err(&format!("task.gait.{field}"), message))?;
    for (field, v, what) in [("hold_margin", posture_settings.hold_margin, "a margin, m"), ("w_goal_body", posture_settings.w_goal_body, "a weight")] {
        if !(v >= 0.0 && v.is_finite()) {
            return Err(err(&format!("task.posture.{field}"), format!("{v}: {what} must be >= 0")));
        }
    }
    let legs: Vec<&str> = robot.legs.iter().map(|l| l.name.as_str()).collect();
    let mut order = Vec::new();
    for name in &task.order {
        let i = legs.iter().position(|l| l == name).ok_or_else(|| err("task.order", format!("{} has no leg `{name}`; its legs are {legs:?}", robot.name)))?;
        if order.contains(&i) {
            return Err(err("task.order", format!("leg `{name}` is listed twice")));
        }
        order.push(i);
    }
    let start = stance.posture(world);
    if start.contacts.len() != order.len() || start.contacts.iter().any(|c| !order.contains(&c.leg)) {
        return Err(err("task.order", "must list exactly the legs with a foothold in [stance.feet]".into()));
    }
    let nominal = start.contacts.iter().map(|c| start.body.inverse() * c.point).collect();
    // A stance on holds climbs from hold to hold; else on the walls' faces.
    let on_holds = stance.footholds.iter().flatten().any(|f| f.hold.is_some());
    // Up by `height` (world z): straight up between walls, up its face on a wall of
    // holds (a slab leans back); along the body's x by `goal_x`, turned by the yaw.
    let up = stance
        .footholds
        .iter()
        .flatten()
        .find_map(|f| f.hold)
        .and_then(|h| world.walls[world.wall_index(&world.holds[h].wall)?].face())
        .map_or(nalgebra::Vector3::z(), |face| face.v / face.v.z);
    let goal_body = Translation3::from(up * task.height)
        * start.body
        * Isometry3::from_parts(Translation3::new(task.goal_x, 0.0, 0.0), UnitQuaternion::from_euler_angles(0.0, 0.0, task.goal_yaw_deg.to_radians()));
    let (regions, holds) = if on_holds {
        if let Some((li, _)) = stance.footholds.iter().enumerate().find(|(_, f)| f.as_ref().is_some_and(|f| f.hold.is_none())) {
            return Err(err(&format!("stance.feet.{}", robot.legs[li].name), "a climb on holds starts with every foot on a hold".into()));
        }
        let r = hold_regions(world, posture_settings.hold_margin);
        let n = r.len();
        (r, (0..n).collect())
    } else {
        (wall_regions(world, posture_settings.margin), Vec::new())
    };
    let grips = if on_holds {
        let needed = scenario.grasping.closing_time + planners::control::gait::FINGER_RAMP;
        if gait.grasp + 1e-9 < needed {
            return Err(err("task.gait.grasp", format!("{} s is shorter than the {needed} s a grasp takes: the finger's {} s to close and the {} s it must stay closed ([grasping] closing_time)", gait.grasp, planners::control::gait::FINGER_RAMP, scenario.grasping.closing_time)));
        }
        hold_grips(robot, world, scenario, stance, &start, &regions, grippers)
    } else {
        Vec::new()
    };
    Ok((PostureProblem { start, goal_body, nominal, regions, holds, grips }, posture_settings, gait, order))
}

/// Per hold region, per contact of `start`: `[adhesion, pull_off]` of the contact's
/// gripper there (none: zeros), the adhesion the cautious bound of its GP with the
/// gripper square to the hold (α = β = 0), turned about the hold's normal as it was on
/// its start hold (γ), λ the hold's friction.
fn hold_grips(robot: &RobotModel, world: &World, scenario: &Scenario, stance: &StancePlan, start: &planners::contact::Posture, regions: &[planners::posture::Region], grippers: &[ShearGp]) -> Vec<Vec<[f64; 2]>> {
    let names: Vec<&str> = world.holds.iter().map(|h| h.name.as_str()).collect();
    regions
        .iter()
        .map(|reg| {
            let hold = names.iter().position(|n| *n == reg.name);
            start
                .contacts
                .iter()
                .map(|c| {
                    let (Some(h), Some(k)) = (hold, robot.grippers.iter().position(|g| g.leg == c.leg)) else { return [0.0; 2] };
                    let (g, Some(gp)) = (&robot.grippers[k], grippers.get(k)) else { return [0.0; 2] };
                    let gamma = stance.footholds[c.leg].as_ref().and_then(|f| {
                        let rotation = stance.body_pose.rotation * robot.legs[c.leg].kinematics.frames(&f.q_touch).foot_link.rotation;
                        planners::grasp::state::gripper_state(g, &rotation, world, f.hold?)
                    });
                    let state = [0.0, 0.0, gamma.map_or(0.0, |s| s[2]), world.holds[h].mu];
                    [gp.cautious(&state, scenario.grasping.caution), g.pull_off]
                })
                .collect()
        })
        .collect()
}

/// Plans the climb of `task` from the stance: postures, then the force plan of every
/// critical instant and the gait's schedule.
pub fn plan_climb(robot: &RobotModel, world: &World, scenario: &Scenario, task: &ClimbTask, stance: &StancePlan, grippers: &[ShearGp]) -> Result<ClimbPlan, SimError> {
    let err = |field: &str, message: String| SimError::field(scenario, field, message);
    let (problem, posture_settings, gait, order) = posture_problem(robot, world, scenario, task, stance, grippers)?;
    // On holds, every contact's inverse kinematics squares its gripper (the grasps'
    // states as their adhesion was planned).
    let squared;
    let robot = if problem.holds.is_empty() {
        robot
    } else {
        squared = robot.squaring_grippers();
        &squared
    };
    let plan = problem.solve(&posture_settings).map_err(|e| err("task", e.to_string()))?;
    let force = crate::stance::force_settings(scenario.stance.force_plan.as_ref(), scenario.physics.gravity);
    let schedule = gait::schedule(robot, &plan, &order, &force, &gait).map_err(|e| err("task", format!("force plan: {e}")))?;
    Ok(ClimbPlan { task: task.clone(), posture_settings, gait, order, plan, schedule, on_holds: !problem.holds.is_empty() })
}

impl ClimbPlan {
    /// Regions each leg uses over the plan (in order, without repeats), per robot leg.
    pub fn regions_used(&self, nlegs: usize, leg_of: &[usize]) -> Vec<Vec<String>> {
        let mut out = vec![Vec::new(); nlegs];
        for r in &self.plan.rounds {
            for (c, &reg) in r.regions.iter().enumerate() {
                let name = &self.plan.region_names[reg];
                let used: &mut Vec<String> = &mut out[leg_of[c]];
                if used.last() != Some(name) {
                    used.push(name.clone());
                }
            }
        }
        out
    }
}
