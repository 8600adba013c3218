//! Admittance control on the wrists' force/torque sensors (section 3.2.2, eq 3.1):
//!
//! ```text
//! M_d ẍ + D_d ẋ + K_d (x − x₀) = f_meas − F_ref
//! ```
//!
//! here with `M_d = 0` and `K_d = 0`: each grasping gripper's commanded contact point
//! moves at `ẋ = (f_meas − F_ref) / D_d`, so that the force its hold puts on it tracks the
//! force plan's (`K_d = 0` "tracks the reference force profile", as the text says), the
//! correction bounded by `limit`. `f_meas` is what the robot's computer gets from the
//! wrist's sensor: its force turned into the world by the IMU's body orientation and the
//! limb's forward kinematics of the joint angles read back, less the weight of what the
//! sensor carries (the gripper and its finger).

use nalgebra::{Rotation3, UnitQuaternion, Vector3};
use robots::RobotModel;

/// Where a limb's wrist sensor sits: its index in `RobotModel::ft_sensors`, its frame
/// in the foot link's, and the mass it carries, kg.
#[derive(Debug, Clone)]
struct Mount {
    sensor: usize,
    in_foot: Rotation3<f64>,
    carried: f64,
}

#[derive(Debug, Clone)]
pub struct Admittance {
    /// `D_d`, N·s/m (0: off), and the largest correction, m.
    pub damping: f64,
    pub limit: f64,
    /// Per robot leg: its gripper's wrist sensor, if it has both.
    mounts: Vec<Option<Mount>>,
    /// Per robot leg: the hold's force on the gripper as last sensed (world, N).
    pub measured: Vec<Option<Vector3<f64>>>,
    /// Per robot leg: the correction of its commanded contact point (world, m).
    pub offsets: Vec<Vector3<f64>>,
    /// Per robot leg: the joint angles last sensed at and its foot link's turn there
    /// (the angles change once a bus cycle, the sensor is read every step).
    foot_turns: Vec<Option<(Vec<f64>, UnitQuaternion<f64>)>>,
}

impl Admittance {
    pub fn new(robot: &RobotModel, damping: f64, limit: f64) -> Self {
        let mounts = (0..robot.legs.len())
            .map(|li| {
                robot.grippers.iter().find(|g| g.leg == li)?;
                let (sensor, in_foot, carried) = robot.wrist_sensor(li)?;
                Some(Mount { sensor, in_foot, carried })
            })
            .collect();
        let n = robot.legs.len();
        Admittance { damping, limit, mounts, measured: vec![None; n], offsets: vec![Vector3::zeros(); n], foot_turns: vec![None; n] }
    }

    /// Whether it acts at all.
    pub fn on(&self) -> bool {
        self.damping > 0.0
    }

    /// The hold's force on each gripper from its wrist sensor's force `forces[k]` (sensor
    /// frame, N), the body turned by `imu`, the limb at joint angles `present` (per robot
    /// joint, read back), gravity `g` (m/s²).
    pub fn sense(&mut self, robot: &RobotModel, imu: &UnitQuaternion<f64>, present: &[Option<f64>], forces: &[[f64; 3]], g: f64) {
        for (li, mount) in self.mounts.iter().enumerate() {
            let Some(m) = mount else { continue };
            let leg = &robot.legs[li];
            let Some(q) = leg.joints.iter().map(|&j| present[j]).collect::<Option<Vec<f64>>>() else { continue };
            let Some(f) = forces.get(m.sensor) else { continue };
            let foot = match &self.foot_turns[li] {
                Some((at, turn)) if *at == q => *turn,
                _ => {
                    let turn = leg.kinematics.frames(&q).foot_link.rotation;
                    self.foot_turns[li] = Some((q, turn));
                    turn
                }
            };
            let world = imu * foot * UnitQuaternion::from_rotation_matrix(&m.in_foot);
            self.measured[li] = Some(world * Vector3::from(*f) + Vector3::new(0.0, 0.0, m.carried * g));
        }
    }

    /// One step of eq 3.1 for leg `leg` over `dt` s toward the planned force `reference`
    /// (the hold's on the gripper, world): its correction, m (world).
    pub fn track(&mut self, leg: usize, reference: &Vector3<f64>, dt: f64) -> Vector3<f64> {
        if let (true, Some(f)) = (self.on(), self.measured[leg]) {
            let x = self.offsets[leg] + (f - reference) * (dt / self.damping);
            self.offsets[leg] = if x.norm() > self.limit { x * (self.limit / x.norm()) } else { x };
        }
        self.offsets[leg]
    }

    /// Leg `leg` lets go: its correction starts afresh at its next grasp.
    pub fn reset(&mut self, leg: usize) {
        self.offsets[leg] = Vector3::zeros();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scaler() -> RobotModel {
        RobotModel::load(std::path::Path::new(robots::ROBOTS_DIR).join("scaler/climbing.toml")).unwrap()
    }

    #[test]
    fn a_wrist_sensors_reading_is_turned_into_the_holds_force_on_the_gripper() {
        // SCALER (climbing) with its limbs at rest, the body rolled 90° as on its wall: a
        // hold's force F on LF's gripper reads, in the wrist sensor's frame, R⁻¹(F − m g ẑ)
        // (R the sensor frame's turn in the world, m what it carries); sensed back, F.
        let r = scaler();
        let imu = UnitQuaternion::from_euler_angles(std::f64::consts::FRAC_PI_2, 0.0, 0.3);
        let mut present = vec![None; r.joints.len()];
        for l in &r.legs {
            for (&j, q) in l.joints.iter().zip(&l.rest) {
                present[j] = Some(*q);
            }
        }
        let mut a = Admittance::new(&r, 1000.0, 0.01);
        let lf = r.legs.iter().position(|l| l.name == "LF").unwrap();
        let (sensor, in_foot, carried) = r.wrist_sensor(lf).unwrap();
        assert!(carried > 0.1 && r.ft_sensors[sensor].name == "LF_wrist", "{carried} kg on {}", r.ft_sensors[sensor].name);
        let foot = r.legs[lf].kinematics.frames(&r.legs[lf].rest).foot_link.rotation;
        let rot = imu * foot * UnitQuaternion::from_rotation_matrix(&in_foot);
        let f = Vector3::new(3.0, 25.0, 14.0);
        let mut forces = vec![[0.0; 3]; r.ft_sensors.len()];
        forces[sensor] = (rot.inverse() * (f - Vector3::new(0.0, 0.0, carried * 9.81))).into();
        a.sense(&r, &imu, &present, &forces, 9.81);
        assert!((a.measured[lf].unwrap() - f).norm() < 1e-9, "{:?}", a.measured[lf]);
        // Eq 3.1 with M_d = K_d = 0: the correction moves at (f_meas − F_ref) / D_d ...
        let reference = f - Vector3::new(0.0, 2.0, 0.0);
        let x = a.track(lf, &reference, 0.01);
        assert!((x - Vector3::new(0.0, 2.0, 0.0) * (0.01 / 1000.0)).norm() < 1e-15, "{x:?}");
        // ... and stops at its limit; a release forgets it.
        for _ in 0..100_000 {
            a.track(lf, &reference, 0.01);
        }
        assert!((a.offsets[lf].norm() - 0.01).abs() < 1e-12 && a.offsets[lf].y > 0.0);
        a.reset(lf);
        assert_eq!(a.offsets[lf], Vector3::zeros());
        // Off, it does nothing.
        let mut off = Admittance::new(&r, 0.0, 0.01);
        off.measured[lf] = Some(f);
        assert_eq!(off.track(lf, &reference, 0.01), Vector3::zeros());
    }
}
