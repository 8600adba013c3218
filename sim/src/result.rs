//! What a run produced: its outcome against the success criteria, what was measured,
//! and the task's own metrics. Deterministic: no wall-clock time in it.

use crate::drive::BusMetrics;
use crate::metrics::{Failure, FootMetrics, JointMetrics};
use crate::sensors::BodyState;
use crate::tasks::climb::ClimbMetrics;
use serde::Serialize;

/// One sample of the trace.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct TraceSample {
    pub time: f64,
    pub body: BodyState,
    /// Per leg: normal and tangential force, N.
    pub foot_normal_force: Vec<f64>,
    pub foot_tangential_force: Vec<f64>,
    /// Per joint: delivered torque, N·m.
    pub joint_torque: Vec<f64>,
}

/// Whether the success criteria held, and why not.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Outcome {
    pub success: bool,
    /// One line: the first failure, or that every criterion held.
    pub reason: String,
    pub failures: Vec<Failure>,
}

impl Outcome {
    /// The verdict on `failures` of a run that reached `end` s, its stance loaded at
    /// `settle` s, in steps of `dt` s.
    pub fn judge(failures: Vec<Failure>, end: f64, settle: f64, dt: f64) -> Self {
        let success = failures.is_empty() && end + 0.5 * dt >= settle;
        let reason = match failures.first() {
            Some(f) => format!("{:?} at {:.3} s: {}", f.kind, f.time, f.detail),
            None if success => "every success criterion held".into(),
            None => format!("the run ended at {end:.3} s, before the stance was loaded ({settle:.3} s)"),
        };
        Outcome { success, reason, failures }
    }
}

/// Faults injected into a run and what the controller saw of them.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct FaultReport {
    /// Packets injected with faults on the buses.
    pub injected: crate::faults::InjectedFaults,
    /// Position reads asked again in the same cycle, and reads still missing after that.
    pub controller: planners::control::servos::ReadStats,
    /// Each scheduled servo fault: when it struck, when and how the controller found
    /// it, what it did.
    pub servos: Vec<crate::faults::ServoFaultRecord>,
    /// Servos the controller found at fault where nothing was injected.
    pub other_alarms: Vec<crate::faults::OtherAlarm>,
    /// How far the body moved from where it was when the first servo alarm was raised
    /// to the end of the run, m: whether the robot held.
    pub body_moved_after_alarm: Option<f64>,
    /// The IMU's gyro drift at the end, rad per axis.
    pub imu_drift_end: [f64; 3],
}

/// Everything a run produced.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct RunResult {
    pub scenario: String,
    pub robot: String,
    pub seed: u64,
    pub outcome: Outcome,
    /// Simulated time reached, s.
    pub sim_time: f64,
    pub steps: u64,
    pub dt: f64,
    /// When the stance was loaded and the criteria began to apply, s.
    pub settle_time: f64,
    pub body_start: [f64; 3],
    pub body_end: BodyState,
    /// Mean body speed over the creep window, m/s.
    pub creep_speed: Option<f64>,
    pub min_body_height: f64,
    /// Sum of the feet's normal forces at the end, N.
    pub total_normal_force: f64,
    pub feet: Vec<FootMetrics>,
    pub joints: Vec<JointMetrics>,
    /// The force plan the stance followed, if the scenario asked for one.
    pub force_plan: Option<planners::force::ForcePlan>,
    /// The buses, when they are in the loop.
    pub bus: Option<BusMetrics>,
    /// Each force/torque sensor's last reading (robot.toml `ft_sensors`).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub ft_sensors: Vec<(String, crate::sensors::Wrench)>,
    /// What a climbing task did.
    pub climb: Option<ClimbMetrics>,
    /// The faults injected, and what the controller saw of them (only with `[faults]`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub faults: Option<FaultReport>,
    /// The grippers' grasps, in a world with holds.
    pub grasps: Option<GraspReport>,
    pub trace: Vec<TraceSample>,
}

/// What the grippers did: per gripper its grasps, failures, misses and peak use of its
/// capacity, and every grasp event in order.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GraspReport {
    pub grippers: Vec<crate::grasp::GripperMetrics>,
    pub events: Vec<crate::grasp::GraspEvent>,
}
