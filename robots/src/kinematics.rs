//! The kinematics of one leg (a limb from the body to a foot): any serial chain of the
//! URDF, with any number of revolute or prismatic joints and `<mimic>` joints (issue
//! #12's general limbs, built on [`Chain`]), and the SiLVIA leg's closed-form inverse
//! (coxa yaw, femur pitch, tibia pitch, dissertation section 3.1) as a fast path where
//! a leg has that shape.
//!
//! All positions are in the body frame. The Jacobian is taken at the foot's contact
//! point, not at the centre of the foot sphere: the sphere radius adds a lever arm
//! (rapier-notes.md: 2-5 % of the force otherwise).
//!
//! Joint-space quantities (angles, torques, stiffnesses) are slices of the leg's
//! coordinates, one per actuated joint in chain order; Cartesian ones stay 3-vectors.

use crate::chain::{Chain, IkSettings, Motion};
use crate::linkage::Linkage;
use crate::RobotError;
use nalgebra::{DMatrix, DVector, Isometry3, Matrix3xX, Point3, Translation3, Unit, UnitQuaternion, Vector3};

/// Kinematic and mass parameters of one leg, read from the URDF.
#[derive(Debug, Clone)]
pub struct LegKinematics {
    pub name: String,
    /// The chain from the body link to the foot link.
    pub chain: Chain,
    /// Foot-sphere centre in the foot link's frame, m, and its radius, m.
    pub foot_point: Point3<f64>,
    pub foot_radius: f64,
    /// The leg's coordinates (actuated joints, mimic joints left out), from the body:
    /// names and limits `[lower, upper]` (rad or m, robot.toml's).
    pub joint_names: Vec<String>,
    pub limits: Vec<[f64; 2]>,
    /// For each joint of the chain (mimic joints included): the mass that moves with it
    /// (its child link and every link fixed to that), kg, and that mass's centre in the
    /// child link's frame, m.
    pub link_masses: Vec<f64>,
    pub link_coms: Vec<Vector3<f64>>,
    /// The posture whose branch the numerical inverse keeps (knee up, ...), rad.
    pub reference: Vec<f64>,
    /// Settings of the numerical inverse.
    pub ik: IkSettings,
    /// The closed form, where the leg has SiLVIA's shape.
    pub analytic: Option<Analytic>,
    /// The leg's closed linkage, when robot.toml names loop closures in it: `chain` is
    /// then its chain to the foot, whose coordinates may be passive joints, and the leg's
    /// coordinates are the linkage's actuated ones.
    pub linkage: Option<Linkage>,
    /// A gripper's approach axis (foot link frame) when the limb grasps: then every
    /// contact's inverse kinematics ([`LegKinematics::inverse_contact`]) also turns it
    /// along the contact direction, the gripper square to its surface (α = β = 0 of
    /// section 3.4). `None`: a foot, placed by its position alone. See
    /// `RobotModel::squaring_grippers`.
    pub square: Option<Vector3<f64>>,
    /// `chain.coordinate_of()`, kept: the coordinate each chain joint moves with.
    coordinate_of: Vec<(usize, f64)>,
}

/// SiLVIA's leg in closed form: a coxa about ±z at `hip`, then femur and tibia about ±y,
/// each a pure +x offset from the joint before, the foot on the tibia's +x axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Analytic {
    /// Pose of the coxa joint frame in the body frame (the hip).
    pub hip: Isometry3<f64>,
    /// Sign of each joint axis: coxa about `sign·z`, femur and tibia about `sign·y`.
    pub axis_sign: [f64; 3],
    /// Coxa, femur and tibia lengths (the last to the foot-sphere centre), m.
    pub lengths: [f64; 3],
}

/// Position and axis of each chain joint, and the foot-sphere centre, in the body frame.
#[derive(Debug, Clone)]
pub struct LegFrames {
    pub joint_origins: Vec<Point3<f64>>,
    pub joint_axes: Vec<Vector3<f64>>,
    /// How each joint moves.
    pub motions: Vec<Motion>,
    pub foot_center: Point3<f64>,
    /// Pose of the foot link in the body frame.
    pub foot_link: Isometry3<f64>,
    /// Pose of each joint's child link frame in the body frame (straight, before any
    /// flexure of that link bends).
    pub links: Vec<Isometry3<f64>>,
    /// A closed linkage's `∂(chain coordinates)/∂(leg coordinates)` at these frames (see
    /// [`Linkage`]); `None` for a serial leg, whose chain coordinates are its own.
    pub actuation: Option<DMatrix<f64>>,
}

/// The contact force `f` whose joint torques `Jᵀf` are `tau` (eq 4.3 solved for `f`):
/// exact for a leg of three joints, least squares for more (the torques a redundant
/// leg's springs put in `Jᵀ`'s null space hold no force); `None` at a singular posture.
pub fn force_from_torques(jacobian: &Matrix3xX<f64>, tau: &DVector<f64>) -> Option<Vector3<f64>> {
    let jjt = jacobian * jacobian.transpose();
    let f = jjt.try_inverse()? * (jacobian * tau);
    f.iter().all(|x| x.is_finite()).then_some(f)
}

impl Analytic {
    /// The closed form of `chain` with its foot at `foot_point`, if it has SiLVIA's shape.
    pub fn recognise(chain: &Chain, foot_point: &Point3<f64>) -> Option<Analytic> {
        let j = &chain.joints;
        if j.len() != 3 || j.iter().any(|j| j.motion != Motion::Revolute || j.mimic.is_some()) {
            return None;
        }
        let sign = |a: &Unit<Vector3<f64>>, want: usize| -> Option<f64> { ((a[want].abs() - 1.0).abs() < 1e-9).then(|| a[want].signum()) };
        let along_x = |o: &Isometry3<f64>| -> Option<f64> {
            let t = o.translation.vector;
            (t.y.abs() < 1e-12 && t.z.abs() < 1e-12 && t.x > 0.0 && o.rotation.angle() < 1e-12).then_some(t.x)
        };
        let tip = &chain.tip_offset;
        if tip.translation.vector.norm() > 1e-12 || tip.rotation.angle() > 1e-12 {
            return None;
        }
        let foot = (foot_point.y.abs() < 1e-12 && foot_point.z.abs() < 1e-12 && foot_point.x > 0.0).then_some(foot_point.x)?;
        Some(Analytic {
            hip: j[0].origin,
            axis_sign: [sign(&j[0].axis, 2)?, sign(&j[1].axis, 1)?, sign(&j[2].axis, 1)?],
            lengths: [along_x(&j[1].origin)?, along_x(&j[2].origin)?, foot],
        })
    }

    /// The foot-sphere centre (body frame, m) at joint angles `q`, in closed form.
    pub fn foot_center(&self, q: &[f64]) -> Point3<f64> {
        let [c, f, t] = self.lengths;
        let s = self.axis_sign;
        let turn = |axis: Vector3<f64>, a: f64| UnitQuaternion::from_axis_angle(&Unit::new_unchecked(axis), a);
        let x = |l: f64| Translation3::new(l, 0.0, 0.0);
        let pose = self.hip * turn(Vector3::z(), s[0] * q[0]) * x(c) * turn(Vector3::y(), s[1] * q[1]) * x(f) * turn(Vector3::y(), s[2] * q[2]) * x(t);
        pose * Point3::origin()
    }

    /// Joint angles for the foot-sphere centre (body frame, m), knee up.
    fn inverse(&self, leg: &LegKinematics, foot_center: &Point3<f64>) -> Result<Vec<f64>, RobotError> {
        let [c, f, t] = self.lengths;
        let p = self.hip.inverse() * foot_center;
        let s = self.axis_sign;
        // Coxa: yaw about s0·z points the leg plane at the target.
        let q0 = s[0] * p.y.atan2(p.x);
        let rho = (p.x * p.x + p.y * p.y).sqrt() - c;
        let down = -p.z;
        let d2 = rho * rho + down * down;
        let dist = d2.sqrt();
        let (min_reach, max_reach) = ((f - t).abs(), f + t);
        if dist > max_reach || dist < min_reach {
            return Err(RobotError::OutOfReach {
                leg: leg.name.clone(),
                target: [foot_center.x, foot_center.y, foot_center.z],
                distance: dist,
                min_reach,
                max_reach,
            });
        }
        // Planar two-link, angles measured downward from the leg's horizontal.
        let cos_knee = ((d2 - f * f - t * t) / (2.0 * f * t)).clamp(-1.0, 1.0);
        let knee = cos_knee.acos(); // > 0: tibia below the femur line (knee up)
        let femur = down.atan2(rho) - (t * knee.sin()).atan2(f + t * knee.cos());
        // A rotation by +θ about +y turns x toward −z (downward).
        let q = vec![q0, s[1] * femur, s[2] * knee];
        leg.check_limits(&q)?;
        Ok(q)
    }
}

impl LegKinematics {
    /// The leg of `chain` (body link to foot link) with its foot sphere at `foot_point`
    /// (foot link frame) of `foot_radius`; `limits` per coordinate (robot.toml's, which
    /// replace the URDF's in the inverse), `masses` per chain joint as
    /// [`LegKinematics::link_masses`], `reference` the posture whose branch it keeps.
    pub fn new(
        name: &str,
        mut chain: Chain,
        foot_point: Point3<f64>,
        foot_radius: f64,
        limits: Vec<[f64; 2]>,
        masses: Vec<(f64, Vector3<f64>)>,
        reference: Vec<f64>,
    ) -> LegKinematics {
        let mut k = 0;
        for j in chain.joints.iter_mut().filter(|j| j.mimic.is_none()) {
            j.limits = limits[k];
            k += 1;
        }
        let analytic = Analytic::recognise(&chain, &foot_point);
        LegKinematics {
            coordinate_of: chain.coordinate_of(),
            name: name.into(),
            joint_names: chain.coordinates().iter().map(|j| j.name.clone()).collect(),
            link_masses: masses.iter().map(|m| m.0).collect(),
            link_coms: masses.iter().map(|m| m.1).collect(),
            chain,
            foot_point,
            foot_radius,
            limits,
            reference,
            ik: IkSettings::default(),
            analytic,
            linkage: None,
            square: None,
        }
    }

    /// The leg of a closed `linkage` (its `chains[0]` to the foot), with its foot sphere
    /// at `foot_point` (foot link frame) of `foot_radius`, `limits` and `reference` per
    /// actuated coordinate: as [`LegKinematics::new`], with no closed form.
    pub fn closed(name: &str, linkage: Linkage, foot_point: Point3<f64>, foot_radius: f64, limits: Vec<[f64; 2]>, reference: Vec<f64>) -> LegKinematics {
        let chain = linkage.chains[0].clone();
        let masses: Vec<(f64, Vector3<f64>)> = vec![(0.0, Vector3::zeros()); chain.joints.len()];
        let mut leg = LegKinematics::new(name, chain, foot_point, foot_radius, vec![[f64::NEG_INFINITY, f64::INFINITY]; linkage.chains[0].dof()], masses, reference);
        leg.joint_names = linkage.actuated.iter().map(|&k| linkage.coordinates[k].clone()).collect();
        leg.limits = limits;
        leg.analytic = None;
        leg.linkage = Some(linkage);
        leg
    }

    /// Number of coordinates (actuated joints).
    pub fn dof(&self) -> usize {
        self.limits.len()
    }

    /// Frames of the joints and the foot centre at joint angles `q` (rad).
    pub fn frames(&self, q: &[f64]) -> LegFrames {
        self.frames_bent(q, &[], &[])
    }

    /// Frames at joint angles `q` with the links' `flexures` bent by `bend` (rad, one
    /// per flexure): beyond a flexure, its link turns about its axis through its point.
    /// `links` are the links' own (near) frames; `foot_link` is the foot's, bent.
    pub fn frames_bent(&self, q: &[f64], flexures: &[crate::Flexure], bend: &[f64]) -> LegFrames {
        let n = self.chain.joints.len();
        let (values, actuation) = match &self.linkage {
            None => (self.chain.joint_values(q), None),
            Some(l) => match l.assembly(q) {
                Some(x) => (self.chain.joint_values(&l.chain_coordinates(0, &x.0)), Some(l.chain_actuation(0, &x.1))),
                // Beyond the linkage's workspace: no posture.
                None => (vec![f64::NAN; n], Some(DMatrix::from_element(self.chain.dof(), self.dof(), f64::NAN))),
            },
        };
        let mut fr = LegFrames {
            joint_origins: Vec::with_capacity(n),
            joint_axes: Vec::with_capacity(n),
            motions: Vec::with_capacity(n),
            foot_center: Point3::origin(),
            foot_link: Isometry3::identity(),
            links: Vec::with_capacity(n),
            actuation,
        };
        let mut t = Isometry3::identity();
        for (s, (j, v)) in self.chain.joints.iter().zip(values).enumerate() {
            t *= j.origin;
            fr.joint_origins.push(t * Point3::origin());
            fr.joint_axes.push(t.rotation * j.axis.into_inner());
            fr.motions.push(j.motion);
            t *= match j.motion {
                Motion::Revolute => Isometry3::from_parts(Translation3::identity(), UnitQuaternion::from_axis_angle(&j.axis, v)),
                Motion::Prismatic => Isometry3::from_parts(Translation3::from(j.axis.into_inner() * v), UnitQuaternion::identity()),
            };
            fr.links.push(t);
            if let Some((fl, &b)) = flexures.iter().zip(bend).find(|(fl, _)| fl.segment == s) {
                let turn = Isometry3::from_parts(Translation3::identity(), UnitQuaternion::from_axis_angle(&fl.axis, b));
                t = t * Translation3::from(fl.at) * turn * Translation3::from(-fl.at);
            }
        }
        fr.foot_link = t * self.chain.tip_offset;
        fr.foot_center = fr.foot_link * self.foot_point;
        fr
    }

    /// The 3×N Jacobian of the point `p` (body frame) moving with the chain's joints up
    /// to `upto` (all of them: `usize::MAX`), at frames `fr`: column `a × (p − o)` of a
    /// revolute joint, `a` of a prismatic one, a mimic joint's added to its master's
    /// times its multiplier.
    pub fn point_jacobian(&self, fr: &LegFrames, p: &Point3<f64>, upto: usize) -> Matrix3xX<f64> {
        let mut jac = Matrix3xX::zeros(self.chain.dof());
        for (s, &(c, m)) in self.coordinate_of.iter().enumerate().take(upto.saturating_add(1)) {
            let a = fr.joint_axes[s];
            let col = match fr.motions[s] {
                Motion::Revolute => a.cross(&(p - fr.joint_origins[s])),
                Motion::Prismatic => a,
            };
            let mut dst = jac.column_mut(c);
            dst += col * m;
        }
        match &fr.actuation {
            None => jac,
            Some(s) => jac * s,
        }
    }

    /// The 3×N angular Jacobian of the chain's link after joint `upto` (all of them:
    /// `usize::MAX`) at frames `fr`: its angular velocity `ω = Σ a_k θ̇_k` over the revolute
    /// joints (a prismatic one turns nothing), a mimic joint's added to its master's
    /// times its multiplier, through a linkage's actuation map as
    /// [`Self::point_jacobian`]. A vector `v` fixed in that link moves as `ω × v`.
    pub fn angular_jacobian(&self, fr: &LegFrames, upto: usize) -> Matrix3xX<f64> {
        let mut jac = Matrix3xX::zeros(self.chain.dof());
        for (s, &(c, m)) in self.coordinate_of.iter().enumerate().take(upto.saturating_add(1)) {
            if fr.motions[s] == Motion::Revolute {
                let mut dst = jac.column_mut(c);
                dst += fr.joint_axes[s] * m;
            }
        }
        match &fr.actuation {
            None => jac,
            Some(s) => jac * s,
        }
    }

    /// Forward kinematics: the foot-sphere centre in the body frame, m.
    pub fn foot_center(&self, q: &[f64]) -> Point3<f64> {
        self.frames(q).foot_center
    }

    /// The contact point: the point of the foot sphere in direction `toward_contact`
    /// (a unit vector in the body frame, e.g. minus the wall normal).
    pub fn contact_point(&self, q: &[f64], toward_contact: &Vector3<f64>) -> Point3<f64> {
        self.foot_center(q) + toward_contact.normalize() * self.foot_radius
    }

    /// The 3×N Jacobian `dp/dq` of the contact point (a material point of the foot
    /// sphere, in direction `toward_contact` from its centre): eq 4.2 `δX = J δθ`, and
    /// eq 4.3 `τ = Jᵀ f`.
    pub fn contact_jacobian(&self, q: &[f64], toward_contact: &Vector3<f64>) -> Matrix3xX<f64> {
        let fr = self.frames(q);
        let p = fr.foot_center + toward_contact.normalize() * self.foot_radius;
        self.point_jacobian(&fr, &p, usize::MAX)
    }

    /// Centres of mass of what each chain joint moves, in the body frame, m.
    pub fn link_centers_of_mass(&self, q: &[f64]) -> Vec<Point3<f64>> {
        let fr = self.frames(q);
        fr.links.iter().zip(&self.link_coms).map(|(l, c)| l * Point3::from(*c)).collect()
    }

    /// Generalized gravity force on the leg's joints (N·m, or N for a prismatic one) for
    /// gravity `g` given in the body frame (m/s²): `τ_g = Σ_l J_lᵀ m_l g`, `J_l` the
    /// Jacobian of mass `l`'s centre through the joints it hangs from. The joint springs
    /// must supply `−τ_g` to hold the leg's own weight.
    pub fn gravity_torque(&self, q: &[f64], g: &Vector3<f64>) -> DVector<f64> {
        if let Some(l) = &self.linkage {
            return match l.assembly(q) {
                Some(x) => l.gravity_torque_with(&x.0, &x.1, g),
                None => DVector::from_element(self.dof(), f64::NAN),
            };
        }
        let fr = self.frames(q);
        let mut tau = DVector::zeros(self.dof());
        for (l, (link, (m, c))) in fr.links.iter().zip(self.link_masses.iter().zip(&self.link_coms)).enumerate() {
            let com = link * Point3::from(*c);
            tau += self.point_jacobian(&fr, &com, l).transpose() * (g * *m);
        }
        tau
    }

    /// Whether `q` is inside the limits, as an error naming the joint when not.
    fn check_limits(&self, q: &[f64]) -> Result<(), RobotError> {
        for (k, v) in q.iter().enumerate() {
            let [lo, hi] = self.limits[k];
            if *v < lo || *v > hi {
                return Err(RobotError::JointLimit { leg: self.name.clone(), joint: self.joint_names[k].clone(), angle: *v, lower: lo, upper: hi });
            }
        }
        Ok(())
    }

    /// Inverse kinematics for the foot-sphere centre (body frame, m): the closed form
    /// where the leg has SiLVIA's shape (knee up), else [`Self::inverse_numerical`] from
    /// the leg's reference posture.
    pub fn inverse(&self, foot_center: &Point3<f64>) -> Result<Vec<f64>, RobotError> {
        match &self.analytic {
            Some(a) => a.inverse(self, foot_center),
            None => self.inverse_numerical(foot_center, &self.reference),
        }
    }

    /// The numerical inverse (Levenberg-Marquardt from `reference` and spread seeds,
    /// inside the limits, the solution nearest `reference`; [`Chain::inverse`]).
    pub fn inverse_numerical(&self, foot_center: &Point3<f64>, reference: &[f64]) -> Result<Vec<f64>, RobotError> {
        self.inverse_point(foot_center, &self.foot_point, reference)
    }

    /// Inverse kinematics for a point of the foot link: the joint angles that put `at`
    /// (foot link frame) on `target` (body frame), nearest `reference` (the numerical
    /// inverse, any leg). With `at` the material point that touched the ground or a wall
    /// ([`Self::material_contact_point`]) this is where a foot that holds by friction,
    /// rolling on its sphere rather than sliding, has its joints once the body moves.
    pub fn inverse_point(&self, target: &Point3<f64>, at: &Point3<f64>, reference: &[f64]) -> Result<Vec<f64>, RobotError> {
        if self.linkage.is_none() {
            return self.chain.inverse(&self.name, target, at, reference, &self.ik);
        }
        let point = |q: &[f64]| self.frames(q).foot_link * at;
        let jacobian = |q: &[f64]| -> DMatrix<f64> {
            let fr = self.frames(q);
            let j = self.point_jacobian(&fr, &(fr.foot_link * at), usize::MAX);
            DMatrix::from_column_slice(3, j.ncols(), j.as_slice())
        };
        crate::chain::levenberg_marquardt(&self.name, &self.limits, target, &point, &jacobian, reference, &self.ik)
    }

    /// The material point of the foot (foot link frame) that touches in direction
    /// `toward_contact` (body frame) at joint angles `q`.
    pub fn material_contact_point(&self, q: &[f64], toward_contact: &Vector3<f64>) -> Point3<f64> {
        let fr = self.frames(q);
        fr.foot_link.inverse() * (fr.foot_center + toward_contact.normalize() * self.foot_radius)
    }

    /// Each mass of the leg (kg) with its centre (body frame, m) at joint angles `q`:
    /// what each chain joint moves, and for a closed linkage every link of its loops.
    pub fn mass_points(&self, q: &[f64]) -> Vec<(f64, Point3<f64>)> {
        match &self.linkage {
            None => self.link_masses.iter().copied().zip(self.link_centers_of_mass(q)).collect(),
            Some(l) => l.assemble(q).map(|u| l.mass_points(&u)).unwrap_or_default(),
        }
    }

    /// Inverse kinematics for a contact point: the foot touches `contact` with its
    /// sphere surface in direction `toward_contact` from its centre. A squared gripper
    /// is also turned along `toward_contact`, the solution nearest the reference
    /// posture ([`LegKinematics::reach_square`]).
    pub fn inverse_contact(&self, contact: &Point3<f64>, toward_contact: &Vector3<f64>) -> Result<Vec<f64>, RobotError> {
        let (center, toward) = self.center_touching(contact, toward_contact);
        match &self.square {
            None => self.inverse(&center),
            Some(axis) => self.reach_square(&center, axis, &toward, None),
        }
    }

    /// The foot centre that touches `contact` in direction `toward_contact`, and that
    /// direction as a unit vector.
    fn center_touching(&self, contact: &Point3<f64>, toward_contact: &Vector3<f64>) -> (Point3<f64>, Vector3<f64>) {
        let toward = toward_contact.normalize();
        (contact - toward * self.foot_radius, toward)
    }

    /// Inverse kinematics for a contact point given in the world: the joint angles that
    /// put the foot on `contact` (world frame), touching it in direction `toward_contact`
    /// (world) from the foot centre, with the body at pose `body` (world from body).
    pub fn reach_in(&self, body: &Isometry3<f64>, contact: &Point3<f64>, toward_contact: &Vector3<f64>) -> Result<Vec<f64>, RobotError> {
        let inv = body.inverse();
        self.inverse_contact(&(inv * contact), &(inv.rotation * toward_contact))
    }

    /// [`Self::reach_in`] for a controller tracking its target from its last solution
    /// `warm`: a squared gripper's reach converged to [`TRACKING`] rather than 1e-9 rad,
    /// an error where it cannot meet the target from there ([`Self::track_square`]).
    pub fn reach_in_from(&self, body: &Isometry3<f64>, contact: &Point3<f64>, toward_contact: &Vector3<f64>, warm: Option<&[f64]>) -> Result<Vec<f64>, RobotError> {
        let inv = body.inverse();
        let (center, toward) = self.center_touching(&(inv * contact), &(inv.rotation * toward_contact));
        match &self.square {
            None => self.inverse(&center),
            Some(axis) => self.track_square(&center, axis, &toward, warm, TRACKING),
        }
    }
}

/// How near a tracking reach's goals are to the exact ones, rad: a thousandth of a
/// Dynamixel's position step (2π/4096 = 1.5e-3 rad), so that the goal a servo is sent
/// is the exact one's but where the two round to neighbouring steps.
pub const TRACKING: f64 = 1e-6;

#[cfg(test)]
mod tests {
    use super::*;

    /// A SiLVIA-shaped leg from a URDF written here: hip at (0.1, 0.2, 0) turned 0.7 rad.
    fn leg() -> LegKinematics {
        let urdf = r#"<robot name="t">
          <link name="body"/><link name="coxa"/><link name="femur"/><link name="tibia"/>
          <joint name="a" type="revolute"><parent link="body"/><child link="coxa"/>
            <origin xyz="0.1 0.2 0" rpy="0 0 0.7"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
          <joint name="b" type="revolute"><parent link="coxa"/><child link="femur"/>
            <origin xyz="0.057 0 0"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
          <joint name="c" type="revolute"><parent link="femur"/><child link="tibia"/>
            <origin xyz="0.195 0 0"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
        </robot>"#;
        let robot = urdf_rs::read_from_string(urdf).unwrap();
        let chain = Chain::from_urdf(&robot, std::path::Path::new("t.urdf"), "body", "tibia").unwrap();
        let masses = vec![(0.4, Vector3::new(0.03, 0.0, 0.0)), (0.45, Vector3::new(0.12, 0.0, 0.0)), (0.25, Vector3::new(0.15, 0.0, 0.0))];
        LegKinematics::new("T", chain, Point3::new(0.375, 0.0, 0.0), 0.015, vec![[-3.0, 3.0]; 3], masses, vec![0.0, -1.2, 2.4])
    }

    #[test]
    fn the_silvia_shape_is_recognised() {
        let l = leg();
        let a = l.analytic.expect("SiLVIA's shape");
        assert_eq!(a.lengths, [0.057, 0.195, 0.375]);
        assert_eq!(a.axis_sign, [1.0; 3]);
    }

    #[test]
    fn straight_leg_reaches_its_full_length() {
        let l = leg();
        let p = l.analytic.unwrap().hip.inverse() * l.foot_center(&[0.0; 3]);
        assert!((p - Point3::new(0.627, 0.0, 0.0)).norm() < 1e-12);
    }

    #[test]
    fn ik_inverts_fk_in_closed_form_and_numerically() {
        let l = leg();
        for q in [[0.2, -0.4, 1.1], [-0.5, 0.3, 0.4], [0.0, -1.0, 2.0]] {
            let p = l.foot_center(&q);
            for q2 in [l.inverse(&p).unwrap(), l.inverse_numerical(&p, &l.reference).unwrap()] {
                assert!((l.foot_center(&q2) - p).norm() < 1e-8, "{q:?} -> {q2:?}");
                for k in 0..3 {
                    assert!((q[k] - q2[k]).abs() < 1e-7, "{q:?} -> {q2:?}");
                }
            }
        }
    }

    #[test]
    fn jacobian_matches_finite_differences() {
        let l = leg();
        let q = [0.3, -0.5, 1.2];
        let d = Vector3::new(0.3, 0.9, -0.2).normalize();
        let j = l.contact_jacobian(&q, &d);
        // The contact point moves as a material point of the tibia.
        let fr0 = l.frames(&q);
        let material = fr0.foot_link.inverse() * (fr0.foot_center + d * l.foot_radius);
        let body_point = |qq: &[f64; 3]| l.frames(qq).foot_link * material;
        let h = 1e-7;
        for k in 0..3 {
            let mut qp = q;
            qp[k] += h;
            let mut qm = q;
            qm[k] -= h;
            let col = (body_point(&qp) - body_point(&qm)) / (2.0 * h);
            assert!((col - j.column(k)).norm() < 1e-5, "column {k}: {col} vs {}", j.column(k));
        }
    }

    #[test]
    fn gravity_torque_is_the_gradient_of_potential_energy() {
        let l = leg();
        let g = Vector3::new(0.0, 0.0, -9.81);
        let potential = |q: &[f64; 3]| -> f64 {
            let c = l.link_centers_of_mass(q);
            (0..3).map(|k| -l.link_masses[k] * g.dot(&c[k].coords)).sum()
        };
        let q = [0.3, -0.6, 1.4];
        let tau = l.gravity_torque(&q, &g);
        let h = 1e-6;
        for j in 0..3 {
            let (mut qp, mut qm) = (q, q);
            qp[j] += h;
            qm[j] -= h;
            let generalized = -(potential(&qp) - potential(&qm)) / (2.0 * h);
            assert!((generalized - tau[j]).abs() < 1e-6, "joint {j}: {generalized} vs {}", tau[j]);
        }
    }

    #[test]
    fn out_of_reach_is_a_clear_error() {
        let l = leg();
        let e = l.inverse(&Point3::new(2.0, 0.0, 0.0)).unwrap_err();
        assert!(matches!(e, RobotError::OutOfReach { .. }));
        assert!(e.to_string().contains("out of reach"), "{e}");
        let e = l.inverse_numerical(&Point3::new(2.0, 0.0, 0.0), &l.reference).unwrap_err();
        assert!(matches!(e, RobotError::Unreachable { .. }) && e.to_string().contains("out of reach"), "{e}");
    }

    #[test]
    fn joint_limits_are_checked() {
        let mut l = leg();
        l.limits[2] = [0.0, 0.5];
        let p = l.foot_center(&[0.1, -0.5, 1.5]);
        assert!(matches!(l.inverse(&p).unwrap_err(), RobotError::JointLimit { .. }));
    }

    #[test]
    fn reach_in_is_inverse_kinematics_in_the_body_frame() {
        let l = leg();
        let body = Isometry3::new(Vector3::new(0.3, -0.2, 0.5), Vector3::new(0.1, -0.2, 0.9));
        let q = [0.2, -0.4, 1.2];
        let toward_body = Vector3::new(0.0, 1.0, 0.0);
        let contact = body * l.contact_point(&q, &toward_body);
        let got = l.reach_in(&body, &contact, &(body.rotation * toward_body)).unwrap();
        for k in 0..3 {
            assert!((got[k] - q[k]).abs() < 1e-9, "joint {k}: {} vs {}", got[k], q[k]);
        }
        // Far from the body, the same world point is out of reach.
        let away = Isometry3::translation(5.0, 0.0, 0.0) * body;
        assert!(matches!(l.reach_in(&away, &contact, &Vector3::y()), Err(RobotError::OutOfReach { .. })));
    }
}
