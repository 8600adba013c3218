//! The climbing controller: follows a gait [`Schedule`], turning each foot's commanded
//! contact point into joint goals by inverse kinematics in the body frame of the
//! reference pose, with the body posture regulated by a PI law on the IMU orientation
//! (section 5.1.5). It reaches the servos only through the bus.

use super::gait::{GaitSettings, Schedule};
use super::servos::ServoGroup;
use super::stance::smoothstep;
use super::ServoBus;
use nalgebra::{Isometry3, UnitQuaternion, Vector3};
use crate::PlannerError;
use robots::RobotModel;

/// Largest integral of the orientation error, rad·s (anti-windup).
const MAX_INTEGRAL: f64 = 0.05;

/// Gravity, world frame, m/s² (the controller's assumption, as its weight compensation's).
const G: Vector3<f64> = Vector3::new(0.0, 0.0, -9.81);

pub struct ClimbController {
    robot: RobotModel,
    pub schedule: Schedule,
    gait: GaitSettings,
    /// When the climb starts, s of run time.
    pub start_time: f64,
    pub servos: ServoGroup,
    integral: Vector3<f64>,
    last_time: Option<f64>,
    goals: Vec<f64>,
    /// Per leg: where its foothold was measured to be, less where it was planned (world).
    /// A placed foot settles a few mm off its plan; the legs then push from where the
    /// feet are, so the error does not carry into the body.
    offsets: Vec<Vector3<f64>>,
    phase: Option<usize>,
    /// Control cycles in which a leg's target was out of its reach (it then keeps its
    /// last goal), per leg.
    pub unreachable: Vec<u64>,
    /// When the climb was halted (a servo found at fault), s of run time: from then on
    /// every servo keeps its goal and the schedule's clock stands still.
    pub halted_at: Option<f64>,
    /// Admittance on the grasping grippers' wrist sensors (eq 3.1).
    pub admittance: super::admittance::Admittance,
    /// Per leg: its last inverse kinematics' joint angles, where a squared gripper's
    /// reach starts the next cycle (`LegKinematics::reach_in_from`: the exact solution to 1e-6 rad),
    /// one for its foothold (joint space) and one for its commanded target.
    warm: Vec<[Option<Vec<f64>>; 2]>,
}

impl ClimbController {
    /// Takes over `servos` (already powered up by the stance) at `start_time`, from the
    /// goals `current`.
    pub fn new(robot: &RobotModel, schedule: Schedule, gait: GaitSettings, start_time: f64, servos: ServoGroup, current: Vec<f64>) -> Self {
        let n = robot.legs.len();
        ClimbController {
            robot: robot.clone(),
            schedule,
            gait,
            start_time,
            servos,
            integral: Vector3::zeros(),
            last_time: None,
            goals: current,
            offsets: vec![Vector3::zeros(); n],
            phase: None,
            unreachable: vec![0; n],
            halted_at: None,
            admittance: super::admittance::Admittance::new(robot, gait.admittance, gait.admittance_limit),
            warm: vec![[None, None]; n],
        }
    }

    /// Takes over from a stance controller at `t`: its servos (what it read, its watch,
    /// its alarms) and, if it had halted on a fault, its held goals: the climb then
    /// starts halted.
    pub fn take_over(&mut self, t: f64, servos: ServoGroup, held: Option<Vec<f64>>) {
        self.servos = servos;
        if let Some(goals) = held {
            self.goals = goals;
            self.halted_at = Some(t);
        }
    }

    /// The schedule's clock at run time `t`: it stops when the climb is halted.
    pub fn clock(&self, t: f64) -> f64 {
        self.halted_at.map_or(t, |h| t.min(h))
    }

    /// Joint goals at run time `t`, with the body orientation `imu` if there is one.
    pub fn goals(&mut self, t: f64, imu: Option<UnitQuaternion<f64>>) -> Vec<f64> {
        let tau = t - self.start_time;
        let Some(k) = self.schedule.phase_index(tau) else { return self.goals.clone() };
        if self.phase != Some(k) {
            self.phase = Some(k);
            self.enter(k);
        }
        let phase = &self.schedule.phases[k];
        let s = smoothstep((tau - phase.start) / (phase.end - phase.start));
        let (reference, mut targets) = phase.at(s);
        for (li, t) in targets.iter_mut().enumerate() {
            if phase.airborne && phase.moves(li) {
                continue;
            }
            // The moving leg's measured offset comes in over its push.
            let w = if phase.moves(li) && phase.kind == super::gait::PhaseKind::Push { s } else { 1.0 };
            if !phase.moves(li) || phase.kind != super::gait::PhaseKind::Load {
                *t += self.offsets[li] * w;
            }
        }
        let dt = self.last_time.map_or(0.0, |l| (t - l).max(0.0));
        // Admittance (eq 3.1) on the gripper that unloads and lets go, and loads again:
        // it tracks its planned force (down to none before it lets go); the correction
        // it ends with is kept until it lifts.
        if self.admittance.on() {
            use super::gait::PhaseKind::*;
            let li = phase.leg;
            if matches!(phase.kind, Unload | Release | Push) {
                let [a, b] = phase.forces[li];
                self.admittance.track(li, &(a + (b - a) * s), dt);
            }
            if !(phase.airborne || phase.kind == Load) {
                targets[li] += self.admittance.offsets[li];
            }
            for (l, target) in targets.iter_mut().enumerate() {
                if l != li {
                    *target += self.admittance.offsets[l];
                }
            }
        }
        // PI on the orientation error e = log(R_imu R_ref⁻¹): command the body frame
        // rotated against it, so the legs' springs turn the body back.
        self.last_time = Some(t);
        let mut body = reference;
        if let Some(q) = imu {
            let e = (q * reference.rotation.inverse()).scaled_axis();
            self.integral = (self.integral + e * dt).map(|v| v.clamp(-MAX_INTEGRAL, MAX_INTEGRAL));
            let u = -(e * self.gait.imu_kp + self.integral * self.gait.imu_ki);
            body.rotation = UnitQuaternion::from_scaled_axis(u) * reference.rotation;
        }
        // The moving leg is placed from where the body is (leg odometry on the stance
        // feet), so that it lands on its foothold even when the body is off its reference.
        let estimate = self.odometry(phase, &[]);
        let g_body = body.inverse().rotation * G;
        // A gripper that has just grasped hands its weight from its own servos to its
        // hold over the first half of its load (a pinned gripper cannot take the step
        // a placed foot takes when its weight compensation ends).
        let handing = phase.kind == super::gait::PhaseKind::Load && k > 0 && self.schedule.phases[k - 1].kind == super::gait::PhaseKind::Grasp;
        for (li, leg) in self.robot.legs.iter().enumerate() {
            // A gripper limb of more joints than its grasp fixes (a point holds 3 of its 6)
            // is commanded in joint space: squared on its hold, less the deflection its
            // planned load gives each joint (`k (goal − q) = −τ`, `τ = Jᵀf + τ_g`, eq 4.3),
            // so that loaded it sits where the force plan put it. (Its commanded contact
            // point alone would leave the wrist free to settle elsewhere, off the plan's
            // torques.)
            let moving = phase.moves(li);
            // The leg's inverse kinematics (`slot` 0 for its foothold, 1 for its target),
            // from its last solution there; the new ones kept.
            let solved = std::cell::RefCell::new([None, None]);
            let reach = |slot: usize, frame: &Isometry3<f64>, at: &nalgebra::Point3<f64>| -> Option<Vec<f64>> {
                let q = leg.kinematics.reach_in_from(frame, at, &phase.toward[li], self.warm[li][slot].as_deref()).ok()?;
                solved.borrow_mut()[slot] = Some(q.clone());
                Some(q)
            };
            let joint_space = leg.kinematics.square.is_some() && !(moving && phase.airborne) && (!phase.open[li] || (moving && phase.kind == super::gait::PhaseKind::Release));
            let loaded = |f_world: Vector3<f64>| -> Option<Vec<f64>> {
                let contact = phase.footholds[li] + self.offsets[li] + self.admittance.offsets[li];
                let q = reach(0, &body, &contact)?;
                let toward = body.rotation.inverse() * phase.toward[li];
                let tau = leg.kinematics.contact_jacobian(&q, &toward).transpose() * (body.rotation.inverse() * f_world) + leg.kinematics.gravity_torque(&q, &g_body);
                Some(q.iter().enumerate().zip(phase.preload_at(li, s)).map(|((j, v), p)| v - tau[j] / self.robot.joints[leg.joints[j]].law.stiffness - p).collect())
            };
            let [fa, fb] = phase.forces[li];
            let f_ref = fa + (fb - fa) * s;
            let goals = |airborne: bool| -> Option<Vec<f64>> {
                if joint_space && !airborne {
                    return loaded(f_ref);
                }
                let frame = match estimate {
                    // Where the body is, not where it is commanded: the IMU's rotation.
                    Some(est) if airborne => Isometry3::from_parts(est.translation, imu.unwrap_or(est.rotation)),
                    _ => body,
                };
                let mut q = reach(1, &frame, &targets[li])?;
                if airborne {
                    // Hold the leg's own weight: k (goal − q) = −τ_g (and its flexures' sag),
                    // preloaded half the play the way each servo holds it.
                    let tau_g = leg.kinematics.gravity_torque(&q, &g_body);
                    q = self.robot.holding_goals(li, &q, &g_body);
                    for (j, &joint) in leg.joints.iter().enumerate() {
                        q[j] -= self.robot.joints[joint].law.preload(tau_g[j]);
                    }
                } else {
                    for (v, p) in q.iter_mut().zip(phase.preload_at(li, s)) {
                        *v -= p;
                    }
                }
                Some(q)
            };
            let q = match (moving && handing, goals(phase.airborne && moving)) {
                (true, Some(placed)) => goals(true).map(|light| light.iter().zip(&placed).map(|(a, b)| a + (b - a) * s).collect()),
                (_, q) => q,
            };
            for (slot, q) in solved.into_inner().into_iter().enumerate() {
                if q.is_some() {
                    self.warm[li][slot] = q;
                }
            }
            let Some(q) = q else {
                self.unreachable[li] += 1;
                continue;
            };
            for (&joint, v) in leg.joints.iter().zip(&q) {
                self.goals[joint] = *v;
            }
        }
        // Each gripper's finger open or closed as the phase has it; the moving one ramped
        // over FINGER_RAMP at the start of its release or grasp.
        let ramp = ((tau - phase.start) / super::gait::FINGER_RAMP).clamp(0.0, 1.0);
        for g in &self.robot.grippers {
            self.goals[g.finger] = match phase.kind {
                super::gait::PhaseKind::Release if phase.leg == g.leg => g.closed + (g.open - g.closed) * ramp,
                super::gait::PhaseKind::Grasp if phase.leg == g.leg => g.open + (g.closed - g.open) * ramp,
                _ if phase.open[g.leg] => g.open,
                _ => g.closed,
            };
        }
        self.goals.clone()
    }

    /// The body pose that best fits the stance feet: their contact points from the joint
    /// angles read back over the bus (forward kinematics, body frame) against their
    /// footholds (world), by the Kabsch method. `None` before the first read-back.
    fn odometry(&self, phase: &super::gait::Phase, without: &[usize]) -> Option<Isometry3<f64>> {
        let (reference, _) = phase.at(0.0);
        let mut body_pts = Vec::new();
        let mut world_pts = Vec::new();
        for (li, leg) in self.robot.legs.iter().enumerate() {
            if (phase.airborne && phase.moves(li)) || without.contains(&li) {
                continue;
            }
            let q: Vec<f64> = leg.joints.iter().map(|&j| self.servos.present[j]).collect::<Option<_>>()?;
            let toward = reference.rotation.inverse() * phase.toward[li];
            let goals: Vec<f64> = leg.joints.iter().map(|&j| self.goals[j]).collect();
            body_pts.push(self.robot.loaded_contact_point(li, &q, &goals, &toward, &(reference.rotation.inverse() * G)).coords);
            world_pts.push(phase.footholds[li].coords + self.offsets[li]);
        }
        if body_pts.len() < 3 {
            return None;
        }
        let k = body_pts.len() as f64;
        let (cb, cw) = (body_pts.iter().sum::<Vector3<f64>>() / k, world_pts.iter().sum::<Vector3<f64>>() / k);
        let mut h = nalgebra::Matrix3::zeros();
        for (b, w) in body_pts.iter().zip(&world_pts) {
            h += (b - cb) * (w - cw).transpose();
        }
        let svd = h.svd(true, true);
        let (u, vt) = (svd.u?, svd.v_t?);
        let mut d = nalgebra::Matrix3::identity();
        d[(2, 2)] = (vt.transpose() * u.transpose()).determinant().signum();
        let r = nalgebra::Rotation3::from_matrix_unchecked(vt.transpose() * d * u.transpose());
        let t = cw - r * cb;
        Some(Isometry3::from_parts(t.into(), UnitQuaternion::from_rotation_matrix(&r)))
    }

    /// On entering phase `k`: a lifting foot forgets its offset; a foot about to take
    /// its share of the push (just loaded) is measured: the body by odometry on the
    /// other feet, the foot by forward kinematics of its joint angles read back.
    fn enter(&mut self, k: usize) {
        use super::gait::PhaseKind;
        let phase = &self.schedule.phases[k];
        match phase.kind {
            PhaseKind::Lift => {
                for &leg in &phase.group {
                    self.offsets[leg] = Vector3::zeros();
                    self.admittance.reset(leg);
                }
            }
            PhaseKind::Push => {
                // The body from the legs that stood still, then each placed leg.
                let Some(body) = self.odometry(phase, &phase.group) else { return };
                for &leg in &phase.group {
                    let l = &self.robot.legs[leg];
                    let Some(q) = l.joints.iter().map(|&j| self.servos.present[j]).collect::<Option<Vec<f64>>>() else { return };
                    let toward = body.rotation.inverse() * phase.toward[leg];
                    let goals: Vec<f64> = l.joints.iter().map(|&j| self.goals[j]).collect();
                    let at = body * self.robot.loaded_contact_point(leg, &q, &goals, &toward, &(body.rotation.inverse() * G));
                    let off = at - phase.footholds[leg];
                    // Along the surface only: the surface itself is where the plan says.
                    let n = phase.toward[leg];
                    self.offsets[leg] = off - n * off.dot(&n);
                }
            }
            _ => {}
        }
    }

    /// One control cycle at run time `t` on every bus.
    /// A servo found at fault halts the climb: every servo keeps its goal from then on.
    pub fn cycle(&mut self, t: f64, imu: Option<UnitQuaternion<f64>>, buses: &mut [&mut dyn ServoBus]) -> Result<(), PlannerError> {
        self.send(t, imu, buses)?;
        self.receive(t, buses)
    }

    /// The goals of time `t` out (the first half of a cycle).
    pub fn send(&mut self, t: f64, imu: Option<UnitQuaternion<f64>>, buses: &mut [&mut dyn ServoBus]) -> Result<(), PlannerError> {
        let goals = if self.halted_at.is_some() { self.goals.clone() } else { self.goals(t, imu) };
        self.servos.send(&goals, buses)
    }

    /// Present positions in at time `t` (the second half); a fault found halts the climb.
    pub fn receive(&mut self, t: f64, buses: &mut [&mut dyn ServoBus]) -> Result<(), PlannerError> {
        self.servos.receive(t, buses)?;
        if self.servos.faulted() && self.halted_at.is_none() {
            self.halted_at = Some(t);
        }
        Ok(())
    }

    /// What the wrists' force/torque sensors read (`forces[k]`: sensor k's force, its
    /// frame, N), the body turned by `imu`: for the admittance.
    pub fn sense(&mut self, imu: &UnitQuaternion<f64>, forces: &[[f64; 3]]) {
        if self.admittance.on() {
            self.admittance.sense(&self.robot, imu, &self.servos.present, forces, -G.z);
        }
    }

    /// Whether the schedule has run out at run time `t`.
    pub fn done(&self, t: f64) -> bool {
        self.clock(t) - self.start_time >= self.schedule.duration
    }
}
