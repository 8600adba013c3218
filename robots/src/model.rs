//! `RobotModel`: a robot's URDF and `robot.toml`, loaded and validated together.

use crate::description::RobotDescription;
use crate::kinematics::LegKinematics;
use crate::servo::ServoLaw;
use crate::RobotError;
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Folder holding one sub-folder per robot, each with a `robot.toml`.
pub const ROBOTS_DIR: &str = env!("CARGO_MANIFEST_DIR");

/// The workplace's public robot descriptions (URDFs not written for chimney, read in
/// place, never copied): `$CHIMNEY_SHARED/robots`, else a `shared/robots` beside the
/// checkout or a folder above it, else `/work/shared/robots`.
pub fn shared_robots_dir() -> Option<PathBuf> {
    let from_env = std::env::var_os("CHIMNEY_SHARED").map(|d| PathBuf::from(d).join("robots"));
    let beside = Path::new(ROBOTS_DIR).ancestors().map(|a| a.join("shared/robots")).find(|p| p.is_dir());
    let workplace = Some(PathBuf::from("/work/shared/robots")).filter(|p| p.is_dir());
    from_env.or(beside).or(workplace)
}

/// The robots shipped in [`ROBOTS_DIR`], by folder name.
pub fn known_robots() -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(ROBOTS_DIR)
        .into_iter()
        .flatten()
        .flatten()
        .filter(|e| e.path().join("robot.toml").is_file())
        .filter_map(|e| e.file_name().to_str().map(str::to_owned))
        .collect();
    names.sort();
    names
}

/// Resolves a robot reference: a path to a `robot.toml` (relative to `base`), or the
/// name of a robot shipped in [`ROBOTS_DIR`].
pub fn find_robot(reference: &str, base: &Path) -> Result<PathBuf, RobotError> {
    if reference.ends_with(".toml") {
        return Ok(base.join(reference));
    }
    let path = Path::new(ROBOTS_DIR).join(reference).join("robot.toml");
    if !reference.is_empty() && !reference.contains(['/', '\\']) && path.is_file() {
        Ok(path)
    } else {
        Err(RobotError::Unknown { name: reference.to_owned(), known: known_robots() })
    }
}

/// Whether a URDF link has no mass and no inertia at all (no `<inertial>`, or one of
/// zeros): a bare frame.
pub fn massless(l: &urdf_rs::Link) -> bool {
    let i = &l.inertial.inertia;
    l.inertial.mass.value == 0.0 && [i.ixx, i.ixy, i.ixz, i.iyy, i.iyz, i.izz].iter().all(|v| *v == 0.0)
}

/// What is physically wrong with an inertia tensor about the centre of mass, if anything:
/// not finite, not positive definite, or principal moments that break the triangle
/// inequality (no body has I₁ > I₂ + I₃).
fn inertia_problem(i: &urdf_rs::Inertia, mass: f64) -> Option<String> {
    let m = nalgebra::Matrix3::new(i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz);
    if !mass.is_finite() || m.iter().any(|v| !v.is_finite()) {
        return Some("mass and inertia must be finite numbers".into());
    }
    let e = m.symmetric_eigenvalues();
    let (lo, sum) = (e.min(), e.sum());
    if !(lo > 0.0) {
        return Some(format!("the inertia is not positive definite (principal moments {:.3e}, {:.3e}, {:.3e} kg·m²)", e[0], e[1], e[2]));
    }
    // A small tolerance for the rounding of values written with few digits.
    if e.iter().any(|&p| p > (sum - p) * (1.0 + 1e-6)) {
        return Some(format!("the principal moments {:.3e}, {:.3e}, {:.3e} kg·m² break the triangle inequality (each at most the sum of the others)", e[0], e[1], e[2]));
    }
    None
}

/// One actuated joint, as the simulator and the planners see it.
#[derive(Debug, Clone)]
pub struct Joint {
    pub name: String,
    /// Servo model name, e.g. `MX-106`.
    pub servo: String,
    pub model_number: u16,
    /// Bus IDs of the servos driving the joint.
    pub ids: Vec<u8>,
    pub p_gain: u16,
    pub goal_pwm: u16,
    /// The joint-level firmware law (stiffness, damping, torque limit, backlash).
    pub law: ServoLaw,
    /// `[lower, upper]`, rad.
    pub limits: [f64; 2],
    /// Index into [`RobotModel::buses`].
    pub bus: usize,
    /// One servo's stall torque (N·m), no-load speed (rad/s), stall current (A).
    pub stall_torque: f64,
    pub no_load_speed: f64,
    pub stall_current: f64,
    /// The torque limit of the whole joint, N·m (robot.toml).
    pub torque_limit: f64,
}

/// One leg: its joints (indices into [`RobotModel::joints`]), foot and kinematics.
#[derive(Debug, Clone)]
pub struct Leg {
    pub name: String,
    pub foot: String,
    pub foot_link: String,
    pub joints: [usize; 3],
    /// Joint angles when the leg has no foothold, rad.
    pub rest: [f64; 3],
    pub kinematics: LegKinematics,
    /// The flexures of its links (robot.toml `[[structure]]`), from the body out.
    pub flexures: Vec<crate::Flexure>,
}

/// A robot: constant for the life of a run, shared by planners and the simulator.
#[derive(Debug, Clone)]
pub struct RobotModel {
    pub name: String,
    /// The `robot.toml` it was loaded from.
    pub description_path: PathBuf,
    pub urdf_path: PathBuf,
    pub urdf: urdf_rs::Robot,
    pub body_link: String,
    pub joints: Vec<Joint>,
    pub legs: Vec<Leg>,
    /// The Dynamixel buses; a robot.toml without `[[buses]]` gets one at 1 Mbps.
    pub buses: Vec<crate::BusSpec>,
    /// Sum of all link masses, kg.
    pub total_mass: f64,
}

impl RobotModel {
    /// Loads and validates `robot.toml` and the URDF it names.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, RobotError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| RobotError::Io { path: path.into(), source })?;
        let desc: RobotDescription =
            toml::from_str(&text).map_err(|e| RobotError::Toml { path: path.into(), message: e.to_string() })?;
        let urdf_path = path.parent().unwrap_or(Path::new(".")).join(&desc.urdf);
        let urdf_text =
            std::fs::read_to_string(&urdf_path).map_err(|source| RobotError::Io { path: urdf_path.clone(), source })?;
        let urdf = urdf_rs::read_from_string(&urdf_text)
            .map_err(|e| RobotError::Urdf { path: urdf_path.clone(), message: e.to_string() })?;
        Self::from_parts(path, desc, urdf_path, urdf)
    }

    /// Validates a parsed description against its URDF.
    pub fn from_parts(
        path: &Path,
        desc: RobotDescription,
        urdf_path: PathBuf,
        urdf: urdf_rs::Robot,
    ) -> Result<Self, RobotError> {
        // Every link has an inertia (rapier takes mass only from <inertial>), or is a bare
        // frame: no mass and no inertia at all (a sensor mount, a URDF's `base_link`),
        // which only a fixed joint may hold, or a moving joint together with something
        // massive fixed to it (checked below).
        let mut total_mass = 0.0;
        let bare = massless;
        for link in &urdf.links {
            if bare(link) {
                continue;
            }
            let i = &link.inertial;
            let diag = [i.inertia.ixx, i.inertia.iyy, i.inertia.izz];
            if !(i.mass.value > 0.0) || diag.iter().any(|d| !(*d > 0.0)) {
                return Err(RobotError::invalid(
                    &urdf_path,
                    format!("link `{}`", link.name),
                    "has no <inertial> with a positive mass and inertia; every link needs one",
                ));
            }
            if let Some(problem) = inertia_problem(&i.inertia, i.mass.value) {
                return Err(RobotError::invalid(&urdf_path, format!("link `{}` <inertial>", link.name), problem));
            }
            total_mass += i.mass.value;
        }
        // The joints form a tree over the links: each joint between two links that exist,
        // no link the child of two joints.
        let mut parent_of: BTreeMap<&str, &str> = BTreeMap::new();
        for j in &urdf.joints {
            for (end, link) in [("parent", &j.parent.link), ("child", &j.child.link)] {
                if !urdf.links.iter().any(|l| &l.name == link) {
                    return Err(RobotError::invalid(&urdf_path, format!("joint `{}`", j.name), format!("its {end} link `{link}` is not a link of the URDF")));
                }
            }
            if let Some(other) = parent_of.insert(j.child.link.as_str(), j.name.as_str()) {
                return Err(RobotError::invalid(
                    &urdf_path,
                    format!("link `{}`", j.child.link),
                    format!("is the child of two joints, `{other}` and `{}`: a URDF is a tree (name a closed loop in robot.toml instead)", j.name),
                ));
            }
        }
        // A moving joint must move some mass: its child, or a link fixed to it.
        let moved_mass = |start: &str| -> f64 {
            let mut stack = vec![start.to_string()];
            let mut m = 0.0;
            while let Some(l) = stack.pop() {
                m += urdf.links.iter().find(|x| x.name == l).map_or(0.0, |x| x.inertial.mass.value);
                stack.extend(urdf.joints.iter().filter(|j| j.parent.link == l && j.joint_type == urdf_rs::JointType::Fixed).map(|j| j.child.link.clone()));
            }
            m
        };
        for j in urdf.joints.iter().filter(|j| j.joint_type != urdf_rs::JointType::Fixed) {
            if !(moved_mass(&j.child.link) > 0.0) {
                return Err(RobotError::invalid(
                    &urdf_path,
                    format!("joint `{}`", j.name),
                    format!("moves link `{}`, which has no mass, nor does anything fixed to it: give it an <inertial>", j.child.link),
                ));
            }
        }
        if urdf.links.iter().any(|l| l.name == desc.body_link && bare(l)) {
            return Err(RobotError::invalid(path, "body_link", format!("`{}` is a bare frame (no <inertial>): name the link that carries the body's mass", desc.body_link)));
        }
        for b in &desc.buses {
            if !(1..=10_500_000).contains(&b.baud) {
                return Err(RobotError::invalid(path, format!("buses.{}.baud", b.name), format!("{} is not a Dynamixel baud rate (9600 to 10.5 M bit/s)", b.baud)));
            }
        }
        if !urdf.links.iter().any(|l| l.name == desc.body_link) {
            return Err(RobotError::invalid(path, "body_link", format!("`{}` is not a link of {}", desc.body_link, urdf_path.display())));
        }

        // Every actuated joint has a servo, and every servo entry a joint.
        let urdf_joints: BTreeMap<&str, &urdf_rs::Joint> = urdf.joints.iter().map(|j| (j.name.as_str(), j)).collect();
        for j in &urdf.joints {
            let actuated = matches!(j.joint_type, urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous);
            if actuated && !desc.joints.contains_key(&j.name) {
                return Err(RobotError::invalid(path, format!("joints.{}", j.name), "missing: the URDF joint has no servo"));
            }
        }
        let buses = if desc.buses.is_empty() {
            vec![crate::BusSpec { name: "bus".into(), baud: 1_000_000, return_delay_time: 0 }]
        } else {
            desc.buses.clone()
        };
        let mut ids: BTreeMap<u8, String> = BTreeMap::new();
        let mut joints = Vec::new();
        for (name, spec) in &desc.joints {
            let field = |f: &str| format!("joints.{name}.{f}");
            if !urdf_joints.contains_key(name.as_str()) {
                return Err(RobotError::invalid(path, format!("joints.{name}"), format!("no joint `{name}` in {}", urdf_path.display())));
            }
            let model = desc.servo_models.get(&spec.servo).ok_or_else(|| {
                RobotError::invalid(path, field("servo"), format!("unknown servo model `{}`; [servo_models] has {:?}", spec.servo, desc.servo_models.keys().collect::<Vec<_>>()))
            })?;
            if model.stall_torque <= 0.0 || model.no_load_speed <= 0.0 {
                return Err(RobotError::invalid(path, format!("servo_models.{}", spec.servo), "stall_torque and no_load_speed must be positive"));
            }
            if spec.ids.is_empty() {
                return Err(RobotError::invalid(path, field("ids"), "a joint needs at least one servo ID"));
            }
            for id in &spec.ids {
                if *id > 252 {
                    return Err(RobotError::invalid(path, field("ids"), format!("ID {id} is outside 0..=252")));
                }
                if let Some(other) = ids.insert(*id, name.clone()) {
                    return Err(RobotError::invalid(path, field("ids"), format!("ID {id} is already used by joint {other}")));
                }
            }
            if !(spec.limits[0] < spec.limits[1]) {
                return Err(RobotError::invalid(path, field("limits"), "lower limit must be below upper limit"));
            }
            if spec.torque_limit <= 0.0 {
                return Err(RobotError::invalid(path, field("torque_limit"), "must be positive"));
            }
            if spec.p_gain == 0 || spec.p_gain > 16383 {
                return Err(RobotError::invalid(path, field("p_gain"), "must be in 1..=16383 (Position P Gain register)"));
            }
            if !(spec.backlash >= 0.0 && spec.backlash < 0.5) {
                return Err(RobotError::invalid(path, field("backlash"), "must be a play of 0 to 0.5 rad"));
            }
            let mut law = ServoLaw::from_registers(
                spec.ids.len(),
                model.stall_torque,
                model.no_load_speed,
                spec.p_gain,
                spec.goal_pwm,
                spec.torque_limit,
            );
            law.backlash = spec.backlash;
            let bus = match &spec.bus {
                None => 0,
                Some(b) => buses.iter().position(|x| &x.name == b).ok_or_else(|| {
                    RobotError::invalid(path, field("bus"), format!("no [[buses]] entry named `{b}`"))
                })?,
            };
            joints.push(Joint {
                bus,
                stall_torque: model.stall_torque,
                no_load_speed: model.no_load_speed,
                stall_current: model.stall_current,
                torque_limit: spec.torque_limit,
                name: name.clone(),
                servo: spec.servo.clone(),
                model_number: model.model_number,
                ids: spec.ids.clone(),
                p_gain: spec.p_gain,
                goal_pwm: spec.goal_pwm,
                law,
                limits: spec.limits,
            });
        }

        let mut legs = Vec::new();
        for (i, spec) in desc.legs.iter().enumerate() {
            let field = format!("legs[{i}] ({})", spec.name);
            let mut idx = [0usize; 3];
            for k in 0..3 {
                idx[k] = joints.iter().position(|j| j.name == spec.joints[k]).ok_or_else(|| {
                    RobotError::invalid(path, format!("{field}.joints"), format!("`{}` is not in [joints]", spec.joints[k]))
                })?;
            }
            let kinematics = leg_kinematics(path, &urdf_path, &urdf, &field, spec, &idx, &joints, &desc.body_link)?;
            legs.push(Leg {
                name: spec.name.clone(),
                foot: spec.foot.clone(),
                foot_link: spec.foot_link.clone(),
                joints: idx,
                rest: spec.rest,
                kinematics,
                flexures: Vec::new(),
            });
        }
        if legs.is_empty() {
            return Err(RobotError::invalid(path, "legs", "a robot needs at least one leg"));
        }
        for (i, s) in desc.structure.iter().enumerate() {
            let field = |f: &str| format!("structure[{i}].{f}");
            let place = desc.legs.iter().enumerate().find_map(|(l, spec)| {
                spec.joints.iter().position(|jn| urdf_joints[jn.as_str()].child.link == s.link).map(|k| (l, k))
            });
            let Some((leg, segment)) = place else {
                return Err(RobotError::invalid(path, field("link"), format!("`{}` is not a link of any leg (the child of a leg's joint)", s.link)));
            };
            if legs[leg].flexures.iter().any(|f| f.link == s.link) {
                return Err(RobotError::invalid(path, field("link"), format!("`{}` already has a flexure: one a link", s.link)));
            }
            if !s.at.iter().all(|x| x.is_finite()) {
                return Err(RobotError::invalid(path, field("at"), "must be a finite point"));
            }
            let axis = Vector3::from(s.axis);
            if !(axis.norm() > 1e-9) || !axis.iter().all(|x| x.is_finite()) {
                return Err(RobotError::invalid(path, field("axis"), "must be a finite, non-zero vector"));
            }
            if !(s.stiffness > 0.0 && s.stiffness.is_finite()) {
                return Err(RobotError::invalid(path, field("stiffness"), "must be a positive stiffness, N·m/rad"));
            }
            let damping = s.damping.unwrap_or(1e-3 * s.stiffness);
            if !(damping >= 0.0 && damping.is_finite()) {
                return Err(RobotError::invalid(path, field("damping"), "must be zero or positive, N·m·s/rad"));
            }
            let f = crate::Flexure { link: s.link.clone(), segment, at: Vector3::from(s.at), axis: nalgebra::Unit::new_normalize(axis), stiffness: s.stiffness, damping };
            legs[leg].flexures.push(f);
            legs[leg].flexures.sort_by_key(|f| f.segment);
        }

        Ok(RobotModel {
            name: desc.name,
            description_path: path.to_path_buf(),
            urdf_path,
            urdf,
            body_link: desc.body_link,
            joints,
            legs,
            buses,
            total_mass,
        })
    }

    /// Index of a joint by name.
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }

    /// Mass of the body link, kg, and its centre of mass in the body frame, m.
    pub fn body_inertial(&self) -> (f64, nalgebra::Point3<f64>) {
        let l = self.urdf.links.iter().find(|l| l.name == self.body_link).expect("validated");
        let o = &l.inertial.origin.xyz;
        (l.inertial.mass.value, nalgebra::Point3::new(o[0], o[1], o[2]))
    }

    /// Centre of mass of the whole robot in the body frame, m, with every joint at `q`
    /// (per [`RobotModel::joints`]).
    pub fn center_of_mass(&self, q: &[f64]) -> nalgebra::Point3<f64> {
        let (mb, cb) = self.body_inertial();
        let mut sum = cb.coords * mb;
        for leg in &self.legs {
            let ql = leg.joints.map(|j| q[j]);
            let coms = leg.kinematics.link_centers_of_mass(&ql);
            for k in 0..3 {
                sum += coms[k].coords * leg.kinematics.link_masses[k];
            }
        }
        nalgebra::Point3::from(sum / self.total_mass)
    }

    /// Joint stiffnesses of a leg, `k = diag(k_i)` of eq 4.6, N·m/rad.
    pub fn leg_joint_stiffness(&self, leg: usize) -> [f64; 3] {
        self.legs[leg].joints.map(|j| self.joints[j].law.stiffness)
    }
}

fn pose(o: &urdf_rs::Pose) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(o.xyz[0], o.xyz[1], o.xyz[2]),
        UnitQuaternion::from_euler_angles(o.rpy[0], o.rpy[1], o.rpy[2]),
    )
}

/// Reads a leg's geometry from the URDF and checks it has the coxa-femur-tibia shape
/// the analytic kinematics assume.
#[allow(clippy::too_many_arguments)]
fn leg_kinematics(
    path: &Path,
    urdf_path: &Path,
    urdf: &urdf_rs::Robot,
    field: &str,
    spec: &crate::LegSpec,
    idx: &[usize; 3],
    joints: &[Joint],
    body: &str,
) -> Result<LegKinematics, RobotError> {
    let bad = |what: String| RobotError::invalid(urdf_path, field, what);
    let uj: Vec<&urdf_rs::Joint> = spec
        .joints
        .iter()
        .map(|n| urdf.joints.iter().find(|j| &j.name == n).expect("checked above"))
        .collect();
    if uj[0].parent.link != body {
        return Err(bad(format!("joint {} must hang from the body link `{body}`", uj[0].name)));
    }
    for k in 1..3 {
        if uj[k].parent.link != uj[k - 1].child.link {
            return Err(bad(format!("joint {} must follow joint {}", uj[k].name, uj[k - 1].name)));
        }
    }
    if uj[2].child.link != spec.foot_link {
        return Err(RobotError::invalid(path, format!("{field}.foot_link"), format!("`{}` is not the child of {}", spec.foot_link, uj[2].name)));
    }
    let axis = |j: &urdf_rs::Joint, want: usize| -> Result<f64, RobotError> {
        let a = Vector3::new(j.axis.xyz[0], j.axis.xyz[1], j.axis.xyz[2]);
        let n = a.norm();
        if n < 1e-9 || (a[want].abs() / n - 1.0).abs() > 1e-6 {
            return Err(bad(format!("joint {} axis must be ±{} for the analytic leg kinematics", j.name, ["x", "y", "z"][want])));
        }
        Ok(a[want].signum())
    };
    let along_x = |j: &urdf_rs::Joint| -> Result<f64, RobotError> {
        let o = &j.origin;
        if o.xyz[1].abs() > 1e-9 || o.xyz[2].abs() > 1e-9 || o.rpy.iter().any(|r| r.abs() > 1e-9) || o.xyz[0] <= 0.0 {
            return Err(bad(format!("joint {} origin must be a pure +x offset from the previous joint", j.name)));
        }
        Ok(o.xyz[0])
    };
    let axis_sign = [axis(uj[0], 2)?, axis(uj[1], 1)?, axis(uj[2], 1)?];
    let coxa = along_x(uj[1])?;
    let femur = along_x(uj[2])?;
    let foot_link = urdf.links.iter().find(|l| l.name == spec.foot_link).expect("child link exists");
    let foot = foot_link
        .collision
        .iter()
        .find(|c| c.name.as_deref() == Some(spec.foot.as_str()))
        .ok_or_else(|| RobotError::invalid(path, format!("{field}.foot"), format!("link `{}` has no <collision name=\"{}\">", spec.foot_link, spec.foot)))?;
    let radius = match foot.geometry {
        urdf_rs::Geometry::Sphere { radius } if radius > 0.0 => radius,
        _ => return Err(bad(format!("foot `{}` must be a sphere", spec.foot))),
    };
    let o = &foot.origin;
    if o.xyz[1].abs() > 1e-9 || o.xyz[2].abs() > 1e-9 || o.xyz[0] <= 0.0 {
        return Err(bad(format!("foot `{}` must sit on the +x axis of `{}`", spec.foot, spec.foot_link)));
    }
    let inertial = |link: &str| {
        let l = urdf.links.iter().find(|l| l.name == link).expect("joint child exists");
        let o = &l.inertial.origin.xyz;
        (l.inertial.mass.value, Vector3::new(o[0], o[1], o[2]))
    };
    let (m0, c0) = inertial(&uj[0].child.link);
    let (m1, c1) = inertial(&uj[1].child.link);
    let (m2, c2) = inertial(&uj[2].child.link);
    Ok(LegKinematics {
        link_masses: [m0, m1, m2],
        link_coms: [c0, c1, c2],
        name: spec.name.clone(),
        hip: pose(&uj[0].origin),
        axis_sign,
        lengths: [coxa, femur, o.xyz[0]],
        foot_radius: radius,
        joint_names: idx.map(|j| joints[j].name.clone()),
        limits: idx.map(|j| joints[j].limits),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn silvia() -> RobotModel {
        RobotModel::load(find_robot("silvia", Path::new(".")).unwrap()).unwrap()
    }

    #[test]
    fn silvia_matches_table_3_1() {
        let r = silvia();
        assert_eq!(r.legs.len(), 6);
        assert_eq!(r.joints.len(), 18);
        assert!((r.total_mass - 10.3).abs() < 1e-9, "{}", r.total_mass);
        for leg in &r.legs {
            let [c, f, t] = leg.kinematics.lengths;
            assert_eq!((c, f, t), (0.057, 0.195, 0.375));
            assert!((leg.kinematics.foot_radius - 0.015).abs() < 1e-12);
        }
        let ids: std::collections::BTreeSet<u8> = r.joints.iter().flat_map(|j| j.ids.clone()).collect();
        assert_eq!(ids.len(), 36);
        for j in &r.joints {
            assert!((100.0..=150.0).contains(&j.law.stiffness), "{} {}", j.name, j.law.stiffness);
            assert_eq!(j.law.torque_max, 25.0);
        }
    }

    #[test]
    fn unknown_robot_lists_the_known_ones() {
        let e = find_robot("hexapod9000", Path::new(".")).unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains("hexapod9000") && msg.contains("silvia"), "{msg}");
    }

    #[test]
    fn a_link_without_inertia_is_rejected() {
        let dir = Path::new(ROBOTS_DIR).join("silvia");
        let urdf = std::fs::read_to_string(dir.join("silvia.urdf")).unwrap();
        let start = urdf.find("<link name=\"LF_tibia\">").unwrap();
        let i0 = start + urdf[start..].find("<inertial>").unwrap();
        let i1 = i0 + urdf[i0..].find("</inertial>").unwrap() + "</inertial>".len();
        let broken = format!("{}{}", &urdf[..i0], &urdf[i1..]);
        let robot = urdf_rs::read_from_string(&broken).unwrap();
        let text = std::fs::read_to_string(dir.join("robot.toml")).unwrap();
        let desc = toml::from_str(&text).unwrap();
        let e = RobotModel::from_parts(&dir.join("robot.toml"), desc, dir.join("silvia.urdf"), robot).unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains("silvia.urdf") && msg.contains("LF_tibia") && msg.contains("inertial"), "{msg}");
    }

    #[test]
    fn duplicate_ids_are_rejected() {
        let dir = Path::new(ROBOTS_DIR).join("silvia");
        let text = std::fs::read_to_string(dir.join("robot.toml")).unwrap().replacen("ids = [3, 4]", "ids = [1, 4]", 1);
        let desc = toml::from_str(&text).unwrap();
        let urdf = urdf_rs::read_file(dir.join("silvia.urdf")).unwrap();
        let msg = RobotModel::from_parts(&dir.join("robot.toml"), desc, dir.join("silvia.urdf"), urdf).unwrap_err().to_string();
        assert!(msg.contains("ID 1 is already used"), "{msg}");
    }
}
