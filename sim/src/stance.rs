//! The initial stance: footholds on the walls or the ground from the scenario, and the
//! joint angles that put each foot on its foothold (touching) and pushed into its
//! surface (the goal).

use crate::SimError;
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use robots::RobotModel;
use worlds::{Scenario, SplitMix64, World};

/// One leg's foothold.
#[derive(Debug, Clone)]
pub struct Foothold {
    /// The wall it is on (index into `World::walls`); `None` on the ground or a hold.
    pub wall: Option<usize>,
    /// The hold it is on (index into `World::holds`).
    pub hold: Option<usize>,
    /// Contact point on the wall face or the ground, world frame, m.
    pub contact: Point3<f64>,
    /// Outward surface normal (toward the robot), world frame.
    pub normal: Vector3<f64>,
    /// Joint angles with the foot touching the wall, rad.
    pub q_touch: Vec<f64>,
    /// Joint angles with the foot commanded `push` into the wall, rad.
    pub q_push: Vec<f64>,
}

/// The stance a run starts from.
#[derive(Debug, Clone)]
pub struct StancePlan {
    pub body_pose: Isometry3<f64>,
    /// Per `RobotModel::legs`; `None` for a leg without a foothold (it rests at `Leg::rest`).
    pub footholds: Vec<Option<Foothold>>,
    /// Per `RobotModel::joints`: touching and pushed joint angles.
    pub q_touch: Vec<f64>,
    /// Goals that hold each leg still at `q_touch` against its own weight: where the push
    /// ramp starts, so that no foot sags off its foothold before the push builds up.
    pub q_hover: Vec<f64>,
    pub q_push: Vec<f64>,
    pub push: f64,
    /// The force plan the push follows, when the scenario asks for one.
    pub force_plan: Option<planners::force::ForcePlan>,
    /// Per `RobotModel::legs`: the shear its gripper may count on at its foothold (the
    /// cautious bound of its GP at the grasp's state, `[grasping] caution` σ below the
    /// mean), N; 0 for a foot, or a gripper off any hold.
    pub adhesion: Vec<f64>,
    /// Per `RobotModel::legs`: the pull its gripper holds off its hold
    /// (`robots::gripper::Gripper::pull_off`), N; 0 for a foot or a gripper off any hold.
    pub pull_off: Vec<f64>,
}

/// Footholds and joint angles for the scenario's stance; `grippers` are the robot's
/// grippers' GPs (none: no gripper counts on adhesion).
pub fn plan_stance(robot: &RobotModel, world: &World, scenario: &Scenario, grippers: &[planners::grasp::ShearGp]) -> Result<StancePlan, SimError> {
    let st = &scenario.stance;
    let err = |field: String, message: String| SimError::Stance { path: scenario.path.clone(), field, message };
    // On holds, every gripper's inverse kinematics squares it to its surface (the force
    // plan's commands too, so that the push does not turn a wrist off its grasp).
    let squared;
    let robot = if st.feet.values().any(|p| matches!(p.placement(), Ok(worlds::Placement::Hold { .. }))) && !robot.grippers.is_empty() {
        squared = robot.squaring_grippers();
        &squared
    } else {
        robot
    };
    for name in st.feet.keys() {
        if !robot.legs.iter().any(|l| &l.name == name) {
            let legs: Vec<_> = robot.legs.iter().map(|l| l.name.as_str()).collect();
            return Err(err(format!("stance.feet.{name}"), format!("{} has no leg `{name}`; its legs are {legs:?}", robot.name)));
        }
    }
    let mut rng = SplitMix64(scenario.seed);
    let jitter = Vector3::new(rng.symmetric(), rng.symmetric(), rng.symmetric()) * st.jitter;
    let body_pose = Isometry3::from_parts(
        Translation3::from(Vector3::from(st.body_position) + jitter),
        UnitQuaternion::from_euler_angles(st.body_roll_pitch_deg[0].to_radians(), st.body_roll_pitch_deg[1].to_radians(), st.body_yaw_deg.to_radians()),
    );
    let inv = body_pose.inverse();
    let mut footholds = Vec::new();
    let mut q_touch = vec![0.0; robot.joints.len()];
    let mut q_push = vec![0.0; robot.joints.len()];
    for leg in &robot.legs {
        let Some(place) = st.feet.get(&leg.name) else {
            for (&j, r) in leg.joints.iter().zip(&leg.rest) {
                q_touch[j] = *r;
                q_push[j] = *r;
            }
            footholds.push(None);
            continue;
        };
        let field = format!("stance.feet.{}", leg.name);
        let mut on_hold = None;
        let (wall, contact, normal) = match place.placement().expect("checked by Scenario::load") {
            worlds::Placement::Wall { wall: name, x, z } => {
                let wall = world.wall_index(name).expect("checked by Scenario::load_world");
                let face = world.walls[wall].face().expect("validated");
                let through = body_pose * Point3::new(x, 0.0, z);
                let across = body_pose.rotation * Vector3::y();
                let contact = face
                    .intersect_line(&through, &across)
                    .ok_or_else(|| err(field.clone(), format!("the body's y axis never meets wall `{name}`")))?;
                let (u, v, _) = face.coordinates(&contact);
                if !world.walls[wall].contains(&face, u, v) {
                    return Err(err(field.clone(), format!("foothold ({u:.3}, {v:.3}) m is off the face of wall `{name}`")));
                }
                (Some(wall), contact, face.normal)
            }
            worlds::Placement::Hold { hold } => {
                let hi = world.holds.iter().position(|h| h.name == hold).expect("checked by Scenario::load_world");
                let (corners, normal) = world.holds[hi].grasp_face(world).expect("validated");
                let middle = corners.iter().fold(Vector3::zeros(), |a, p| a + p.coords) / corners.len() as f64;
                on_hold = Some(hi);
                (None, Point3::from(middle), normal)
            }
            worlds::Placement::Ground { x, y } => {
                let ground = world.ground.as_ref().expect("checked by Scenario::load_world");
                let above = body_pose * Point3::new(x, y, 0.0);
                (None, Point3::new(above.x, above.y, ground.height), Vector3::z())
            }
        };
        // The foot touches from its centre toward the wall.
        let ik = |p: Point3<f64>| leg.kinematics.reach_in(&body_pose, &p, &-normal).map_err(|e| err(field.clone(), e.to_string()));
        let mut touch = ik(contact)?;
        let mut push = ik(contact - normal * st.push)?;
        // A gripper on a hold is placed square to it (its approach axis along the inward
        // normal, its wrist turned to it), to grasp; elsewhere it stands as a foot.
        if let Some(g) = robot.grippers.iter().find(|g| robot.legs[g.leg].name == leg.name).filter(|_| on_hold.is_some()) {
            let radius = leg.kinematics.foot_radius;
            let along = inv.rotation * -normal;
            // The squared reach the planners and the controller take (the solution nearest
            // the limb's reference), from the foot's.
            let square = |c: Point3<f64>, q: &[f64]| leg.kinematics.reach_square(&(inv * (c + normal * radius)), &g.approach, &along, Some(q)).map_err(|e| err(field.clone(), format!("placing the gripper square to its surface: {e}")));
            touch = square(contact, &touch)?;
            push = square(contact - normal * st.push, &touch)?;
        }
        for (k, &j) in leg.joints.iter().enumerate() {
            q_touch[j] = touch[k];
            q_push[j] = push[k];
        }
        footholds.push(Some(Foothold { wall, hold: on_hold, contact, normal, q_touch: touch, q_push: push }));
    }
    // The body's own joints held where robot.toml puts them.
    for &(j, angle) in &robot.body_joints {
        q_touch[j] = angle;
        q_push[j] = angle;
    }
    // Gravity compensation: k (goal − q) = −τ_g  =>  goal = q − τ_g / k (and the
    // joints turned to make up for the flexures' sag, with flexible links).
    let g_body = inv.rotation * Vector3::new(0.0, 0.0, -scenario.physics.gravity);
    let mut q_hover = q_touch.clone();
    for (li, leg) in robot.legs.iter().enumerate() {
        let goals = robot.holding_goals(li, &robot.leg_angles(li, &q_touch), &g_body);
        for (&j, g) in leg.joints.iter().zip(goals) {
            q_hover[j] = g;
        }
    }
    let mut adhesion = vec![0.0; robot.legs.len()];
    let mut pull_off = vec![0.0; robot.legs.len()];
    for (g, gp) in robot.grippers.iter().zip(grippers) {
        let Some(f) = footholds[g.leg].as_ref() else { continue };
        let Some(h) = f.hold else { continue };
        let leg = &robot.legs[g.leg];
        let rotation = body_pose.rotation * leg.kinematics.frames(&f.q_touch).foot_link.rotation;
        let state = planners::grasp::state::gripper_state(g, &rotation, world, h).expect("validated");
        adhesion[g.leg] = gp.cautious(&state, scenario.grasping.caution);
        pull_off[g.leg] = g.pull_off;
    }
    let mut plan = StancePlan { body_pose, footholds, q_touch, q_hover, q_push, push: st.push, force_plan: None, adhesion, pull_off };
    if let Some(spec) = &st.force_plan {
        let settings = force_settings(Some(spec), scenario.physics.gravity);
        let posture = plan.posture(world);
        // No forces within the torque limits and friction cones: a physical verdict (exit 1),
        // not bad input.
        let fp = planners::force::plan_forces(robot, &posture, &settings).map_err(|e| match e {
            planners::PlannerError::Infeasible { .. } => SimError::Infeasible { path: scenario.path.clone(), reason: crate::error::Infeasibility::Force, message: format!("stance.force_plan: {e}") },
            e => err("stance.force_plan".into(), e.to_string()),
        })?;
        for (ci, (c, cmd)) in posture.contacts.iter().zip(&fp.commanded).enumerate() {
            let leg = &robot.legs[c.leg];
            let toward = inv.rotation * -c.normal;
            let mut q = leg.kinematics.inverse_contact(cmd, &toward).map_err(|e| SimError::Infeasible { path: scenario.path.clone(), reason: crate::error::Infeasibility::Kinematics, message: format!("stance.force_plan: the planned push of leg {}: {e}", leg.name) })?;
            // Preloaded against the gear play (section 4.3): each goal half the play
            // further the way the servo must push (it delivers −τ), so that the loaded
            // play takes nothing off the planned torque; the hover goals too, so that
            // the push ramp loads the legs as it would without play (the brace's friction
            // forces depend on the path: without this, 4.5 % off the plan, with it 3.4 %).
            for k in 0..leg.joints.len() {
                let (j, tau) = (leg.joints[k], fp.torques[ci][k]);
                let pre = robot.joints[j].law.preload(tau);
                q[k] -= pre;
                plan.q_hover[j] -= pre;
                plan.q_push[j] = q[k];
            }
            if let Some(f) = plan.footholds[c.leg].as_mut() {
                f.q_push = q;
            }
        }
        plan.force_plan = Some(fp);
    }
    preload_body_joints(robot, world, scenario, &mut plan).map_err(|e| err("stance".into(), e.to_string()))?;
    Ok(plan)
}

/// The body's own joints preloaded by what they carry (`robots::body_joint`): the legs'
/// and body parts' weight while the feet only touch (the hover goals), and with the
/// planned forces on the feet, or without a force plan the compliance model's
/// equilibrium under the push (the pushed goals), so that each sits at its angle where
/// the planners, which hold it rigid, put it. A stance on fewer than three feet cannot
/// stand by itself (the hand holds it, as on a stand for outside clients): its body
/// joints carry the weights alone.
fn preload_body_joints(robot: &RobotModel, world: &World, scenario: &Scenario, plan: &mut StancePlan) -> Result<(), planners::PlannerError> {
    if robot.body_joints.is_empty() {
        return Ok(());
    }
    let g = scenario.physics.gravity;
    let posture = plan.posture(world);
    let (body, forces) = match &plan.force_plan {
        Some(fp) => (plan.body_pose, fp.forces.clone()),
        None if posture.contacts.len() < 3 => (plan.body_pose, vec![Vector3::zeros(); posture.contacts.len()]),
        None => {
            let inv = plan.body_pose.inverse();
            let commanded: Vec<Point3<f64>> = posture.contacts.iter().map(|c| inv * (c.point - c.normal * plan.push)).collect();
            let settled = posture.equilibrium(robot, &commanded, g)?;
            (settled.body, settled.forces)
        }
    };
    let inv = body.inverse();
    let g_body = inv.rotation * Vector3::new(0.0, 0.0, -g);
    let feet: Vec<_> = posture.contacts.iter().zip(&forces).map(|(c, f)| (c.leg, inv * c.point, inv.rotation * f)).collect();
    let pushed = robot.body_joint_loads(&plan.q_push, &feet, &g_body);
    let hovering = robot.body_joint_loads(&plan.q_touch, &[], &(plan.body_pose.inverse().rotation * Vector3::new(0.0, 0.0, -g)));
    for ((&(j, angle), q_push), q_hover) in robot.body_joints.iter().zip(pushed).zip(hovering) {
        let k = robot.joints[j].law.stiffness;
        plan.q_push[j] = angle - q_push / k;
        plan.q_hover[j] = angle - q_hover / k;
    }
    Ok(())
}

/// The force planner's settings from a scenario's `[stance.force_plan]` (its defaults
/// without one).
pub fn force_settings(spec: Option<&worlds::ForcePlanSpec>, gravity: f64) -> planners::force::ForceSettings {
    let d = planners::force::ForceSettings { gravity, ..Default::default() };
    match spec {
        Some(f) => planners::force::ForceSettings { s_mu: f.s_mu, weight: f.weight, relinearizations: f.relinearizations, min_normal: f.min_normal_force, tracking: f.tracking, ..d },
        None => d,
    }
}

impl StancePlan {
    /// The stance as the planners see it: body pose and the contacts, with the normal
    /// and μ of the world at each foothold.
    pub fn posture(&self, world: &World) -> planners::contact::Posture {
        let contacts = self
            .footholds
            .iter()
            .enumerate()
            .filter_map(|(leg, f)| {
                let f = f.as_ref()?;
                let mu = match (f.wall, f.hold) {
                    (Some(w), _) => world.wall_mu_at(w, &f.contact),
                    (None, Some(h)) => world.holds[h].mu,
                    (None, None) => world.ground.as_ref().map_or(0.0, |g| g.mu),
                };
                Some(planners::contact::Contact { leg, point: f.contact, normal: f.normal, mu, adhesion: self.adhesion.get(leg).copied().unwrap_or(0.0), pull_off: self.pull_off.get(leg).copied().unwrap_or(0.0) })
            })
            .collect();
        planners::contact::Posture { body: self.body_pose, contacts }
    }
}
