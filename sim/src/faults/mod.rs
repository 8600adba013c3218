//! What goes wrong on purpose (`[faults]` of a scenario, seeded by its seed): packets on
//! the wire ([`bus`]), servos that fail at a time ([`servo`]), and the report of what
//! was injected and what the controller saw of it. Sensor faults live with their sensors
//! (`crate::imu`, the encoders in `crate::hardware`); friction drops in the physics.

pub mod bus;
pub mod servo;

pub use bus::BusFaults;
pub use servo::{ServoFailure, ServoFailures};

use serde::Serialize;

/// Packets injected with faults, over all buses.
#[derive(Debug, Clone, Copy, Default, Serialize, PartialEq, Eq)]
pub struct InjectedFaults {
    pub corrupted_instructions: u64,
    pub corrupted_statuses: u64,
    pub lost_statuses: u64,
}

impl std::ops::AddAssign for InjectedFaults {
    fn add_assign(&mut self, o: Self) {
        self.corrupted_instructions += o.corrupted_instructions;
        self.corrupted_statuses += o.corrupted_statuses;
        self.lost_statuses += o.lost_statuses;
    }
}

/// One injected servo fault and what became of it.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct ServoFaultRecord {
    pub joint: String,
    pub ids: Vec<u8>,
    pub kind: worlds::ServoFaultKind,
    /// When it was to happen, and whether the run got there, s.
    pub at: f64,
    pub injected: bool,
    /// When the controller found it, s, and in how many bus cycles (1: the first cycle
    /// after the fault).
    pub detected_at: Option<f64>,
    pub cycles_to_detect: Option<u64>,
    /// What the controller saw, and what it did.
    pub seen: Option<String>,
    pub action: Option<String>,
}

/// A servo the controller found at fault where none was injected (a false alarm, or a
/// fault the run produced itself: an overload).
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct OtherAlarm {
    pub joint: String,
    pub id: u8,
    pub time: f64,
    pub seen: String,
}

/// What the controllers do on a servo fault, in words.
pub fn action(policy: worlds::OnServoFault) -> &'static str {
    match policy {
        worlds::OnServoFault::Hold => "the controller halted the gait and every servo holds its goal; the run goes on (on_servo_fault = hold)",
        worlds::OnServoFault::Stop => "the controller halted the gait, every servo holding its goal, and the run ended (on_servo_fault = stop)",
    }
}

/// The record of each scheduled servo fault, for the result.
pub fn records(failures: &[ServoFailure], policy: worlds::OnServoFault) -> Vec<ServoFaultRecord> {
    failures
        .iter()
        .map(|f| ServoFaultRecord {
            joint: f.spec.joint.clone(),
            ids: f.servos.iter().map(|s| s.1).collect(),
            kind: f.spec.kind,
            at: f.spec.at,
            injected: f.injected.is_some(),
            detected_at: f.detected.as_ref().map(|d| d.0),
            cycles_to_detect: f.injected.zip(f.detected.as_ref()).map(|(i, d)| d.1 - i.1),
            seen: f.detected.as_ref().map(|d| d.2.clone()),
            action: f.detected.as_ref().map(|_| action(policy).to_string()),
        })
        .collect()
}
