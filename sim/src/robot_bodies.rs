//! A robot's bodies in rapier: its links and joints (one multibody, or one per limb),
//! feet, flexures, loop closures, force/torque sensors and mounts, built from its URDF
//! into a world's sets. The world may hold several (`Physics::add_robot`).

use crate::physics::{FtMount, JointHandle, ROBOT_GROUP, WORLD_GROUP};
use crate::SimError;
use nalgebra::Isometry3;
use rapier3d::prelude::*;
use rapier3d_urdf::{UrdfLoaderOptions, UrdfMultibodyOptions, UrdfRobot};
use robots::RobotModel;

/// The rapier sets a robot is built into.
pub(crate) struct Sets<'a> {
    pub bodies: &'a mut RigidBodySet,
    pub colliders: &'a mut ColliderSet,
    pub multibody_joints: &'a mut MultibodyJointSet,
    pub impulse_joints: &'a mut ImpulseJointSet,
}

/// One robot in rapier.
pub struct RobotBodies {
    /// The robot's body (multibody root).
    pub body: RigidBodyHandle,
    /// Every link body of the robot, and its URDF link name.
    pub links: Vec<RigidBodyHandle>,
    pub link_names: Vec<String>,
    /// Per `RobotModel::joints` entry.
    pub joints: Vec<JointHandle>,
    /// Per `RobotModel::legs` entry: the foot sphere collider.
    pub feet: Vec<ColliderHandle>,
    /// The links' flexures (`[physics] link_compliance`), passive springs.
    pub flexures: Vec<JointHandle>,
    /// The legs with loop closures: their passive joints (`crate::linkages`).
    pub(crate) closed_legs: Vec<crate::linkages::ClosedLeg>,
    /// Per `RobotModel::ft_sensors` entry: where it sits and what it carries.
    pub ft: Vec<FtMount>,
    /// Each mimic joint that copies an actuated joint: its handle, the master's index in
    /// `joints`, multiplier and offset (for its start; the coupling holds it after).
    mimics: Vec<(JointHandle, usize, f64, f64)>,
    /// With `articulation = "limbs"`: each limb's mount's fixed joint to the body.
    pub mounts: Vec<ImpulseJointHandle>,
}

impl RobotBodies {
    /// Builds `robot` into `sets` with its body at `body_pose` and its joints at the
    /// URDF's zero (`start` then poses them); also its flexures' springs.
    pub(crate) fn build(robot: &RobotModel, articulation: worlds::Articulation, body_pose: &Isometry3<f64>, options: crate::physics::BuildOptions, sets: &mut Sets) -> Result<(RobotBodies, Vec<crate::structure::FlexureSpring>), SimError> {
        // The robot: rapier3d-urdf builds links and joints; masses come only from <inertial>
        // (validated by RobotModel::load).
        let options_urdf = UrdfLoaderOptions {
            create_colliders_from_collision_shapes: true,
            create_colliders_from_visual_shapes: false,
            apply_imported_mass_props: true,
            enable_joint_collisions: false,
            make_roots_fixed: options.fixed_base,
            collider_blueprint: ColliderBuilder::default()
                .density(0.0)
                .friction(1.0e3)
                .friction_combine_rule(CoefficientCombineRule::Min)
                .restitution(0.0)
                .restitution_combine_rule(CoefficientCombineRule::Max)
                .collision_groups(InteractionGroups::new(ROBOT_GROUP, WORLD_GROUP, InteractionTestMode::And)),
            rigid_body_blueprint: RigidBodyBuilder::dynamic().can_sleep(false),
            shift: crate::physics::to_pose(body_pose),
            ..Default::default()
        };
        let (mut urdf, springs) = crate::structure::flexed_urdf(robot);
        let limbs = articulation == worlds::Articulation::Limbs && !options.fixed_base;
        let mount_joints = if limbs { crate::mounts::add_mounts(robot, &mut urdf) } else { Vec::new() };
        let mut urdf_robot = UrdfRobot::from_robot(&urdf, options_urdf, robot.urdf_path.parent().unwrap_or(std::path::Path::new(".")));
        let link_index: Vec<usize> = urdf_robot.links.iter().map(|l| l.urdf_link_index).collect();
        let urdf_err = |message: String| SimError::Urdf { path: robot.urdf_path.clone(), message };
        let body_urdf = urdf.links.iter().position(|l| l.name == robot.body_link).expect("validated");
        let body_k = link_index.iter().position(|i| *i == body_urdf).ok_or_else(|| urdf_err(format!("body link `{}` was dropped by the loader", robot.body_link)))?;
        let mount_index: Vec<usize> = mount_joints.iter().map(|n| urdf.joints.iter().position(|u| u.name == *n).expect("added")).collect();
        let taken = crate::articulation::take_mount_joints(&mut urdf_robot, &mount_index);
        let joint_index: Vec<usize> = urdf_robot.joints.iter().map(|j| j.urdf_joint_index).collect();
        let handles = urdf_robot.insert_using_multibody_joints(
            sets.bodies,
            sets.colliders,
            sets.multibody_joints,
            UrdfMultibodyOptions::DISABLE_SELF_CONTACTS,
        );
        let body = handles.links[body_k].body;
        let axis_of = |ui: usize| if urdf.joints[ui].joint_type == urdf_rs::JointType::Prismatic { 0 } else { 3 };
        let mounts: Vec<ImpulseJointHandle> = taken
            .into_iter()
            .map(|j| sets.impulse_joints.insert(handles.links[j.link1].body, handles.links[j.link2].body, crate::articulation::mount_data(j.joint), true))
            .collect();
        let joint_handle = |name: &str| -> Result<JointHandle, SimError> {
            let ui = urdf.joints.iter().position(|u| u.name == name).expect("validated");
            let k = joint_index.iter().position(|i| *i == ui).ok_or_else(|| urdf_err(format!("joint `{name}` was dropped by the loader")))?;
            let h = &handles.joints[k];
            let handle = h.joint.ok_or_else(|| urdf_err(format!("joint `{name}` is not a multibody joint")))?;
            Ok(JointHandle { handle, body: h.link2, axis: axis_of(ui) })
        };
        let joints = robot.joints.iter().map(|j| joint_handle(&j.name)).collect::<Result<Vec<_>, _>>()?;
        let flexures = springs.iter().map(|s| joint_handle(&s.joint)).collect::<Result<Vec<_>, _>>()?;
        let closed_legs = crate::linkages::ClosedLeg::of(robot, &joint_handle)?;
        let mut mimics = Vec::new();
        for j in urdf.joints.iter().filter(|j| j.mimic.is_some()) {
            let m = j.mimic.as_ref().expect("filtered");
            if let Some(master) = robot.joint_index(&m.joint) {
                mimics.push((joint_handle(&j.name)?, master, m.multiplier.unwrap_or(1.0), m.offset.unwrap_or(0.0)));
            }
        }
        crate::linkages::couple_mimics(&urdf, sets.multibody_joints, &joint_handle)?;
        let mut feet = Vec::new();
        for leg in &robot.legs {
            // A flexed foot link's far half carries the foot.
            let flexed = leg.flexures.iter().any(|f| f.link == leg.foot_link);
            let foot_link = if flexed { crate::structure::distal(&leg.foot_link) } else { leg.foot_link.clone() };
            let link_urdf = urdf.links.iter().position(|l| l.name == foot_link).expect("validated");
            let k = link_index.iter().position(|i| *i == link_urdf).expect("foot link has a body");
            // The foot sphere is the only ball collider of its link.
            let foot = handles.links[k]
                .colliders
                .iter()
                .map(|c| c.handle)
                .find(|h| sets.colliders[*h].shape().as_ball().is_some())
                .ok_or_else(|| urdf_err(format!("link `{}` has no sphere collider for foot `{}`", leg.foot_link, leg.foot)))?;
            feet.push(foot);
        }
        if robot.world_contact == robots::WorldContact::Feet {
            for c in handles.links.iter().flat_map(|l| &l.colliders).map(|c| c.handle).filter(|h| !feet.contains(h)) {
                sets.colliders[c].set_collision_groups(InteractionGroups::none());
            }
        }
        let links: Vec<RigidBodyHandle> = handles.links.iter().map(|l| l.body).collect();
        let link_names: Vec<String> = link_index.iter().map(|&i| urdf.links[i].name.clone()).collect();
        let mut ft = Vec::new();
        for f in &robot.ft_sensors {
            let carried = |name: &String| f.carries.iter().any(|c| c == name || crate::structure::distal(c) == *name);
            let ks: Vec<usize> = (0..links.len()).filter(|&k| carried(&link_names[k])).collect();
            let body = link_names.iter().position(|n| *n == f.link).map(|k| links[k]).ok_or_else(|| urdf_err(format!("sensor `{}`: link `{}` has no body", f.name, f.link)))?;
            ft.push(FtMount {
                body,
                origin: f.origin,
                bodies: ks.iter().map(|&k| links[k]).collect(),
                colliders: ks.iter().flat_map(|&k| handles.links[k].colliders.iter().map(|c| c.handle)).collect(),
            });
        }
        Ok((RobotBodies { body, links, link_names, joints, feet, flexures, closed_legs, ft, mimics, mounts }, springs))
    }

    /// Puts the joints at `q` (per `RobotModel::joints`), closes the loops, takes away
    /// any damping but the servos' and sets the flexures' springs: the robot's start.
    pub(crate) fn start(&self, robot: &RobotModel, springs: &[crate::structure::FlexureSpring], q: &[f64], bodies: &mut RigidBodySet, multibody_joints: &mut MultibodyJointSet, impulse_joints: &mut ImpulseJointSet) -> Result<(), SimError> {
        self.set_joint_positions(q, bodies, multibody_joints, impulse_joints);
        let body_of = |name: &str| self.link_names.iter().position(|n| n == name).map(|k| self.links[k]);
        crate::linkages::close_loops(robot, bodies, impulse_joints, &body_of)?;
        // No hidden damping: the servo's back-EMF term is the joints' only damping.
        for m in self.multibodies(multibody_joints) {
            if let Some(mb) = multibody_joints.get_multibody_mut(m) {
                mb.damping_mut().fill(0.0);
            }
        }
        // Each flexure: its spring about its straight rest, and its damping.
        for (h, s) in self.flexures.iter().zip(springs) {
            if let Some((mb, link_id)) = multibody_joints.get_mut(h.handle) {
                let link = mb.link_mut(link_id).expect("link of its own multibody");
                link.joint.set_spring(3, s.stiffness as f32, 0.0);
                let dof = link.assembly_id();
                mb.damping_mut()[dof] = s.damping as f32;
            }
        }
        Ok(())
    }

    /// The robot's multibodies (one, or one per limb), each once, in link order.
    pub(crate) fn multibodies(&self, multibody_joints: &MultibodyJointSet) -> Vec<MultibodyIndex> {
        let mut out: Vec<MultibodyIndex> = Vec::new();
        for h in &self.links {
            if let Some(id) = multibody_joints.rigid_body_link(*h) {
                if !out.contains(&id.multibody) {
                    out.push(id.multibody);
                }
            }
        }
        out
    }

    /// Puts the joints at `q` (rad) and updates the link poses; velocities unchanged.
    pub(crate) fn set_joint_positions(&self, q: &[f64], bodies: &mut RigidBodySet, multibody_joints: &mut MultibodyJointSet, impulse_joints: &ImpulseJointSet) {
        let mut targets: Vec<(JointHandle, f64)> = self.joints.iter().copied().zip(q.iter().copied()).collect();
        for leg in &self.closed_legs {
            targets.extend(leg.passive_positions(q).unwrap_or_default());
        }
        targets.extend(self.mimics.iter().map(|(h, m, a, b)| (*h, a * q[*m] + b)));
        // Each multibody's displacements: its joints', and for a leg's, its root's (the
        // mount's) from its parent's pose (the body's multibody first, in link order).
        let multibodies = self.multibodies(multibody_joints);
        let mut disps: Vec<Vec<f32>> = multibodies.iter().map(|m| vec![0.0f32; multibody_joints.get_multibody(*m).map_or(0, |mb| mb.ndofs())]).collect();
        for (jh, qi) in &targets {
            let Some((mb, link_id)) = multibody_joints.get(jh.handle) else { continue };
            let link = mb.link(link_id).expect("link of its own multibody");
            let Some(m) = multibody_joints.rigid_body_link(jh.body).map(|id| id.multibody) else { continue };
            let Some(k) = multibodies.iter().position(|x| *x == m) else { continue };
            let current = link.joint().coords()[jh.axis];
            disps[k][link.assembly_id()] = *qi as f32 - current;
        }
        for (k, m) in multibodies.iter().enumerate() {
            // A limb's root, its mount: posed from the body (posed already, multibodies
            // being in link order).
            let root = multibody_joints.get_multibody(*m).expect("listed").root().rigid_body_handle();
            if let Some(j) = self.mounts.iter().filter_map(|h| impulse_joints.get(*h)).find(|j| j.body2() == root) {
                let to = crate::articulation::child_pose(bodies[j.body1()].position(), &j.data);
                let mb = multibody_joints.get_multibody(*m).expect("listed");
                let d = crate::articulation::free_displacement(mb.root().local_to_world(), &to);
                disps[k][..6].copy_from_slice(&d);
            }
            let mb = multibody_joints.get_multibody_mut(*m).expect("listed");
            mb.apply_displacements(&disps[k]);
            mb.forward_kinematics(bodies, true);
            mb.update_rigid_bodies(bodies, true);
        }
    }
}
