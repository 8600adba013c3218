//! Grippers (robot.toml `[[grippers]]`; section 3.4): a limb whose end effector grasps.
//! Its finger is an actuated joint carried by the limb's foot link (SCALER's GOAT finger,
//! a law actuator on its bus); the grasp point is the limb's foot, the gripper's frame
//! the foot link's. The gripper is closed when its finger is at `closed`.

use crate::error::RobotError;
use crate::model::{Joint, Leg};
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// One gripper as robot.toml gives it.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GripperSpec {
    /// The limb (`legs[].name`) it ends.
    pub leg: String,
    /// Its finger: a joint in `[joints]` that the limb's foot link carries.
    pub finger: String,
    /// The finger's position closed and open (m for a sliding finger, rad for a turning one).
    pub closed: f64,
    pub open: f64,
    /// Its measured shear adhesion (a CSV, `planners::grasp::dataset`), relative to robot.toml.
    pub shear_data: PathBuf,
    /// In the foot link's frame: the direction the gripper presses toward a surface
    /// (square to it at α = β = 0), and the one its fingers close along (γ = 0 along the
    /// hold's horizontal axis).
    pub approach: [f64; 3],
    pub across: [f64; 3],
    /// The pull it holds off its hold while closed, N (a grasp's normal adhesion). 0, the
    /// default, is the dissertation's spine gripper that generates shear only (section
    /// 3.4, eq 3.2); a gripper whose fingers pinch the hold (SCALER's, which climbs
    /// upside down, section 3.1) resists a pull too.
    #[serde(default)]
    pub pull_off: f64,
}

/// A gripper of the model.
#[derive(Debug, Clone, PartialEq)]
pub struct Gripper {
    /// Index into `RobotModel::legs`, and its finger's into `RobotModel::joints`.
    pub leg: usize,
    pub finger: usize,
    pub closed: f64,
    pub open: f64,
    /// The shear dataset, resolved.
    pub shear_data: PathBuf,
    /// Unit axes in the foot link's frame (see [`GripperSpec`]).
    pub approach: nalgebra::Vector3<f64>,
    pub across: nalgebra::Vector3<f64>,
    /// N (see [`GripperSpec::pull_off`]).
    pub pull_off: f64,
}

/// The grippers of robot.toml `path`, checked: each on a limb, its finger a joint with a
/// servo that the limb's foot link carries (and not one of the limb's own), `closed`
/// and `open` apart and inside the finger's limits, its dataset a file.
pub(crate) fn grippers(path: &Path, specs: &[GripperSpec], urdf: &urdf_rs::Robot, legs: &[Leg], joints: &[Joint]) -> Result<Vec<Gripper>, RobotError> {
    let dir = path.parent().unwrap_or(Path::new("."));
    let mut out: Vec<Gripper> = Vec::new();
    for (i, g) in specs.iter().enumerate() {
        let field = |x: &str| format!("grippers[{i}].{x}");
        let Some(leg) = legs.iter().position(|l| l.name == g.leg) else {
            let names: Vec<&str> = legs.iter().map(|l| l.name.as_str()).collect();
            return Err(RobotError::invalid(path, field("leg"), format!("no limb `{}`; the limbs are {names:?}", g.leg)));
        };
        if out.iter().any(|o| o.leg == leg) {
            return Err(RobotError::invalid(path, field("leg"), format!("limb `{}` has a gripper already", g.leg)));
        }
        let Some(finger) = joints.iter().position(|j| j.name == g.finger) else {
            return Err(RobotError::invalid(path, field("finger"), format!("`{}` has no servo in [joints] (a finger is actuated)", g.finger)));
        };
        if legs[leg].joints.contains(&finger) {
            return Err(RobotError::invalid(path, field("finger"), format!("`{}` is one of limb `{}`'s own joints, not a finger", g.finger, g.leg)));
        }
        // The finger hangs from the foot link (or a link beyond it).
        let foot = &legs[leg].foot_link;
        let mut at = urdf.joints.iter().find(|j| j.name == g.finger).map(|j| j.parent.link.clone());
        let mut carried = false;
        while let Some(link) = at {
            if &link == foot {
                carried = true;
                break;
            }
            at = urdf.joints.iter().find(|j| j.child.link == link).map(|j| j.parent.link.clone());
        }
        if !carried {
            return Err(RobotError::invalid(path, field("finger"), format!("`{}` is not carried by limb `{}`'s foot link `{foot}`: a gripper's finger is on its gripper", g.finger, g.leg)));
        }
        let limits = joints[finger].limits;
        for (name, v) in [("closed", g.closed), ("open", g.open)] {
            if !(v >= limits[0] - 1e-12 && v <= limits[1] + 1e-12) {
                return Err(RobotError::invalid(path, field(name), format!("{v} is outside `{}`'s limits {limits:?}", g.finger)));
            }
        }
        if !((g.open - g.closed).abs() > 1e-6) {
            return Err(RobotError::invalid(path, field("open"), "open and closed must differ"));
        }
        let shear_data = dir.join(&g.shear_data);
        if !shear_data.is_file() {
            return Err(RobotError::invalid(path, field("shear_data"), format!("{} is not a file", shear_data.display())));
        }
        let unit = |v: [f64; 3], name: &str| {
            nalgebra::Vector3::from(v).try_normalize(1e-9).ok_or_else(|| RobotError::invalid(path, field(name), "must be a non-zero direction"))
        };
        let (approach, across) = (unit(g.approach, "approach")?, unit(g.across, "across")?);
        if approach.dot(&across).abs() > 0.1 {
            return Err(RobotError::invalid(path, field("across"), "must be across `approach` (their angle within 6° of square)"));
        }
        if !(g.pull_off >= 0.0 && g.pull_off.is_finite()) {
            return Err(RobotError::invalid(path, field("pull_off"), format!("{} N: a pull a grasp holds is a finite force >= 0", g.pull_off)));
        }
        out.push(Gripper { leg, finger, closed: g.closed, open: g.open, shear_data, approach, across, pull_off: g.pull_off });
    }
    Ok(out)
}

impl crate::RobotModel {
    /// The force/torque sensor on limb `leg`'s wrist: the first whose link is the foot
    /// link or joined to it by fixed joints; its index in `ft_sensors`, its frame in the
    /// foot link's, and the mass it carries (kg).
    pub fn wrist_sensor(&self, leg: usize) -> Option<(usize, nalgebra::Rotation3<f64>, f64)> {
        let foot = &self.legs[leg].foot_link;
        let mass = |l: &str| self.urdf.links.iter().find(|k| k.name == l).map_or(0.0, |k| k.inertial.mass.value);
        self.ft_sensors.iter().enumerate().find_map(|(k, s)| Some((k, fixed_rotation(self, foot, &s.link)?, s.carries.iter().map(|l| mass(l)).sum())))
    }

    /// The same robot with each gripper limb's inverse kinematics squaring its gripper
    /// to the surface it touches (`LegKinematics::square`): the model a climb on holds
    /// plans and controls with, so that every grasp is made at the state its adhesion
    /// was planned for.
    pub fn squaring_grippers(&self) -> crate::RobotModel {
        let mut r = self.clone();
        for g in &self.grippers {
            r.legs[g.leg].kinematics.square = Some(g.approach);
        }
        r
    }
}


/// The rotation of link `link`'s frame in link `foot`'s, if one hangs from the other
/// through fixed joints only (or they are the same link).
fn fixed_rotation(robot: &crate::RobotModel, foot: &str, link: &str) -> Option<nalgebra::Rotation3<f64>> {
    fixed_below(robot, link, foot).or_else(|| fixed_below(robot, foot, link).map(|r| r.inverse()))
}

/// The rotation of link `child`'s frame in its ancestor `ancestor`'s, up through fixed
/// joints only; `None` if a moving joint (or the root) comes first.
fn fixed_below(robot: &crate::RobotModel, child: &str, ancestor: &str) -> Option<nalgebra::Rotation3<f64>> {
    let mut r = nalgebra::Rotation3::identity();
    let mut at = child;
    while at != ancestor {
        let j = robot.urdf.joints.iter().find(|j| j.child.link == at).filter(|j| matches!(j.joint_type, urdf_rs::JointType::Fixed))?;
        let [roll, pitch, yaw] = j.origin.rpy.0;
        r = nalgebra::Rotation3::from_euler_angles(roll, pitch, yaw) * r;
        at = &j.parent.link;
    }
    Some(r)
}

