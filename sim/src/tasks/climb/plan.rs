//! A climb's plan, made before it starts: the scenario's stance, then the posture plan
//! (section 5.1.3), the force plan of every critical instant (section 5.1.4) and the
//! gait's schedule that executes them.

use crate::stance::StancePlan;
use crate::error::Infeasibility;
use crate::SimError;
use nalgebra::{Isometry3, Translation3, UnitQuaternion};
use planners::control::gait::{self, GaitSettings, Schedule};
use planners::posture::{ground_regions, hold_regions, wall_regions, LimbReach, PosturePlan, PostureProblem, PostureSettings};
use planners::reach::inner_box;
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
    /// How learned strategies made the posture plan, if the scenario names them.
    pub learned: Option<LearnedUsage>,
    /// The least adhesion a hold had to offer a gripper, N, and the holds near a
    /// gripper's path it was left without for want of it.
    pub min_adhesion: f64,
    pub weak_holds: Vec<WeakHold>,
    /// The transition from the ground before the climb (`[task.transition]`): its plan
    /// and schedule come first in `schedule`.
    pub transition: Option<Box<super::transition::TransitionStage>>,
    /// What the coupled planner did, if it made the postures (`[task.coupled]`).
    pub coupled: Option<super::coupled::CoupledReport>,
}

/// A hold the posture planner kept a gripper off: what its GP's cautious bound offers
/// there, N, below [`ClimbPlan::min_adhesion`].
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct WeakHold {
    pub leg: String,
    pub hold: String,
    pub adhesion: f64,
}

/// How a posture plan came from learned strategies.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct LearnedUsage {
    /// Strategies proposed and how many were feasible here.
    pub tried: usize,
    pub feasible: usize,
    /// None was: the exact branch-and-bound made it.
    pub exact: bool,
    /// ReDUCE's cluster program made it (not the nearest strategies).
    pub reduce: bool,
    /// Whether the whole program's relaxation was asked for the plan's bound
    /// (`[task.posture] relaxation_bound`; ReDUCE always asks). Asked and the bound still
    /// −∞: the relaxation did not solve.
    pub relaxation_bound: bool,
    /// The learned metric's weight on each of θ's components, spread-scaled (`None`: by
    /// the spread alone, or ReDUCE).
    pub weights: Option<Vec<f64>>,
}

fn settings<T: serde::de::DeserializeOwned>(scenario: &Scenario, field: &str, table: &toml::Table) -> Result<T, SimError> {
    toml::Value::Table(table.clone()).try_into().map_err(|e: toml::de::Error| SimError::field(scenario, field, e.message()))
}

/// How many times a plan whose schedule a limb cannot reach is made again, its box
/// shrunk by [`REACH_SHRINK`] each time.
pub const REACH_RETRIES: usize = 4;
pub const REACH_SHRINK: f64 = 0.01;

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
    let mut table = task.posture.clone();
    table.remove("strategies");
    table.remove("neighbours");
    table.remove("relaxation_bound");
    table.remove("learner");
    table.remove("metric");
    let min_adhesion = table.remove("min_adhesion");
    let posture_settings: PostureSettings = settings(scenario, "task.posture", &table)?;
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
    if let Some(k) = posture_settings.segment_rounds {
        if k == 0 || k > posture_settings.rounds {
            return Err(err("task.posture.segment_rounds", format!("{k}: a segment has 1 to `rounds` ({}) rounds", posture_settings.rounds)));
        }
        if task.posture.contains_key("strategies") {
            return Err(err("task.posture.segment_rounds", "learned strategies ([task.posture] strategies) plan the whole climb in one program: drop one of the two".into()));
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
    // Each foot's workspace ball is about its place in the start posture, or in the goal
    // posture when the task gives one (its footholds are then the feet's goals).
    let goal_posture = match &task.goal {
        Some(g) => {
            let end = super::transition::posture_stance(robot, world, scenario, g, "task.goal.")?.posture(world);
            if end.contacts.iter().map(|c| c.leg).ne(start.contacts.iter().map(|c| c.leg)) {
                return Err(err("task.goal.feet", "must place exactly the legs with a foothold in [stance.feet]".into()));
            }
            Some(end)
        }
        None => None,
    };
    let nominal: Vec<_> = match &goal_posture {
        Some(end) => end.contacts.iter().map(|c| end.body.inverse() * c.point).collect(),
        None => start.contacts.iter().map(|c| start.body.inverse() * c.point).collect(),
    };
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
    let goal_body = match &goal_posture {
        Some(end) => end.body,
        None => Translation3::from(up * task.height) * start.body * Isometry3::from_parts(Translation3::new(task.goal_x, 0.0, 0.0), UnitQuaternion::from_euler_angles(0.0, 0.0, task.goal_yaw_deg.to_radians())),
    };
    let (regions, holds) = if on_holds {
        if let Some((li, _)) = stance.footholds.iter().enumerate().find(|(_, f)| f.as_ref().is_some_and(|f| f.hold.is_none())) {
            return Err(err(&format!("stance.feet.{}", robot.legs[li].name), "a climb on holds starts with every foot on a hold".into()));
        }
        let r = hold_regions(world, posture_settings.hold_margin);
        let n = r.len();
        (r, (0..n).collect())
    } else {
        // A robot that starts with a foot on the ground walks: it may also stand on the
        // faces turned up (the ground, treads, box tops).
        let mut r = wall_regions(world, posture_settings.margin);
        if start.contacts.iter().any(|c| c.normal.z > 0.5) {
            r.extend(ground_regions(world, posture_settings.margin));
        }
        (r, Vec::new())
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
    let min_adhesion = match min_adhesion {
        None if grips.is_empty() => 0.0,
        None => least_adhesion(robot, scenario, start.contacts.len()),
        Some(v) => match v.as_float().or_else(|| v.as_integer().map(|i| i as f64)) {
            Some(x) if x >= 0.0 && x.is_finite() => x,
            _ => return Err(err("task.posture.min_adhesion", format!("{v}: the least adhesion a hold must offer, N (>= 0; 0: every hold)"))),
        },
    };
    let reach = if posture_settings.reach.enabled { limb_reach(robot, scenario, &start, &goal_body, &nominal, &order, !holds.is_empty(), &posture_settings)? } else { Vec::new() };
    Ok((PostureProblem { start, goal_body, nominal, regions, holds, grips, min_adhesion, reach }, posture_settings, gait, order))
}

/// The default least adhesion a hold must offer a gripper: its share of the robot's
/// weight when the others hold it while one limb moves, `m g / (n − 1)` N (n contacts).
/// A grasp also holds by friction on what it presses (eq 3.2), so a hold below it may
/// still carry an instant; one below it is one the plan should not have to count on.
fn least_adhesion(robot: &RobotModel, scenario: &Scenario, contacts: usize) -> f64 {
    robot.total_mass * scenario.physics.gravity / contacts.saturating_sub(1).max(1) as f64
}

/// Each contact limb's reachable box about its place in the start posture (its grippers
/// squared to their holds on holds, as the gait reaches them), and its swing's lift.
fn limb_reach(
    robot: &RobotModel,
    scenario: &Scenario,
    start: &planners::contact::Posture,
    goal: &Isometry3<f64>,
    nominal: &[nalgebra::Point3<f64>],
    order: &[usize],
    on_holds: bool,
    posture: &PostureSettings,
) -> Result<Vec<LimbReach>, SimError> {
    let s = &posture.reach;
    let err = |field: &str, message: String| SimError::field(scenario, field, message);
    let extent = s.extent.unwrap_or(posture.workspace_radius + s.clearance + s.margin);
    for (field, v) in [("step", s.step), ("extent", extent), ("margin", s.margin), ("clearance", s.clearance)] {
        if !(v >= 0.0 && v < 1.0) || (field == "step" && v == 0.0) {
            return Err(err(&format!("task.posture.reach.{field}"), format!("{v}: must be in {} 1) m", if field == "step" { "(0," } else { "[0," })));
        }
    }
    if !(2..=50).contains(&s.grid) {
        return Err(err("task.posture.reach.grid", format!("{}: must be 2 to 50 points a side", s.grid)));
    }
    let squared;
    let robot = if on_holds {
        squared = robot.squaring_grippers();
        &squared
    } else {
        robot
    };
    start
        .contacts
        .iter()
        .zip(nominal)
        .map(|(c, v)| {
            let leg = &robot.legs[c.leg];
            let toward = start.body.rotation.inverse() * -c.normal;
            // The climb moves a foot through the body the way the body goes.
            let along = start.body.rotation.inverse() * (goal.translation.vector - start.body.translation.vector);
            let bounds =
                inner_box(&leg.kinematics, v, &toward, &along, extent, s).ok_or_else(|| err(&format!("stance.feet.{}", leg.name), "the start foothold is out of the leg's reach".to_string()))?;
            let share = order.iter().position(|&l| l == c.leg).unwrap_or(0) as f64 / order.len() as f64;
            Ok(LimbReach { bounds, lift: c.normal * s.clearance, share })
        })
        .collect()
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
                    let (Some(h), Some(k)) = (hold, robot.grippers.iter().position(|g| g.leg == c.leg)) else {
                        return [0.0; 2];
                    };
                    let (g, Some(gp)) = (&robot.grippers[k], grippers.get(k)) else {
                        return [0.0; 2];
                    };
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
    // Starting on the ground: the transition first; the climb starts where it ends.
    let stage = match &task.transition {
        Some(t) => {
            let gait: GaitSettings = settings(scenario, "task.gait", &task.gait)?;
            check_gait(&gait).map_err(|(field, message)| err(&format!("task.gait.{field}"), message))?;
            let force = crate::stance::force_settings(scenario.stance.force_plan.as_ref(), scenario.physics.gravity);
            Some(Box::new(super::transition::plan_transition(robot, world, scenario, t, stance, &force, &gait)?))
        }
        None => None,
    };
    let stance = stage.as_ref().map_or(stance, |s| &s.goal);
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
    let force = crate::stance::force_settings(scenario.stance.force_plan.as_ref(), scenario.physics.gravity);
    let infeasible = |reason, message: String| SimError::Infeasible { path: scenario.path.clone(), reason, message };
    let learned = learned(robot, world, scenario, task, &problem, &posture_settings)?;
    let fitted = learned.as_ref().filter(|l| (l.learner, l.metric) == (Learner::Knn, KnnMetric::Learned)).map(|l| planners::strategies::metric::fitted(&l.dataset, &planners::strategies::metric::MetricSettings { neighbours: l.neighbours, ..Default::default() }));
    let knn = learned.as_ref().map(|l| match &fitted {
        Some(m) => planners::strategies::Knn::with_scale(&l.dataset, m.scale.clone()),
        None => planners::strategies::Knn::new(&l.dataset),
    });
    let reduce = match &learned {
        Some(l) if l.learner == Learner::Reduce => Some(planners::strategies::reduce::Reduce::fitted(&l.dataset, &Default::default()).map_err(|e| err("task.posture.strategies", e.to_string()))?),
        _ => None,
    };
    let mut coupled = super::coupled::coupled_problem(robot, scenario, task, &problem, &posture_settings, &order)?;
    if coupled.is_some() && learned.is_some() {
        return Err(err("task.coupled", "the coupled planner and learned strategies ([task.posture] strategies) both make the postures: drop one of the two".into()));
    }
    // The coupled planner's report and P1's solution, and a plan P2 projected to run next.
    let mut coupled_state: Option<(super::coupled::CoupledReport, planners::coupled::CoupledPlan)> = None;
    let mut projected: Option<PosturePlan> = None;
    // Every plan returned is executable: a schedule whose inverse kinematics fails
    // (the boxes are an inner approximation up to the linearised rotation and the
    // deflections) is planned again with that limb's box shrunk, a few times.
    let mut problem = problem;
    let mut attempt = 0;
    let mut usage = None;
    let (plan, schedule) = loop {
        let solved = match (projected.take(), &coupled, &learned, &knn) {
            (Some(plan), ..) => Ok(plan),
            (None, Some(c), ..) => super::coupled::solve(c, robot, &posture_settings, scenario.physics.gravity).map(|(plan, report, p1)| {
                coupled_state = Some((report, p1));
                plan
            }),
            (None, None, Some(l), Some(_)) if reduce.is_some() => planners::strategies::reduce::plan(&problem, &posture_settings, reduce.as_ref().expect("fitted"), &l.theta, true).map(|lp| {
                usage = Some(LearnedUsage { tried: lp.tried, feasible: lp.feasible, exact: lp.exact, reduce: true, relaxation_bound: true, weights: None });
                lp.plan
            }),
            (None, None, Some(l), Some(knn)) => planners::strategies::plan(&problem, &posture_settings, knn, &l.theta, &planners::strategies::KnnSettings { neighbours: l.neighbours, bound: l.relaxation_bound, fallback: true }).map(|lp| {
                usage = Some(LearnedUsage { tried: lp.tried, feasible: lp.feasible, exact: lp.exact, reduce: false, relaxation_bound: l.relaxation_bound, weights: fitted.as_ref().map(|m| m.weights.clone()) });
                lp.plan
            }),
            _ => exact(&problem, &posture_settings),
        };
        let plan = match solved {
            Ok(plan) => plan,
            Err(e) if e.is_posture_infeasible() && coupled.is_some() => {
                return Err(infeasible(Infeasibility::Force, format!("no coupled plan (P1, section 5.2): no postures within the step bounds and workspaces whose instants' forces fit the friction cones and the envelope: {e}")));
            }
            Err(e @ planners::PlannerError::Projection(_)) => return Err(infeasible(Infeasibility::Force, e.to_string())),
            Err(planners::PlannerError::NoFoothold { round, leg, region, mu, tracking }) => {
                return Err(infeasible(
                    Infeasibility::Force,
                    format!("round {round}: leg {}'s only region within its steps, {region}, has μ {mu}: too slick to hold the {tracking} N kept for force tracking ([stance.force_plan] tracking) at the most normal force of the envelope ([task.coupled] max_normal)", robot.legs[leg].name),
                ))
            }
            Err(e) if e.is_posture_infeasible() => {
                // With the boxes, which round and limb the plan without them leaves its box at.
                let why = if problem.reach.is_empty() { None } else { outside_reach(robot, &problem, &posture_settings) };
                let message = why.unwrap_or_else(|| format!("no posture plan exists within the step bounds and workspaces: {e}"));
                return Err(infeasible(Infeasibility::Kinematics, message));
            }
            Err(e) => return Err(err("task", e.to_string())),
        };
        match gait::schedule(robot, &plan, &order, &force, &gait) {
            Ok(schedule) => break (plan, schedule),
            Err(e) => match e.unreachable_limb() {
                Some(limb) if !problem.reach.is_empty() && attempt < REACH_RETRIES => {
                    let c = problem.start.contacts.iter().position(|c| robot.legs[c.leg].name == limb);
                    let Some(c) = c else {
                        return Err(err("task", format!("force plan: {e}")));
                    };
                    let keep = problem.nominal[c];
                    problem.reach[c].bounds = problem.reach[c].bounds.shrunk(REACH_SHRINK, &keep);
                    if let Some(cp) = coupled.as_mut() {
                        cp.problem.posture.reach = problem.reach.clone();
                    }
                    attempt += 1;
                }
                Some(_) => return Err(infeasible(Infeasibility::Kinematics, e.to_string())),
                // P1's postures have an instant without forces: P2 failed to project;
                // fall back to P by sequential convex programming (once).
                None if e.is_force_infeasible() && coupled_state.as_ref().is_some_and(|(r, _)| r.projection_failure.is_none()) => {
                    let (report, p1) = coupled_state.as_mut().expect("checked");
                    let c = coupled.as_ref().expect("a coupled state has its problem");
                    match super::coupled::refine(c, robot, &posture_settings, p1, report, e.to_string(), scenario.physics.gravity) {
                        Ok(plan) => projected = Some(plan.plan),
                        Err(p) => return Err(infeasible(Infeasibility::Force, format!("coupled plan: P2 failed to project P1's plan ({e}), and the refinement of P found none ({p})"))),
                    }
                }
                None if e.is_force_infeasible() => return Err(infeasible(Infeasibility::Force, format!("{e}{}", holds_at(robot, &plan, &e)))),
                None => return Err(err("task", format!("force plan: {e}"))),
            },
        }
    };
    let weak_holds = problem
        .weak_holds(&posture_settings)
        .into_iter()
        .map(|(c, r)| WeakHold { leg: robot.legs[problem.start.contacts[c].leg].name.clone(), hold: problem.regions[r].name.clone(), adhesion: problem.grips[r][c][0] })
        .collect();
    let schedule = match &stage {
        Some(s) => super::transition::join(&s.schedule, &schedule, gait.push),
        None => schedule,
    };
    Ok(ClimbPlan {
        task: task.clone(),
        posture_settings,
        gait,
        order,
        plan,
        schedule,
        on_holds: !problem.holds.is_empty(),
        learned: usage,
        min_adhesion: problem.min_adhesion,
        weak_holds,
        transition: stage,
        coupled: coupled_state.map(|(r, _)| r),
    })
}

/// Where the grippers hold at the round an instant's error names, on holds (`""` else):
/// the holds a force plan could not be made on.
fn holds_at(robot: &RobotModel, plan: &PosturePlan, e: &planners::PlannerError) -> String {
    let planners::PlannerError::Instant { round, .. } = e else { return String::new() };
    let Some(r) = plan.rounds.get(*round) else { return String::new() };
    if plan.grips.is_empty() {
        return String::new();
    }
    let on: Vec<String> = plan.legs.iter().zip(&r.regions).map(|(&l, &k)| format!("{} {} (μ {})", robot.legs[l].name, plan.region_names[k], plan.region_data[k].mu)).collect();
    format!("; the holds of round {round}: {}", on.join(", "))
}

/// The posture plan by the exact branch-and-bound: in one program, or in segments of
/// `segment_rounds` rounds ([`planners::horizon`]).
pub fn exact(problem: &PostureProblem, settings: &PostureSettings) -> Result<PosturePlan, planners::PlannerError> {
    match settings.segment_rounds {
        Some(k) if k < settings.rounds => planners::horizon::solve_in_segments(problem, settings, k, |p, s| p.solve(s)),
        _ => problem.solve(settings),
    }
}

/// Learned integer strategies a climb's posture plan is made from (`[task.posture]
/// strategies`: a dataset of `chimney posture-data`, relative to the scenario;
/// `neighbours`: how many of the nearest problems propose theirs, default 10;
/// `relaxation_bound`: whether the whole program's relaxation bounds the plan's gap,
/// default true (false: faster, the gap unknown; see
/// [`planners::strategies::KnnSettings::bound`]); `learner`: `"knn"`, the default, or
/// `"reduce"`; `metric`: how the nearest are measured, `"learned"`, the default, or
/// `"spread"`).
#[derive(Debug, Clone)]
pub struct Learned {
    pub dataset: planners::strategies::Dataset,
    pub neighbours: usize,
    pub relaxation_bound: bool,
    pub learner: Learner,
    pub metric: KnnMetric,
    pub theta: Vec<f64>,
}

/// How the nearest problems are measured in θ.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum KnnMetric {
    /// Each component scaled by its spread and a weight fitted to the dataset by
    /// leave-one-out ([`planners::strategies::metric`]; ~0.3 s on the step climb's 600
    /// problems, once a process: a sweep's points share it).
    Learned,
    /// Each component scaled by its spread alone (section 7.2.2.2's Euclidean distance).
    Spread,
}

/// Which learned model proposes the regions.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Learner {
    /// The K nearest problems' strategies, each a convex program
    /// ([`planners::strategies::plan`]).
    Knn,
    /// ReDUCE: a random forest points the problem to a cluster of strategies, whose
    /// reduced program is solved ([`planners::strategies::reduce`]).
    Reduce,
}

/// The scenario's learned strategies, read and checked against its problem.
pub fn learned(robot: &RobotModel, world: &World, scenario: &Scenario, task: &ClimbTask, problem: &PostureProblem, settings: &PostureSettings) -> Result<Option<Learned>, SimError> {
    let Some(v) = task.posture.get("strategies") else {
        for field in ["learner", "neighbours", "relaxation_bound", "metric"] {
            if task.posture.contains_key(field) {
                return Err(SimError::field(scenario, &format!("task.posture.{field}"), "is for learned strategies: name their dataset too ([task.posture] strategies = \"…jsonl\")"));
            }
        }
        return Ok(None);
    };
    let field = "task.posture.strategies";
    let Some(file) = v.as_str() else { return Err(SimError::field(scenario, field, "a dataset's path (JSON lines of `chimney posture-data`)")) };
    let neighbours = match task.posture.get("neighbours") {
        None => 10,
        Some(toml::Value::Integer(k)) if (1..=1000).contains(k) => *k as usize,
        Some(other) => return Err(SimError::field(scenario, "task.posture.neighbours", format!("{other}: a count from 1 to 1000"))),
    };
    let relaxation_bound = match task.posture.get("relaxation_bound") {
        None => true,
        Some(toml::Value::Boolean(b)) => *b,
        Some(other) => return Err(SimError::field(scenario, "task.posture.relaxation_bound", format!("{other}: true (the plan's gap stated against the relaxation's bound) or false (faster, the gap unknown)"))),
    };
    let learner = match task.posture.get("learner").map(|v| v.as_str()) {
        None | Some(Some("knn")) => Learner::Knn,
        Some(Some("reduce")) => Learner::Reduce,
        Some(_) => return Err(SimError::field(scenario, "task.posture.learner", format!("{}: \"knn\" (the nearest problems' strategies) or \"reduce\" (a random forest to a cluster's reduced program)", task.posture["learner"]))),
    };
    let metric = match task.posture.get("metric").map(|v| v.as_str()) {
        None | Some(Some("learned")) => KnnMetric::Learned,
        Some(Some("spread")) => KnnMetric::Spread,
        Some(_) => return Err(SimError::field(scenario, "task.posture.metric", format!("{}: \"learned\" (θ's components weighted as the dataset shows they bear on the strategy) or \"spread\" (each scaled by its spread alone)", task.posture["metric"]))),
    };
    let path = scenario.path.parent().unwrap_or(std::path::Path::new(".")).join(file);
    let dataset = planners::strategies::Dataset::read(&path).map_err(|e| SimError::field(scenario, field, e.to_string()))?;
    let (names, theta) = crate::posture_data::theta_of(world, task.height);
    dataset.check_fits(&robot.name, settings.rounds, problem.start.contacts.len(), &names).map_err(|e| SimError::field(scenario, field, e.to_string()))?;
    if learner == Learner::Reduce && task.posture.contains_key("relaxation_bound") {
        return Err(SimError::field(scenario, "task.posture.relaxation_bound", "is for the nearest strategies (learner = \"knn\"): ReDUCE proves its cluster's program and always states the gap against the relaxation"));
    }
    if learner == Learner::Reduce && task.posture.contains_key("metric") {
        return Err(SimError::field(scenario, "task.posture.metric", "is for the nearest strategies (learner = \"knn\"): ReDUCE's forest measures nothing"));
    }
    Ok(Some(Learned { dataset, neighbours, relaxation_bound, learner, metric, theta }))
}

/// Why no plan keeps the limbs in their boxes: the plan without them, and the first
/// round and limb of it outside its box (`None`: there is no plan without them either,
/// the boxes are not at fault).
fn outside_reach(robot: &RobotModel, problem: &PostureProblem, settings: &PostureSettings) -> Option<String> {
    let mut free = problem.clone();
    free.reach.clear();
    let plan = exact(&free, settings).ok()?;
    for (j, round) in plan.rounds.iter().enumerate().skip(1) {
        let body = planners::posture::body_pose(round, &plan.start_rotation);
        for (c, foot) in round.feet.iter().enumerate() {
            let local = body.inverse() * nalgebra::Point3::from(*foot);
            let excess = problem.reach[c].bounds.excess(&local);
            if excess > 0.0 {
                let leg = &robot.legs[problem.start.contacts[c].leg].name;
                return Some(format!(
                    "round {j}, leg {leg}: no posture plan keeps every limb inside its reachable box ([task.posture.reach]) within the step bounds; without the boxes, its foothold at round {j} would be {:.1} mm outside its box (body frame {:.3?} m, box {:.3?}..{:.3?} m)",
                    excess * 1e3,
                    local.coords.as_slice(),
                    problem.reach[c].bounds.lo.as_slice(),
                    problem.reach[c].bounds.hi.as_slice()
                ));
            }
        }
    }
    Some("no posture plan keeps every limb inside its reachable box ([task.posture.reach]) within the step bounds (a plan without the boxes keeps its footholds inside them: its swings or the body between rounds leave them)".into())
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
