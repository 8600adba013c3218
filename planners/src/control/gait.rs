//! The climbing gait of dissertation section 5.1.4 as a timed schedule: between two
//! planned postures, one leg at a time unloads, lifts, swings to its next foothold,
//! places and pushes; then the body is pushed its share of the way up (1/6 per leg).
//!
//! Every phase ramps each foot's commanded contact point (world frame) and the body's
//! reference pose from one value to the next. The commands at the end of an unload and
//! of a push are those of the force plan of that critical instant
//! ([`crate::force::critical_instants`]): the feet are commanded to the planned
//! deflections, so compliance produces the planned forces.

use crate::contact::Posture;
use crate::force::{critical_instants, plan_forces, ForcePlan, ForceSettings};
use crate::posture::PosturePlan;
use crate::PlannerError;
use nalgebra::{Isometry3, Point3, Vector3};
use robots::RobotModel;

/// Durations of the gait's phases and the swing height.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GaitSettings {
    /// Shift the load off the leg, s.
    pub unload: f64,
    /// Lift the foot off the wall, s.
    pub lift: f64,
    /// Move it to the next foothold, clear of the wall, s.
    pub swing: f64,
    /// Put it on the wall, s.
    pub place: f64,
    /// Press it to its planned deflection, the body still, s.
    pub load: f64,
    /// Push it to its planned deflection while the body moves up its share, s.
    pub push: f64,
    /// Hold still after each push (the pushed instant's forces are measured at its end), s.
    pub settle: f64,
    /// How far the swinging foot clears the farther of its two surfaces, m.
    pub lift_height: f64,
    /// How far into the wall the foot is placed, m, so that it touches before it is
    /// loaded (compliance and the body estimate leave it a few mm off).
    pub place_depth: f64,
    /// Body posture regulator on the IMU orientation (section 5.1.5): proportional
    /// (1) and integral (1/s) gains; 0 and 0 turn it off.
    pub imu_kp: f64,
    pub imu_ki: f64,
    /// A gripper's release, its finger opening, after the unload, s.
    pub release: f64,
    /// Admittance on the wrists' force/torque sensors (eq 3.1, [`super::admittance`]):
    /// the damping `D_d`, N·s/m (0, the default: off), and the largest correction, m.
    pub admittance: f64,
    pub admittance_limit: f64,
    /// A gripper's grasp, its finger closing on the placed hold ([`FINGER_RAMP`]) and held
    /// closed before the load, s (at least the ramp plus the scenario's `[grasping]
    /// closing_time`).
    pub grasp: f64,
}

impl Default for GaitSettings {
    fn default() -> Self {
        GaitSettings { unload: 0.4, lift: 0.3, swing: 0.6, place: 0.3, load: 0.3, push: 0.5, settle: 0.2, lift_height: 0.05, place_depth: 0.004, imu_kp: 0.3, imu_ki: 1.0, release: 0.2, grasp: 0.5, admittance: 0.0, admittance_limit: 0.01 }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum PhaseKind {
    Unload,
    /// A gripper opens its finger (it lets go of its hold).
    Release,
    Lift,
    Swing,
    Place,
    /// A gripper closes its finger on the hold it was placed on.
    Grasp,
    Load,
    Push,
    Settle,
}

/// One ramp of the schedule.
#[derive(Debug, Clone)]
pub struct Phase {
    pub kind: PhaseKind,
    /// The round it moves toward (1-based) and the leg that moves (the first of its
    /// group).
    pub round: usize,
    pub leg: usize,
    /// The legs that move together in this phase: `[leg]` in the one-leg climbing gait,
    /// a group lifted at once in a transition ([`super::transition_gait`]).
    pub group: Vec<usize>,
    /// Start and end, s from the start of the climb.
    pub start: f64,
    pub end: f64,
    /// Body reference pose at the start and end.
    pub body: [Isometry3<f64>; 2],
    /// Per robot leg: commanded contact point (world) at the start and end.
    pub targets: Vec<[Point3<f64>; 2]>,
    /// Per robot leg: unit direction from the foot centre to its contact (world).
    pub toward: Vec<Vector3<f64>>,
    /// Per robot leg: the foothold it stands on (or last stood on), world.
    pub footholds: Vec<Point3<f64>>,
    /// Per robot leg: its joints' preload against the gear play at the start and end, rad
    /// (subtracted from the goals: half the play the way each servo pushes in the force
    /// plan of the instant the phase ramps to, as the stance's goals are; zero without
    /// backlash).
    pub preload: Vec<[Vec<f64>; 2]>,
    /// Whether the moving leg is off the wall (its weight is then compensated).
    pub airborne: bool,
    /// Per robot leg: whether its gripper is open (none: false).
    pub open: Vec<bool>,
    /// Per robot leg: the planned force of its surface on it at the start and end (the
    /// force plans of the instants the phase ramps between; zero off its surface), N.
    pub forces: Vec<[Vector3<f64>; 2]>,
    /// The critical instant reached at the end of this phase (index into `instants`).
    pub instant: Option<usize>,
}

/// A critical instant with its force plan.
#[derive(Debug, Clone)]
pub struct PlannedInstant {
    pub round: usize,
    pub label: String,
    pub posture: Posture,
    pub plan: ForcePlan,
}

/// The whole climb.
#[derive(Debug, Clone)]
pub struct Schedule {
    pub phases: Vec<Phase>,
    pub instants: Vec<PlannedInstant>,
    /// The start posture's force plan (the stance the climb starts from).
    pub start: ForcePlan,
    pub duration: f64,
    /// Wall time of all force plans, s.
    pub force_time: f64,
}

/// How long a gripper's finger takes to open or close at the start of its release or
/// grasp phase, s.
pub const FINGER_RAMP: f64 = 0.1;

/// The least clearance a swing may have over the farther of its two surfaces, m.
pub(crate) const MIN_CLEARANCE: f64 = 0.01;

fn lerp_pose(a: &Isometry3<f64>, b: &Isometry3<f64>, s: f64) -> Isometry3<f64> {
    let t = a.translation.vector.lerp(&b.translation.vector, s);
    Isometry3::from_parts(t.into(), a.rotation.slerp(&b.rotation, s))
}

impl Phase {
    /// Whether leg `li` is one of the phase's moving legs.
    pub fn moves(&self, li: usize) -> bool {
        self.group.contains(&li)
    }

    /// Body reference and per-leg targets at fraction `s` ∈ [0, 1] of the phase.
    pub fn at(&self, s: f64) -> (Isometry3<f64>, Vec<Point3<f64>>) {
        let body = lerp_pose(&self.body[0], &self.body[1], s);
        (body, self.targets.iter().map(|[a, b]| a + (b - a) * s).collect())
    }

    /// Leg `leg`'s preload at fraction `s` of the phase, rad per joint.
    pub fn preload_at(&self, leg: usize, s: f64) -> Vec<f64> {
        let [a, b] = &self.preload[leg];
        a.iter().zip(b).map(|(a, b)| a + (b - a) * s).collect()
    }
}

/// Preloads against the gear play (section 4.3) for the contact legs of `posture` under
/// force plan `fp`: each joint half its play the way its servo pushes (the servo
/// delivers `−τ`), into `into` (per robot leg).
pub(crate) fn preloads(robot: &RobotModel, posture: &Posture, fp: &ForcePlan, into: &mut [Vec<f64>]) {
    for (c, contact) in posture.contacts.iter().enumerate() {
        let leg = &robot.legs[contact.leg];
        into[contact.leg] = leg.joints.iter().enumerate().map(|(k, &j)| robot.joints[j].law.preload(fp.torques[c][k])).collect();
    }
}

/// Per robot leg, into `into`: the world point each contact foot of `posture` is
/// commanded to under force plan `fp` (others untouched).
pub(crate) fn commands_into(posture: &Posture, fp: &ForcePlan, into: &mut [Point3<f64>]) {
    for (c, contact) in posture.contacts.iter().enumerate() {
        into[contact.leg] = posture.body * fp.commanded[c];
    }
}

/// Per robot leg, into `into`: the planned force of `fp` on each contact foot of
/// `posture`, zero off its surface.
pub(crate) fn forces_into(posture: &Posture, fp: &ForcePlan, into: &mut [Vector3<f64>]) {
    into.fill(Vector3::zeros());
    for (c, contact) in posture.contacts.iter().enumerate() {
        into[contact.leg] = fp.forces[c];
    }
}

/// The schedule as it is built: where the body and every foot are commanded at the end
/// of the last phase, and which round and leg the next phases move.
pub(crate) struct Builder {
    pub(crate) t: f64,
    pub(crate) body: Isometry3<f64>,
    /// Per robot leg: commanded contact point, contact direction and foothold (world).
    pub(crate) targets: Vec<Point3<f64>>,
    pub(crate) toward: Vec<Vector3<f64>>,
    pub(crate) footholds: Vec<Point3<f64>>,
    /// Per robot leg: the preload at the end of the last phase, and the one the next
    /// phase ramps to.
    pub(crate) preload: Vec<Vec<f64>>,
    pub(crate) next_preload: Vec<Vec<f64>>,
    pub(crate) round: usize,
    pub(crate) leg: usize,
    /// The legs the next phases move (`None`: `[leg]`).
    pub(crate) group: Option<Vec<usize>>,
    pub(crate) open: Vec<bool>,
    /// Per robot leg: the planned force at the end of the last phase, and the one the
    /// next phase ramps to.
    pub(crate) forces: Vec<Vector3<f64>>,
    pub(crate) next_forces: Vec<Vector3<f64>>,
    pub(crate) phases: Vec<Phase>,
}

impl Builder {
    /// A schedule starting at `posture`, its feet commanded as force plan `start` has them.
    pub(crate) fn new(robot: &RobotModel, posture: &Posture, start: &ForcePlan) -> Builder {
        let nlegs = robot.legs.len();
        let zeros: Vec<Vec<f64>> = robot.legs.iter().map(|l| vec![0.0; l.joints.len()]).collect();
        let mut b = Builder {
            t: 0.0,
            body: posture.body,
            targets: vec![Point3::origin(); nlegs],
            toward: vec![Vector3::zeros(); nlegs],
            footholds: vec![Point3::origin(); nlegs],
            preload: zeros.clone(),
            next_preload: zeros,
            round: 0,
            leg: 0,
            group: None,
            open: vec![false; nlegs],
            forces: vec![Vector3::zeros(); nlegs],
            next_forces: vec![Vector3::zeros(); nlegs],
            phases: Vec::new(),
        };
        preloads(robot, posture, start, &mut b.next_preload);
        b.preload = b.next_preload.clone();
        for (c, contact) in posture.contacts.iter().enumerate() {
            b.targets[contact.leg] = posture.body * start.commanded[c];
            b.toward[contact.leg] = -contact.normal;
            b.footholds[contact.leg] = contact.point;
            b.forces[contact.leg] = start.forces[c];
        }
        b.next_forces = b.forces.clone();
        b
    }

    /// Appends a phase of `kind` lasting `dt` that ramps the body to `body` and the feet
    /// to `targets`; the moving leg is off its surface in the lift, swing and place.
    pub(crate) fn ramp(&mut self, kind: PhaseKind, dt: f64, body: Isometry3<f64>, targets: Vec<Point3<f64>>) {
        self.phases.push(Phase {
            kind,
            round: self.round,
            leg: self.leg,
            group: self.group.clone().unwrap_or_else(|| vec![self.leg]),
            start: self.t,
            end: self.t + dt,
            body: [self.body, body],
            targets: self.targets.iter().zip(&targets).map(|(a, b)| [*a, *b]).collect(),
            toward: self.toward.clone(),
            footholds: self.footholds.clone(),
            preload: self.preload.iter().zip(&self.next_preload).map(|(a, b)| [a.clone(), b.clone()]).collect(),
            airborne: matches!(kind, PhaseKind::Lift | PhaseKind::Swing | PhaseKind::Place | PhaseKind::Grasp),
            open: self.open.clone(),
            forces: self.forces.iter().zip(&self.next_forces).map(|(a, b)| [*a, *b]).collect(),
            instant: None,
        });
        self.t += dt;
        self.body = body;
        self.targets = targets;
        self.preload = self.next_preload.clone();
        self.forces = self.next_forces.clone();
    }

    /// Holds the body and ramps only the moving leg's target to `to`.
    pub(crate) fn move_leg(&mut self, kind: PhaseKind, dt: f64, to: Point3<f64>) {
        let mut targets = self.targets.clone();
        targets[self.leg] = to;
        self.ramp(kind, dt, self.body, targets);
    }

    /// The last phase ends at critical instant `instant`: its forces are measured then.
    pub(crate) fn ends_at(&mut self, instant: usize) {
        self.phases.last_mut().expect("a phase was added").instant = Some(instant);
    }
}

/// The schedule of a posture plan: force plans for every critical instant, then phases.
/// `order` lists the legs (robot leg indices) in the order they move each round.
pub fn schedule(robot: &RobotModel, plan: &PosturePlan, order: &[usize], force: &ForceSettings, gait: &GaitSettings) -> Result<Schedule, PlannerError> {
    let started = std::time::Instant::now();
    let start_posture = plan.posture(0);
    let start = plan_forces(robot, &start_posture, force).map_err(|e| PlannerError::Round { round: 0, message: format!("start posture: {e}") })?;
    let mut b = Builder::new(robot, &start_posture, &start);
    let grips = |c: &crate::contact::Contact| c.adhesion > 0.0 || c.pull_off > 0.0;
    let gripper = |leg: usize| robot.grippers.iter().any(|g| g.leg == leg);
    let mut instants = Vec::new();
    for round in 1..plan.rounds.len() {
        let (from, to) = (plan.posture(round - 1), plan.posture(round));
        let crit = critical_instants(robot, &from, &to, order).map_err(|message| PlannerError::Round { round, message })?;
        for (k, &leg) in order.iter().enumerate() {
            (b.round, b.leg) = (round, leg);
            let planned: Vec<ForcePlan> = crit[2 * k..2 * k + 2]
                .iter()
                .map(|i| plan_forces(robot, &i.posture, force).map_err(|e| PlannerError::Instant { round, label: i.label.clone(), source: Box::new(e) }))
                .collect::<Result<_, _>>()?;
            let a = from.contacts.iter().find(|c| c.leg == leg).expect("every leg is in both postures");
            let to_hold = to.contacts.iter().find(|c| c.leg == leg).expect("every leg is in both postures");
            // Unload: the others take the load (instant "lift"), the leg goes to touching.
            let mut ends = b.targets.clone();
            commands_into(&crit[2 * k].posture, &planned[0], &mut ends);
            ends[leg] = a.point;
            instants.push(PlannedInstant { round, label: crit[2 * k].label.clone(), posture: crit[2 * k].posture.clone(), plan: planned[0].clone() });
            preloads(robot, &crit[2 * k].posture, &planned[0], &mut b.next_preload);
            b.next_preload[leg].fill(0.0);
            forces_into(&crit[2 * k].posture, &planned[0], &mut b.next_forces);
            b.ramp(PhaseKind::Unload, gait.unload, crit[2 * k].posture.body, ends);
            // A gripper lets go of its hold before it lifts.
            if gripper(leg) && grips(a) {
                b.open[leg] = true;
                b.move_leg(PhaseKind::Release, gait.release, b.targets[leg]);
            }
            // Lift, swing, place, clear of the farther surface by lift_height, or by as
            // much of it as the leg reaches (down to MIN_CLEARANCE).
            // (Between surfaces turned more than 60° apart, from the ground onto a wall,
            // as the transition's gait swings: [`approach`].)
            let n = a.normal;
            let body = b.body;
            let reach = |p: &Point3<f64>, toward: &Vector3<f64>| robot.legs[leg].kinematics.reach_in(&body, p, toward).is_ok();
            let far = n.dot(&a.point.coords).max(n.dot(&to_hold.point.coords));
            let ups = |h: f64| (a.point + n * (far + h - n.dot(&a.point.coords)), to_hold.point + n * (far + h - n.dot(&to_hold.point.coords)));
            let (a_up, b_up) = if a.normal.dot(&to_hold.normal) < 0.5 {
                approach(robot, leg, &body, a, to_hold, gait)
            } else {
                let mut h = gait.lift_height;
                while h > MIN_CLEARANCE && !{
                    let (au, bu) = ups(h);
                    reach(&au, &-a.normal) && reach(&bu, &-a.normal) && reach(&bu, &-to_hold.normal)
                } {
                    h -= 0.0025;
                }
                ups(h.max(MIN_CLEARANCE))
            };
            // (The lift instant's forces are measured at the end of the lift.)
            b.move_leg(PhaseKind::Lift, gait.lift, a_up);
            b.ends_at(instants.len() - 1);
            b.move_leg(PhaseKind::Swing, gait.swing, b_up);
            b.toward[leg] = -to_hold.normal;
            b.footholds[leg] = to_hold.point;
            b.move_leg(PhaseKind::Place, gait.place, to_hold.point - to_hold.normal * gait.place_depth);
            // And grasps the next before it takes load (open for the swing even if the
            // hold it left was not grasped).
            if gripper(leg) && grips(to_hold) {
                b.open[leg] = false;
                b.move_leg(PhaseKind::Grasp, gait.grasp, b.targets[leg]);
            }
            // Load: the placed foot pressed to its planned deflection; then push: every
            // foot to its planned deflection as the body moves its share.
            let mut ends = b.targets.clone();
            commands_into(&crit[2 * k + 1].posture, &planned[1], &mut ends);
            // Pressed along the normal first, so that friction holds before the foot takes
            // its share of the weight (else it slides toward its command while light).
            let deflection = ends[leg] - to_hold.point;
            // The placed leg preloaded the way it is about to push, as the stance's legs
            // are before their push; the others as they push at the instant.
            preloads(robot, &crit[2 * k + 1].posture, &planned[1], &mut b.next_preload);
            b.move_leg(PhaseKind::Load, 0.5 * gait.load, to_hold.point + to_hold.normal * deflection.dot(&to_hold.normal).min(-gait.place_depth));
            forces_into(&crit[2 * k + 1].posture, &planned[1], &mut b.next_forces);
            b.move_leg(PhaseKind::Load, 0.5 * gait.load, ends[leg]);
            instants.push(PlannedInstant { round, label: crit[2 * k + 1].label.clone(), posture: crit[2 * k + 1].posture.clone(), plan: planned[1].clone() });
            b.ramp(PhaseKind::Push, gait.push, crit[2 * k + 1].posture.body, ends);
            b.move_leg(PhaseKind::Settle, gait.settle, b.targets[leg]);
            b.ends_at(instants.len() - 1);
        }
    }
    check_reach(robot, &b.phases)?;
    Ok(Schedule { phases: b.phases, instants, start, duration: b.t, force_time: started.elapsed().as_secs_f64() })
}

/// A swing's waypoints from contact `a` to contact `c` of `leg`, the body at `body`: the
/// foot lifted along `a`'s normal by `lift_height`, risen toward the height it will
/// approach `c` from (`c` lifted along its own normal) as far as the leg reaches, then
/// that approach point (`lift_height` shrunk, down to [`MIN_CLEARANCE`], while the leg
/// cannot reach them): `(risen, approach)`. A foot going from the ground to a wall clears
/// what stands between rather than cutting across it.
pub(crate) fn approach(robot: &RobotModel, leg: usize, body: &nalgebra::Isometry3<f64>, a: &crate::contact::Contact, c: &crate::contact::Contact, gait: &GaitSettings) -> (Point3<f64>, Point3<f64>) {
    let reach = |p: &Point3<f64>, toward: &Vector3<f64>| robot.legs[leg].kinematics.reach_in(body, p, toward).is_ok();
    // Risen a share λ of the way to the approach height, as much as it reaches.
    let points = |h: f64, lambda: f64| {
        let (a_up, c_up) = (a.point + a.normal * h, c.point + c.normal * h);
        let risen = Point3::new(a_up.x, a_up.y, a_up.z + lambda * (c_up.z - a_up.z).max(0.0));
        (risen, c_up)
    };
    let ok = |(risen, c_up): (Point3<f64>, Point3<f64>)| reach(&risen, &-a.normal) && reach(&c_up, &-a.normal) && reach(&c_up, &-c.normal);
    let mut h = gait.lift_height;
    while h > MIN_CLEARANCE && !ok(points(h, 0.0)) {
        h -= 0.0025;
    }
    let h = h.max(MIN_CLEARANCE);
    let mut lambda = 1.0;
    while lambda > 0.0 && !ok(points(h, lambda)) {
        lambda -= 0.05;
    }
    points(h, lambda.max(0.0))
}

/// Every foot must reach every target the schedule gives it (inverse kinematics with
/// the joint limits), at both ends of every phase.
pub(crate) fn check_reach(robot: &RobotModel, phases: &[Phase]) -> Result<(), PlannerError> {
    for p in phases {
        for s in [0.0, 1.0] {
            let (body, targets) = p.at(s);
            for (li, leg) in robot.legs.iter().enumerate() {
                if let Err(e) = leg.kinematics.reach_in(&body, &targets[li], &p.toward[li]) {
                    return Err(PlannerError::Unreachable { round: p.round, kind: p.kind, moving: robot.legs[p.leg].name.clone(), leg: leg.name.clone(), message: e.to_string() });
                }
            }
        }
    }
    Ok(())
}

impl Schedule {
    /// The phase running at `t` s after the climb's start (the last one after the end).
    pub fn phase_index(&self, t: f64) -> Option<usize> {
        if self.phases.is_empty() {
            return None;
        }
        Some(self.phases.partition_point(|p| p.end <= t).min(self.phases.len() - 1))
    }

    /// Lowest planned safety factors over every instant: (S_τ, S_μ).
    pub fn lowest_safety_factors(&self) -> (f64, f64) {
        self.instants.iter().fold((f64::INFINITY, f64::INFINITY), |(a, b), i| (a.min(i.plan.s_tau), b.min(i.plan.s_mu)))
    }
}
