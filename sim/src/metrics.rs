//! Judging a run: slip, fall, lost feet, over-torque and creep against the scenario's
//! success criteria. A [`Monitor`] is fed once per step and keeps what a result needs.

use crate::sensors::FootContact;
use nalgebra::Point3;
use serde::Serialize;
use worlds::SuccessCriteria;

/// How long a foot may be without contact before it counts as lost, s.
pub const FOOT_LOST_AFTER: f64 = 0.05;

/// How long a servo must ask for more than its limit to count as over-torqued, s: a
/// Dynamixel flags overload on a sustained load, not on one control period's spike (a
/// grasp's pin let go jolts the wrist's velocity for one step, and with it the damping
/// term of the demand). The demand judged and reported is its least over this window.
pub const OVER_TORQUE_AFTER: f64 = 0.005;
/// Creep is measured from this long after the stance is loaded, s (elastic settling).
pub const CREEP_WINDOW_DELAY: f64 = 0.5;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum FailureKind {
    /// NaN or exploding velocity: the simulation itself failed.
    Unstable,
    /// The body fell below the success height.
    Fall,
    /// A foot with a foothold lost contact.
    FootLost,
    /// A foot slid along its wall more than allowed.
    Slip,
    /// A servo was asked for more than its torque limit allows.
    OverTorque,
    /// The body crept faster than allowed.
    Creep,
    /// A climb did not reach its goal (too little height, unfinished rounds).
    ClimbShort,
    /// Simulated foot forces strayed from the planned ones beyond the task's tolerance.
    ForceMismatch,
    /// The plan could not be followed (a foothold out of reach at run time).
    Plan,
    /// The controller found a servo at fault (silent, torque off, a hardware error).
    ServoFault,
    /// A gripper's grasp failed (sheared or pulled off its hold).
    GraspFailure,
}

/// One failure, the first time it happened.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Failure {
    pub kind: FailureKind,
    /// Simulated time, s.
    pub time: f64,
    pub detail: String,
}

/// Per-foot summary.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct FootMetrics {
    pub leg: String,
    /// Largest slide of the foot along its wall while it held a foothold, m: the sliding
    /// speed of the foot's material point at the contact, integrated (rolling, which
    /// moves the foot's centre but does not slide, is not slip).
    pub max_slip: f64,
    /// Largest `|f_t|/f_n` seen after loading.
    pub max_friction_used: f64,
    /// Contact at the end of the run.
    pub final_contact: FootContact,
}

/// Per-joint summary.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct JointMetrics {
    pub joint: String,
    /// Largest |τ| the servo delivered after loading, N·m.
    pub peak_torque: f64,
    /// Largest |demand| / τ_max after loading, held for [`OVER_TORQUE_AFTER`] (> 1:
    /// saturated).
    pub peak_torque_ratio: f64,
    pub torque_max: f64,
    pub final_torque: f64,
    /// Joint angle at the end, rad.
    pub final_position: f64,
}

/// Watches one run.
pub struct Monitor {
    criteria: SuccessCriteria,
    legs: Vec<String>,
    joints: Vec<String>,
    has_foothold: Vec<bool>,
    /// Per leg: whether its gripper holds a hold (pinned there: it neither slides nor
    /// loses its foothold while it holds; its grasp is judged instead, `crate::grasp`).
    held: Vec<bool>,
    /// When the criteria start to apply (stance loaded), s.
    pub settle_time: f64,
    /// Slide integrated since each foot took its foothold, m (`None`: not yet in contact).
    foot_ref: Vec<Option<f64>>,
    last_time: Option<f64>,
    foot_lost_since: Vec<Option<f64>>,
    /// Per joint: its demand ratio in the last [`OVER_TORQUE_AFTER`], (time, ratio).
    recent_demand: Vec<std::collections::VecDeque<(f64, f64)>>,
    pub feet: Vec<FootMetrics>,
    pub joint_metrics: Vec<JointMetrics>,
    pub failures: Vec<Failure>,
    creep_start: Option<(f64, Point3<f64>)>,
    pub min_body_height: f64,
    /// Whether the body must hold still (creep is judged); off for climbs.
    pub check_creep: bool,
    /// Whether a servo fault ends the run (`[controller] on_servo_fault = "stop"`).
    pub stop_on_servo_fault: bool,
}

impl Monitor {
    pub fn new(criteria: SuccessCriteria, legs: Vec<String>, has_foothold: Vec<bool>, joints: Vec<(String, f64)>, settle_time: f64) -> Self {
        let n = legs.len();
        Monitor {
            criteria,
            feet: legs
                .iter()
                .map(|l| FootMetrics { leg: l.clone(), max_slip: 0.0, max_friction_used: 0.0, final_contact: empty_contact() })
                .collect(),
            joint_metrics: joints
                .iter()
                .map(|(j, m)| JointMetrics { joint: j.clone(), peak_torque: 0.0, peak_torque_ratio: 0.0, torque_max: *m, final_torque: 0.0, final_position: 0.0 })
                .collect(),
            legs,
            joints: joints.into_iter().map(|(j, _)| j).collect(),
            has_foothold,
            held: vec![false; n],
            settle_time,
            foot_ref: vec![None; n],
            last_time: None,
            foot_lost_since: vec![None; n],
            recent_demand: Vec::new(),
            failures: Vec::new(),
            creep_start: None,
            min_body_height: f64::INFINITY,
            check_creep: true,
            stop_on_servo_fault: false,
        }
    }

    /// A foot leaves its foothold (`false`: no longer judged) or takes a new one (`true`:
    /// slip is measured from where it is then).
    pub fn set_foothold(&mut self, leg: usize, on: bool) {
        if self.has_foothold[leg] != on {
            self.has_foothold[leg] = on;
            self.foot_ref[leg] = None;
            self.foot_lost_since[leg] = None;
        }
    }

    /// Leg `leg`'s gripper holds (or no longer holds) a hold; slip is measured afresh
    /// when it lets go.
    pub fn set_held(&mut self, leg: usize, held: bool) {
        if self.held[leg] != held {
            self.held[leg] = held;
            self.foot_ref[leg] = None;
            self.foot_lost_since[leg] = None;
        }
    }

    /// Records a failure found outside the monitor (the first of each kind is kept).
    pub fn record(&mut self, kind: FailureKind, time: f64, detail: String) {
        self.fail(kind, time, detail);
    }

    fn fail(&mut self, kind: FailureKind, time: f64, detail: String) {
        if !self.failures.iter().any(|f| f.kind == kind) {
            self.failures.push(Failure { kind, time, detail });
        }
    }

    /// Whether the run must stop now (instability or a fall: nothing after is
    /// meaningful; a servo fault when the scenario says so).
    pub fn must_stop(&self) -> bool {
        self.failures.iter().any(|f| matches!(f.kind, FailureKind::Unstable | FailureKind::Fall) || (self.stop_on_servo_fault && f.kind == FailureKind::ServoFault))
    }

    /// Instability check, every step: `max_speed` is the fastest link speed (NaN if any
    /// state is not finite).
    pub fn check_stability(&mut self, time: f64, max_speed: f64, limit: f64) {
        if max_speed.is_nan() {
            self.fail(FailureKind::Unstable, time, "a body state became NaN or infinite".into());
        } else if max_speed > limit {
            self.fail(FailureKind::Unstable, time, format!("a link moved at {max_speed:.1} m/s, beyond the {limit} m/s bound"));
        }
    }

    /// One step's measurements.
    pub fn observe(
        &mut self,
        time: f64,
        body: Point3<f64>,
        feet: &[(FootContact, Point3<f64>)],
        sliding: &[f64], // tangential speed of each foot at its contact, m/s
        torques: &[(f64, f64)], // (delivered, demand) per joint
        positions: &[f64],
    ) {
        let dt = self.last_time.map_or(0.0, |l| time - l);
        self.last_time = Some(time);
        for (m, q) in self.joint_metrics.iter_mut().zip(positions) {
            m.final_position = *q;
        }
        self.min_body_height = self.min_body_height.min(body.z);
        for (i, (c, _)) in feet.iter().enumerate() {
            self.feet[i].final_contact = *c;
        }
        for (i, (tau, _)) in torques.iter().enumerate() {
            self.joint_metrics[i].final_torque = *tau;
        }
        if time < self.settle_time {
            return;
        }
        if body.z < self.criteria.min_body_height {
            self.fail(FailureKind::Fall, time, format!("body at {:.3} m, below {} m", body.z, self.criteria.min_body_height));
        }
        if self.creep_start.is_none() && time >= self.settle_time + CREEP_WINDOW_DELAY {
            self.creep_start = Some((time, body));
        }
        for (i, (c, _)) in feet.iter().enumerate() {
            if !self.has_foothold[i] || self.held[i] {
                continue;
            }
            let fm = &mut self.feet[i];
            fm.max_friction_used = fm.max_friction_used.max(c.friction_used());
            if c.in_contact() {
                self.foot_lost_since[i] = None;
                let slid = self.foot_ref[i].get_or_insert(0.0);
                *slid += sliding[i] * dt;
                let slide = *slid;
                fm.max_slip = fm.max_slip.max(slide);
                if slide > self.criteria.max_slip {
                    let leg = self.legs[i].clone();
                    self.fail(FailureKind::Slip, time, format!("foot {leg} slid {:.1} mm, more than {:.1} mm", slide * 1e3, self.criteria.max_slip * 1e3));
                }
            } else {
                let since = *self.foot_lost_since[i].get_or_insert(time);
                if time - since >= FOOT_LOST_AFTER {
                    let leg = self.legs[i].clone();
                    self.fail(FailureKind::FootLost, time, format!("foot {leg} lost contact at {since:.3} s"));
                }
            }
        }
        self.recent_demand.resize(torques.len(), Default::default());
        for (i, (tau, demand)) in torques.iter().enumerate() {
            let jm = &mut self.joint_metrics[i];
            jm.peak_torque = jm.peak_torque.max(tau.abs());
            let limit = jm.torque_max;
            let recent = &mut self.recent_demand[i];
            recent.push_back((time, demand.abs() / limit));
            while recent.front().is_some_and(|&(t0, _)| t0 < time - OVER_TORQUE_AFTER - 1e-9) {
                recent.pop_front();
            }
            // Held over the whole window (the window's first entry is its start).
            if recent.front().is_none_or(|&(t0, _)| t0 > time - OVER_TORQUE_AFTER + 1e-9) {
                continue;
            }
            let (ratio, asked) = recent.iter().fold((f64::INFINITY, 0.0), |(r, a), &(_, x)| if x < r { (x, x * limit) } else { (r, a) });
            jm.peak_torque_ratio = jm.peak_torque_ratio.max(ratio);
            if ratio > self.criteria.max_torque_ratio {
                let j = self.joints[i].clone();
                self.fail(FailureKind::OverTorque, time, format!("joint {j} asked for {asked:.1} N·m or more for {} ms, limit {limit:.1} N·m", OVER_TORQUE_AFTER * 1e3));
            }
        }
    }

    /// Mean body speed over the creep window, m/s; `None` if the run ended before it.
    pub fn creep_speed(&self, end_time: f64, body: Point3<f64>) -> Option<f64> {
        let (t0, p0) = self.creep_start?;
        (end_time > t0 + 1e-9).then(|| (body - p0).norm() / (end_time - t0))
    }

    /// Closes the run: checks creep and returns the failures.
    pub fn finish(&mut self, end_time: f64, body: Point3<f64>) -> Option<f64> {
        let creep = self.creep_speed(end_time, body);
        if let Some(v) = creep.filter(|_| self.check_creep) {
            if v > self.criteria.max_creep_speed && !self.must_stop() {
                self.fail(FailureKind::Creep, end_time, format!("body crept at {:.3} mm/s, more than {:.3} mm/s", v * 1e3, self.criteria.max_creep_speed * 1e3));
            }
        }
        creep
    }
}

fn empty_contact() -> FootContact {
    FootContact { touching: None, force: [0.0; 3], normal: [0.0; 3], normal_force: 0.0, tangential_force: 0.0, mu: 0.0 }
}
