//! How rapier articulates the robot (`[physics] articulation`).
//!
//! - `robot`: one multibody, the body its free root. Exact joint kinematics, but rapier
//!   builds the multibody's mass matrix dense: each link adds two quadratic forms the
//!   size of the whole robot's coordinates (SiLVIA: 19 links × 24², issue 19's profile).
//! - `limbs`: one multibody per limb, rooted at the limb's mount (`crate::mounts`: a
//!   small link fixed to the body at the limb's first joint), so a three-joint leg's
//!   multibody has 9 coordinates; every servo stays a multibody spring (implicit and
//!   exact, as in `robot`); each mount is held to the body by a fixed impulse joint,
//!   solved with the contacts. The body stays a multibody's free root (with its body
//!   joints, or a small anchor), so that the hand holding it is the same implicit
//!   spring. tests/suite/brace.rs measures what that costs in accuracy against
//!   `robot`, and benches/physics_steps.rs and engines.rs what it buys in speed.
//!
//! (A first try put the limb's first joint itself in an impulse joint, its servo a
//! force-based motor: SiLVIA's braced feet forces came out 16-53 % off and the body crept
//! 5 mm/s at 1 substep, still 0.6 mm/s at 4: the motor's soft constraint is not the
//! multibody's implicit spring. Rapier warm-starts joints only between substeps of a
//! step, so a joint solved in one PGS pass starts from nothing each step.)

use rapier3d::prelude::*;
use rapier3d_urdf::{UrdfJoint, UrdfRobot};

/// Takes the mounts' fixed joints (`names`, by URDF joint index `urdf_index`) out of
/// `robot`'s joints: they become impulse joints, the rest stay for the multibodies.
pub fn take_mount_joints(robot: &mut UrdfRobot, mounts: &[usize]) -> Vec<UrdfJoint> {
    let (taken, rest): (Vec<UrdfJoint>, Vec<UrdfJoint>) = std::mem::take(&mut robot.joints).into_iter().partition(|j| mounts.contains(&j.urdf_joint_index));
    robot.joints = rest;
    taken
}

/// A mount's fixed joint, no contacts between the body and the limb.
pub fn mount_data(mut data: GenericJoint) -> GenericJoint {
    data.set_contacts_enabled(false);
    data
}

/// The pose of a fixed joint's child with its parent at `parent`:
/// `parent · frame1 · frame2⁻¹`.
pub fn child_pose(parent: &Pose, data: &GenericJoint) -> Pose {
    *parent * data.local_frame1 * data.local_frame2.inverse()
}

/// The six free coordinates' displacement that takes a free root from `from` to `to`:
/// translation, then rotation as a scaled axis (rapier's free joint composes
/// `exp(disp) · rotation`).
pub fn free_displacement(from: &Pose, to: &Pose) -> [f32; 6] {
    let d = to.translation - from.translation;
    let r = (to.rotation * from.rotation.inverse()).normalize().to_scaled_axis();
    [d.x, d.y, d.z, r.x, r.y, r.z]
}

/// How far a fixed joint's two frames are apart: distance (m) and angle (rad).
pub fn joint_error(bodies: &RigidBodySet, joint: &ImpulseJoint) -> (f64, f64) {
    let f1 = *bodies[joint.body1()].position() * joint.data.local_frame1;
    let f2 = *bodies[joint.body2()].position() * joint.data.local_frame2;
    let rel = f1.inverse() * f2;
    (rel.translation.length() as f64, rel.rotation.normalize().to_scaled_axis().length() as f64)
}
