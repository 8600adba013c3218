//! The rapier world: the robot (from its URDF, `crate::robot_bodies`), any other robots
//! put in beside it, and fixed colliders for the world, with the settings
//! rapier-notes.md measured for compliant legged robots.

use crate::convert::{to_glam, to_na, to_na_point};
use crate::robot_bodies::{RobotBodies, Sets};
use crate::servo::Servo;
use crate::SimError;
use nalgebra::{Isometry3, Point3, Vector3};
use rapier3d::prelude::*;
use robots::RobotModel;
use worlds::{PhysicsSettings, WallShape, World};

pub(crate) const ROBOT_GROUP: Group = Group::GROUP_1;
pub(crate) const WORLD_GROUP: Group = Group::GROUP_2;

/// What a world collider is, stored in its `user_data`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum Touchable {
    Ground,
    Wall(usize),
    Step(usize),
    Obstacle(usize),
    Hold(usize),
}

impl Touchable {
    fn encode(self) -> u128 {
        match self {
            Touchable::Ground => 1 << 64,
            Touchable::Wall(i) => (2 << 64) | i as u128,
            Touchable::Step(i) => (3 << 64) | i as u128,
            Touchable::Obstacle(i) => (4 << 64) | i as u128,
            Touchable::Hold(i) => (5 << 64) | i as u128,
        }
    }
    fn decode(data: u128) -> Option<Self> {
        let i = (data & u64::MAX as u128) as usize;
        match data >> 64 {
            1 => Some(Touchable::Ground),
            2 => Some(Touchable::Wall(i)),
            3 => Some(Touchable::Step(i)),
            4 => Some(Touchable::Obstacle(i)),
            5 => Some(Touchable::Hold(i)),
            _ => None,
        }
    }
}

/// A force/torque sensor in rapier: the body of its link, its origin there, and the
/// bodies and colliders it carries.
#[derive(Debug, Clone)]
pub struct FtMount {
    pub body: RigidBodyHandle,
    pub origin: Point3<f64>,
    pub bodies: Vec<RigidBodyHandle>,
    pub colliders: Vec<ColliderHandle>,
}

/// A link pinned to the world (a grasp): the joint to the world's fixed body.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pin {
    joint: ImpulseJointHandle,
    /// A joint that constrains nothing, from the world to the link the gripper's finger
    /// is, only to keep the finger's contacts with the world off while it holds.
    finger: Option<ImpulseJointHandle>,
    /// The pinned link's body, and the pin's point in its frame.
    pub body: RigidBodyHandle,
    pub local: Point3<f64>,
}

/// One actuated joint of the robot in rapier.
#[derive(Debug, Clone, Copy)]
pub struct JointHandle {
    pub handle: MultibodyJointHandle,
    /// The child link's body.
    pub body: RigidBodyHandle,
    /// The joint's coordinate among rapier's six: 3 (AngX) for a revolute joint, 0
    /// (LinX) for a prismatic one (rapier3d-urdf puts the URDF axis on local x).
    pub axis: usize,
}

/// The simulated world of one run (the mutable state; the `RobotModel` and `World`
/// stay constant).
pub struct Physics {
    /// The fixed body carrying the world's colliders.
    world_body: RigidBodyHandle,
    pub params: IntegrationParameters,
    pub gravity: f64,
    pipeline: PhysicsPipeline,
    islands: IslandManager,
    broad_phase: BroadPhaseBvh,
    pub narrow_phase: NarrowPhase,
    pub bodies: RigidBodySet,
    pub colliders: ColliderSet,
    impulse_joints: ImpulseJointSet,
    pub multibody_joints: MultibodyJointSet,
    soft_bodies: SoftBodySet,
    ccd: CCDSolver,
    hooks: FrictionPatches,
    /// The robot's bodies, joints and sensors in rapier (the one the run controls).
    pub robot: RobotBodies,
    /// Other robots in the same world, each holding its servos' goals
    /// ([`Physics::add_robot`]).
    pub others: Vec<RobotBodies>,
    /// How robots are articulated here (`[physics] articulation`).
    articulation: worlds::Articulation,
    /// The links pinned to the world (grasps), in the order pinned.
    pub pins: Vec<Pin>,
    /// Rest coordinates of the body's free joint (the pose a holding hand keeps).
    hold_rest: Option<[f32; 6]>,
    /// Simulated time, s (`steps · dt`, in f64).
    pub time: f64,
    dt: f64,
    steps: u64,
}

/// Sets the friction of contacts with walls that have friction patches, from the
/// contact point (`World::wall_mu_at`), and with regions whose friction has dropped
/// (`[[faults.friction_drops]]`, from their time on).
struct FrictionPatches {
    world: World,
    /// Regions whose friction drops at a time.
    drops: Vec<worlds::FrictionDrop>,
    /// Run time of the step being solved, s.
    time: f64,
}

impl PhysicsHooks for FrictionPatches {
    fn modify_solver_contacts(&self, ctx: &mut ContactModificationContext) {
        let wall = [ctx.collider1, ctx.collider2]
            .iter()
            .find_map(|h| match Touchable::decode(ctx.colliders[*h].user_data) {
                Some(Touchable::Wall(i)) => Some(i),
                _ => None,
            });
        let (Some(wall), ModifiableContacts::Rigid(m)) = (wall, &mut ctx.contacts) else { return };
        let Some(c) = m.solver_contacts.first() else { return };
        let p = to_na_point(c.anchor1); // world-space inside the hook
        *m.friction = self.world.wall_mu_at_time(wall, &p, self.time, &self.drops) as f32;
    }
}

/// Options for building the robot, beyond the scenario.
#[derive(Debug, Clone, Copy, Default)]
pub struct BuildOptions {
    /// Fix the body in place (a test rig) instead of letting it float.
    pub fixed_base: bool,
}

impl Physics {
    /// Builds the rapier world: the world's colliders, and the robot as one multibody
    /// with its body at `body_pose` and its joints at `q` (per `RobotModel::joints`).
    pub fn new(
        robot: &RobotModel,
        world: &World,
        settings: &PhysicsSettings,
        body_pose: &Isometry3<f64>,
        q: &[f64],
        options: BuildOptions,
    ) -> Result<Self, SimError> {
        let defaults = IntegrationParameters::default();
        let stiff = |s: SpringCoefficients<f32>| SpringCoefficients { natural_frequency: settings.contact_frequency as f32, ..s };
        let params = IntegrationParameters {
            dt: settings.dt as f32,
            num_solver_iterations: settings.substeps,
            num_internal_pgs_iterations: settings.pgs_iterations,
            contact_recycling: settings.contact_recycling,
            friction_in_bias_pass: settings.friction_in_bias_pass,
            static_contact_softness: stiff(defaults.static_contact_softness),
            contact_softness: stiff(defaults.contact_softness),
            ..defaults
        };

        let mut bodies = RigidBodySet::new();
        let mut colliders = ColliderSet::new();
        let world_body = add_world_colliders(world, &mut bodies, &mut colliders);

        let mut multibody_joints = MultibodyJointSet::new();
        let mut impulse_joints = ImpulseJointSet::new();
        let mut sets = Sets { bodies: &mut bodies, colliders: &mut colliders, multibody_joints: &mut multibody_joints, impulse_joints: &mut impulse_joints };
        let (robot_bodies, springs) = RobotBodies::build(robot, settings.articulation, body_pose, options, &mut sets)?;

        let mut physics = Physics {
            world_body,
            params,
            gravity: settings.gravity,
            pipeline: PhysicsPipeline::new(),
            islands: IslandManager::new(),
            broad_phase: BroadPhaseBvh::new(),
            narrow_phase: NarrowPhase::new(),
            bodies,
            colliders,
            impulse_joints,
            multibody_joints,
            soft_bodies: SoftBodySet::new(),
            ccd: CCDSolver::new(),
            hooks: FrictionPatches { world: world.clone(), drops: Vec::new(), time: 0.0 },
            robot: robot_bodies,
            others: Vec::new(),
            articulation: settings.articulation,
            pins: Vec::new(),
            hold_rest: None,
            time: 0.0,
            dt: settings.dt,
            steps: 0,
        };
        {
            let Physics { robot: rb, bodies, multibody_joints, impulse_joints, .. } = &mut physics;
            rb.start(robot, &springs, q, bodies, multibody_joints, impulse_joints)?;
        }
        if !options.fixed_base {
            let (mb, _) = physics.multibody_joints.get(physics.robot_multibody()).expect("robot multibody");
            let c = mb.root().joint().coords();
            physics.hold_rest = Some([c[0], c[1], c[2], c[3], c[4], c[5]]);
        }
        Ok(physics)
    }

    /// A joint of the multibody the body is the root of (with `articulation = "robot"`,
    /// the robot's one multibody; with `limbs`, the body's own, its anchor or body joints).
    fn robot_multibody(&self) -> MultibodyJointHandle {
        let of_body = |j: &&JointHandle| self.multibody_joints.rigid_body_link(j.body).map(|l| l.multibody) == self.multibody_joints.rigid_body_link(self.robot.body).map(|l| l.multibody);
        if let Some(j) = self.robot.joints.iter().find(of_body) {
            return j.handle;
        }
        // The body's anchor (crate::mounts), the body's one child in its multibody.
        let body_name = self.robot.links.iter().position(|h| *h == self.robot.body).map(|k| self.robot.link_names[k].clone()).unwrap_or_default();
        let anchor = self.robot.link_names.iter().position(|n| *n == crate::mounts::anchor(&body_name)).map(|k| self.robot.links[k]);
        MultibodyJointHandle(anchor.unwrap_or(self.robot.body).0)
    }

    /// The robot's multibodies (one, or one per limb), each once, in link order.
    fn multibodies(&self) -> Vec<MultibodyIndex> {
        self.robot.multibodies(&self.multibody_joints)
    }

    /// Puts the joints at `q` (rad) and updates the link poses; velocities unchanged.
    pub fn set_joint_positions(&mut self, q: &[f64]) {
        self.robot.set_joint_positions(q, &mut self.bodies, &mut self.multibody_joints, &self.impulse_joints);
    }

    /// Joint position (rad) and speed (rad/s) of every actuated joint.
    pub fn joint_states(&self, out: &mut [(f64, f64)]) {
        for (jh, o) in self.robot.joints.iter().zip(out.iter_mut()) {
            if let Some((mb, link_id)) = self.multibody_joints.get(jh.handle) {
                let link = mb.link(link_id).expect("link of its own multibody");
                *o = (link.joint().coords()[jh.axis] as f64, mb.joint_velocity(link)[0] as f64);
            }
        }
    }

    /// Position (rad) of every actuated joint, per `RobotModel::joints`.
    pub fn joint_positions(&self) -> Vec<f64> {
        let mut q = vec![(0.0, 0.0); self.robot.joints.len()];
        self.joint_states(&mut q);
        q.into_iter().map(|(p, _)| p).collect()
    }

    /// Sets each joint's implicit spring and damping to deliver its servo's law.
    pub fn command_servos(&mut self, servos: &[Servo]) {
        let lag = self.spring_lag();
        command(&self.robot.joints, servos, &mut self.multibody_joints, lag);
    }

    /// How far a saturated servo's spring leads its joint ([`Servo::spring_command`]), s.
    fn spring_lag(&self) -> f64 {
        let substeps = self.params.num_solver_iterations.max(1) as f64;
        self.dt * (substeps + 1.0) / (2.0 * substeps)
    }

    /// Builds another robot into this world: its own multibodies, feet and sensors (its
    /// links touch the world, never another robot), its body at `body_pose`, its joints
    /// at `q`, each servo's law an implicit spring toward `goals` (per
    /// `RobotModel::joints`), set once from its state at `q`: no bus, no controller,
    /// no update of a saturated law or of backlash as it moves. A robot that stands
    /// where it is put, for measuring what robots sharing a world cost (issue #19's
    /// growth curve). It is floating and articulated as `[physics] articulation` says.
    /// Its index in [`Physics::others`]; a robot that cannot be built leaves nothing.
    pub fn add_robot(&mut self, robot: &RobotModel, body_pose: &Isometry3<f64>, q: &[f64], goals: &[f64]) -> Result<usize, SimError> {
        let n = robot.joints.len();
        if q.len() != n || goals.len() != n {
            return Err(SimError::Stance { path: robot.urdf_path.clone(), field: "add_robot".into(), message: format!("{} positions and {} goals for {n} joints", q.len(), goals.len()) });
        }
        let before: std::collections::HashSet<RigidBodyHandle> = self.bodies.iter().map(|(h, _)| h).collect();
        let built = {
            let mut sets = Sets { bodies: &mut self.bodies, colliders: &mut self.colliders, multibody_joints: &mut self.multibody_joints, impulse_joints: &mut self.impulse_joints };
            RobotBodies::build(robot, self.articulation, body_pose, BuildOptions::default(), &mut sets)
        };
        let started = built.and_then(|(other, springs)| other.start(robot, &springs, q, &mut self.bodies, &mut self.multibody_joints, &mut self.impulse_joints).map(|_| other));
        let other = match started {
            Ok(other) => other,
            Err(e) => {
                // Nothing of a robot that could not be built stays in the world.
                let added: Vec<RigidBodyHandle> = self.bodies.iter().map(|(h, _)| h).filter(|h| !before.contains(h)).collect();
                for h in added {
                    self.bodies.remove(h, &mut self.islands, &mut self.colliders, &mut self.impulse_joints, &mut self.multibody_joints, &mut self.soft_bodies, true);
                }
                return Err(e);
            }
        };
        let servos: Vec<Servo> = robot.joints.iter().zip(goals).zip(q).map(|((j, g), p)| Servo { position: *p, ..Servo::new(j.law, *g) }).collect();
        let lag = self.spring_lag();
        command(&other.joints, &servos, &mut self.multibody_joints, lag);
        self.others.push(other);
        Ok(self.others.len() - 1)
    }

    /// A hand holding the body at its initial pose: an implicit spring-damper on the
    /// body's six free coordinates, `linear` N/m and `angular` N·m/rad, critically
    /// damped for `mass` kg and `inertia` kg·m². Zero stiffness lets go. (Section 4.2:
    /// "a human is holding the robot body while its limbs stretch out", then releases it.)
    pub fn hold_body(&mut self, linear: f64, angular: f64, mass: f64, inertia: f64) {
        let (cl, ca) = (2.0 * (linear * mass).sqrt(), 2.0 * (angular * inertia).sqrt());
        let Some(rest) = self.hold_rest else { return };
        let h = self.robot_multibody();
        let Some((mb, _)) = self.multibody_joints.get_mut(h) else { return };
        let root = mb.root_mut();
        for a in 0..6 {
            let k = if a < 3 { linear } else { angular };
            root.joint.set_spring(a, k as f32, rest[a]);
        }
        for a in 0..6 {
            mb.damping_mut()[a] = if a < 3 { cl } else { ca } as f32;
        }
    }

    /// Turns rapier's per-step timers on (`counters`); they cost a few clock reads a stage.
    pub fn enable_counters(&mut self) {
        self.pipeline.counters.enable();
    }

    /// Rapier's timers of the last step (`enable_counters` first).
    pub fn counters(&self) -> &rapier3d::counters::Counters {
        &self.pipeline.counters
    }

    /// Each of the robot's multibodies' coordinates (rapier's `ndofs`): one entry with
    /// `articulation = "robot"`, one per leg (and the body's own) with `limbs`.
    pub fn coordinates(&self) -> Vec<usize> {
        self.multibodies().iter().filter_map(|m| self.multibody_joints.get_multibody(*m)).map(|mb| mb.ndofs()).collect()
    }

    /// How far each limb mount's fixed joint to the body has come apart (`articulation =
    /// "limbs"`): distance (m) and angle (rad) between its two frames.
    pub fn mount_errors(&self) -> Vec<(f64, f64)> {
        self.robot.mounts.iter().filter_map(|h| self.impulse_joints.get(*h)).map(|j| crate::articulation::joint_error(&self.bodies, j)).collect()
    }

    /// Advances by one time step with gravity scaled by `gravity_scale`.
    pub fn step(&mut self, gravity_scale: f64) {
        let g = Vector::new(0.0, 0.0, -(self.gravity * gravity_scale) as f32);
        self.pipeline.step(
            g,
            &self.params,
            &mut self.islands,
            &mut self.broad_phase,
            &mut self.narrow_phase,
            &mut self.bodies,
            &mut self.colliders,
            &mut self.impulse_joints,
            &mut self.multibody_joints,
            &mut self.soft_bodies,
            &mut self.ccd,
            &self.hooks,
            &(),
        );
        self.steps += 1;
        self.hooks.time = self.steps as f64 * self.dt;
        self.time = self.steps as f64 * self.dt;
    }

    /// Regions of walls whose friction drops at a time (their walls are checked by
    /// `Loaded`): contacts there take the dropped friction from then on.
    pub fn drop_friction(&mut self, drops: &[worlds::FrictionDrop]) {
        for d in drops {
            let Some(wall) = self.hooks.world.wall_index(&d.wall) else { continue };
            self.hooks.drops.push(d.clone());
            for (_, c) in self.colliders.iter_mut() {
                if Touchable::decode(c.user_data) == Some(Touchable::Wall(wall)) {
                    c.set_active_hooks(ActiveHooks::MODIFY_SOLVER_CONTACTS);
                }
            }
        }
    }

    /// The world pose of URDF link `link`'s body, if it has one.
    pub fn link_pose(&self, link: &str) -> Option<Isometry3<f64>> {
        let k = self.robot.link_names.iter().position(|n| n == link)?;
        Some(self.pose_of(self.robot.links[k]))
    }

    /// Pins link `link` to the world at world point `anchor` (a grasp: a ball joint to
    /// the world, the link free to turn about it), with its and link `finger`'s (the
    /// gripper's finger, if any) contacts with the world off while pinned; `None` if it
    /// has no body.
    pub fn pin(&mut self, link: &str, anchor: &Point3<f64>, finger: Option<&str>) -> Option<Pin> {
        let k = self.robot.link_names.iter().position(|n| n == link)?;
        let body = self.robot.links[k];
        let local = self.pose_of(body).inverse() * anchor;
        // To the world's own body, with the link's contacts with the world off while it
        // holds: the pin is the grasp and carries all of its force (a contact pressing
        // where the pin holds would fight it, rapier's contact pushing out what the pin
        // holds in).
        let joint = GenericJointBuilder::new(JointAxesMask::LIN_AXES).local_anchor1(to_glam(&anchor.coords)).local_anchor2(to_glam(&local.coords)).contacts_enabled(false).build();
        let handle = self.impulse_joints.insert(self.world_body, body, joint, true);
        let finger = finger.and_then(|f| self.robot.link_names.iter().position(|n| n == f)).map(|k| {
            let free = GenericJointBuilder::new(JointAxesMask::empty()).contacts_enabled(false).build();
            self.impulse_joints.insert(self.world_body, self.robot.links[k], free, true)
        });
        let pin = Pin { joint: handle, finger, body, local };
        self.pins.push(pin);
        Some(pin)
    }

    /// Removes a pin.
    pub fn unpin(&mut self, pin: Pin) {
        self.pins.retain(|p| *p != pin);
        self.impulse_joints.remove(pin.joint, true);
        if let Some(f) = pin.finger {
            self.impulse_joints.remove(f, true);
        }
    }

    /// The force the world puts on the pinned link through `pin` in the last step, N
    /// (world axes): the joint's impulse of the last substep over the substep, with its
    /// sign turned (rapier keeps the impulse on the fixed body's side). Measured: a
    /// pinned leg's servos hold this force to 0.1 % (tests/suite/grasp.rs).
    pub fn pin_force(&self, pin: &Pin) -> Vector3<f64> {
        let j = &self.impulse_joints.get(pin.joint).expect("a live pin").impulses;
        let substep = self.dt / self.params.num_solver_iterations.max(1) as f64;
        -Vector3::new(j[0] as f64, j[1] as f64, j[2] as f64) / substep
    }

    /// Body pose in the world.
    pub fn body_pose(&self) -> Isometry3<f64> {
        from_pose(self.bodies[self.robot.body].position())
    }

    /// Body linear (m/s) and angular (rad/s) velocity in the world.
    pub fn body_velocity(&self) -> (Vector3<f64>, Vector3<f64>) {
        let b = &self.bodies[self.robot.body];
        (to_na(b.linvel()), to_na(b.angvel()))
    }

    /// World pose of a rigid body.
    pub fn pose_of(&self, h: RigidBodyHandle) -> Isometry3<f64> {
        from_pose(self.bodies[h].position())
    }

    /// World position of a foot sphere's centre.
    pub fn foot_center(&self, leg: usize) -> Point3<f64> {
        // From the body pose: a collider's own pose is only synced at the next step.
        let c = &self.colliders[self.robot.feet[leg]];
        let parent = c.parent().expect("feet are attached to links");
        let local = c.position_wrt_parent().copied().unwrap_or(Pose::IDENTITY);
        to_na_point((self.bodies[parent].position() * local).translation)
    }

    /// Velocity of the material point of foot `leg` at `point` (world), m/s.
    pub fn foot_point_velocity(&self, leg: usize, point: &Point3<f64>) -> Vector3<f64> {
        let parent = self.colliders[self.robot.feet[leg]].parent().expect("feet are attached to links");
        to_na(self.bodies[parent].velocity_at_point(crate::convert::to_glam(&point.coords)))
    }

    /// The fastest linear speed of any robot link, and whether any state is not finite.
    pub fn max_link_speed(&self) -> f64 {
        let mut fastest = 0.0f64;
        for h in &self.robot.links {
            let b = &self.bodies[*h];
            let v = b.linvel().length() as f64;
            let p = b.position().translation;
            if !v.is_finite() || !p.is_finite() || !b.angvel().is_finite() {
                return f64::NAN;
            }
            fastest = fastest.max(v);
        }
        fastest
    }

    /// What a collider is, if it belongs to the world.
    pub fn touchable(&self, h: ColliderHandle) -> Option<Touchable> {
        Touchable::decode(self.colliders.get(h)?.user_data)
    }
}

pub(crate) fn to_pose(iso: &Isometry3<f64>) -> Pose {
    let q = iso.rotation.coords; // (i, j, k, w)
    Pose::from_parts(
        to_glam(&iso.translation.vector),
        Rotation::from_xyzw(q.x as f32, q.y as f32, q.z as f32, q.w as f32).normalize(),
    )
}

fn from_pose(p: &Pose) -> Isometry3<f64> {
    let r = p.rotation;
    Isometry3::from_parts(
        nalgebra::Translation3::from(to_na(p.translation)),
        nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(r.w as f64, r.x as f64, r.y as f64, r.z as f64)),
    )
}

/// Sets each joint's implicit spring and damping to deliver its servo's law
/// ([`Servo::spring_command`]).
fn command(joints: &[JointHandle], servos: &[Servo], multibody_joints: &mut MultibodyJointSet, lag: f64) {
    for (jh, s) in joints.iter().zip(servos) {
        let (rest, k, b) = s.spring_command(lag);
        if let Some((mb, link_id)) = multibody_joints.get_mut(jh.handle) {
            let link = mb.link_mut(link_id).expect("link of its own multibody");
            link.joint.set_spring(jh.axis, k as f32, rest as f32); // the joint's one DoF
            let dof = link.assembly_id();
            mb.damping_mut()[dof] = b as f32;
        }
    }
}

fn world_collider(shape: SharedShape, pose: Pose, mu: f64, restitution: f64, what: Touchable) -> Collider {
    ColliderBuilder::new(shape)
        .position(pose)
        .friction(mu as f32)
        .friction_combine_rule(CoefficientCombineRule::Min)
        .restitution(restitution as f32)
        .restitution_combine_rule(CoefficientCombineRule::Max)
        .collision_groups(InteractionGroups::new(WORLD_GROUP, ROBOT_GROUP, InteractionTestMode::And))
        .user_data(what.encode())
        .build()
}

/// A box with half extents along the face's `(u, v, normal)`, centred at `centre`.
fn face_box_pose(face: &worlds::Face, centre: Point3<f64>) -> Pose {
    let rot = nalgebra::Rotation3::from_basis_unchecked(&[face.u, face.v, face.normal]);
    to_pose(&Isometry3::from_parts(centre.into(), nalgebra::UnitQuaternion::from_rotation_matrix(&rot)))
}

fn add_world_colliders(world: &World, bodies: &mut RigidBodySet, colliders: &mut ColliderSet) -> RigidBodyHandle {
    let fixed = bodies.insert(RigidBodyBuilder::fixed());
    if let Some(g) = &world.ground {
        let c = world_collider(
            SharedShape::halfspace(Vector::Z),
            Pose::from_translation(Vector::new(0.0, 0.0, g.height as f32)),
            g.mu,
            g.restitution,
            Touchable::Ground,
        );
        colliders.insert_with_parent(c, fixed, bodies);
    }
    for (i, w) in world.walls.iter().enumerate() {
        let face = w.face().expect("validated");
        let (shape, pose) = match w.shape {
            WallShape::Plane => (
                SharedShape::halfspace(to_glam(&face.normal)),
                Pose::from_translation(to_glam(&face.origin.coords)),
            ),
            WallShape::Box => match &w.outline {
                None => {
                    let centre = face.point(0.0, 0.5 * face.height, -0.5 * w.thickness);
                    let half = [0.5 * face.width, 0.5 * face.height, 0.5 * w.thickness].map(|x| x as f32);
                    (SharedShape::cuboid(half[0], half[1], half[2]), face_box_pose(&face, centre))
                }
                // The outline's slab: its corners on the face and `thickness` behind it,
                // about the outline's middle.
                Some(o) => {
                    let mid = o.iter().fold([0.0, 0.0], |a, c| [a[0] + c[0], a[1] + c[1]]).map(|x| x / o.len() as f64);
                    let centre = face.point(mid[0], mid[1], -0.5 * w.thickness);
                    let points: Vec<_> = [0.0, -w.thickness].iter().flat_map(|&d| o.iter().map(move |c| (c, d))).map(|(c, d)| to_glam(&(face.point(c[0], c[1], d) - centre))).collect();
                    (SharedShape::convex_hull(&points).expect("a validated outline spans a slab"), Pose::from_translation(to_glam(&centre.coords)))
                }
            },
        };
        let mut c = world_collider(shape, pose, w.mu, w.restitution, Touchable::Wall(i));
        if world.patches.iter().any(|p| p.wall == w.name) {
            c.set_active_hooks(ActiveHooks::MODIFY_SOLVER_CONTACTS);
        }
        colliders.insert_with_parent(c, fixed, bodies);
    }
    for (i, s) in world.steps.iter().enumerate() {
        let (centre, half, face) = s.placement(world).expect("validated");
        let mu = s.mu.unwrap_or(world.walls[world.wall_index(&s.wall).expect("validated")].mu);
        let shape = SharedShape::cuboid(half[0] as f32, half[1] as f32, half[2] as f32);
        let c = world_collider(shape, face_box_pose(&face, centre), mu, 0.0, Touchable::Step(i));
        colliders.insert_with_parent(c, fixed, bodies);
    }
    for (i, h) in world.holds.iter().enumerate() {
        let (_, centre, half, axes) = h.placement(world).expect("validated");
        let shape = SharedShape::cuboid(half[0] as f32, half[1] as f32, half[2] as f32);
        let pose = Isometry3::from_parts(centre.into(), nalgebra::UnitQuaternion::from_rotation_matrix(&axes));
        let c = world_collider(shape, to_pose(&pose), h.mu, 0.0, Touchable::Hold(i));
        colliders.insert_with_parent(c, fixed, bodies);
    }
    for (i, o) in world.obstacles.iter().enumerate() {
        let shape = SharedShape::cuboid((0.5 * o.size[0]) as f32, (0.5 * o.size[1]) as f32, (0.5 * o.size[2]) as f32);
        let c = world_collider(shape, to_pose(&o.pose.isometry()), o.mu, 0.0, Touchable::Obstacle(i));
        colliders.insert_with_parent(c, fixed, bodies);
    }
    fixed
}

#[cfg(test)]
mod tests {
    use super::*;
    use worlds::{Obstacle, Step};

    /// The colliders and the planners' contact surfaces come from the same World and agree.
    #[test]
    fn colliders_match_the_contact_surfaces() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../worlds/worlds/parallel_walls.toml");
        let mut world = World::load(&path).unwrap();
        world.steps.push(Step { wall: "right".into(), u: 0.1, v: 0.6, width: 1.0, height: 0.2, depth: 0.04, mu: Some(0.7) });
        world.obstacles.push(Obstacle { name: "box".into(), pose: worlds::Pose { position: [0.3, 0.0, 1.5], rpy_deg: [0.0, 0.0, 30.0] }, size: [0.2, 0.3, 0.1], mu: 0.5 });
        let robot = RobotModel::load(robots::find_robot("silvia", std::path::Path::new(".")).unwrap()).unwrap();
        let q = vec![0.0; robot.joints.len()];
        let pose = Isometry3::translation(0.0, 0.0, 2.5);
        let physics = Physics::new(&robot, &world, &PhysicsSettings::default(), &pose, &q, BuildOptions::default()).unwrap();
        let surfaces = world.contact_surfaces();
        let bounds = |prefix: &str, kind: worlds::SurfaceKind| {
            let mut lo = Vector3::repeat(f64::INFINITY);
            let mut hi = Vector3::repeat(f64::NEG_INFINITY);
            for s in surfaces.iter().filter(|s| s.name.starts_with(prefix) && s.kind == kind) {
                for p in &s.polygon {
                    lo = lo.inf(&p.coords);
                    hi = hi.sup(&p.coords);
                }
            }
            (lo, hi)
        };
        let mut seen = 0;
        for (_, c) in physics.colliders.iter() {
            use worlds::SurfaceKind as K;
            let (prefix, kind, mu) = match Touchable::decode(c.user_data) {
                Some(Touchable::Wall(i)) => (world.walls[i].name.clone(), K::Wall, world.walls[i].mu),
                Some(Touchable::Step(_)) => ("right/step0".to_string(), K::Step, 0.7),
                Some(Touchable::Obstacle(_)) => ("box/".to_string(), K::Obstacle, 0.5),
                _ => continue,
            };
            seen += 1;
            assert!((c.friction() as f64 - mu).abs() < 1e-6);
            let aabb = c.compute_aabb();
            let (lo, hi) = bounds(&prefix, kind);
            let (clo, chi) = (to_na(aabb.mins), to_na(aabb.maxs));
            // Surfaces are the free faces: they bound the collider except for the wall's back.
            for k in 0..3 {
                let free_lo = (clo[k] - lo[k]).abs() < 1e-4;
                let free_hi = (chi[k] - hi[k]).abs() < 1e-4;
                assert!(free_lo || free_hi, "{prefix} axis {k}: collider {clo}..{chi}, surfaces {lo}..{hi}");
            }
        }
        assert_eq!(seen, 4);
        // The middle of the step's front face lies on the step collider's surface.
        let front = surfaces.iter().find(|s| s.name == "right/step0/front").unwrap();
        let centre = front.polygon.iter().fold(Vector3::zeros(), |a, p| a + p.coords) / 4.0;
        let step = physics.colliders.iter().find(|(_, c)| Touchable::decode(c.user_data) == Some(Touchable::Step(0))).unwrap().1;
        let d = step.shape().distance_to_point(step.position(), to_glam(&(centre + front.normal * 0.01)), true);
        assert!((d - 0.01).abs() < 1e-5, "{d}");
    }

    /// A tube's faces: each face's collider has the face on its surface (the middle 1 cm
    /// into the shaft is 1 cm away, and 1 cm behind the face inside the collider), and
    /// the points 1 cm into the shaft from every face are free of every wall.
    #[test]
    fn a_tubes_colliders_are_its_faces() {
        for (file, faces) in [("tube.toml", 8), ("tapering_shaft.toml", 4)] {
            tube_colliders_are_its_faces(file, faces);
        }
    }

    /// [`a_tubes_colliders_are_its_faces`] for the shaft of `faces` faces in `file`.
    fn tube_colliders_are_its_faces(file: &str, faces: usize) {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../worlds/worlds").join(file);
        let world = World::load(&path).unwrap();
        let robot = RobotModel::load(robots::find_robot("silvia", std::path::Path::new(".")).unwrap()).unwrap();
        let q = vec![0.0; robot.joints.len()];
        let physics = Physics::new(&robot, &world, &PhysicsSettings::default(), &Isometry3::translation(0.0, 0.0, 2.5), &q, BuildOptions::default()).unwrap();
        let surfaces: Vec<_> = world.contact_surfaces().into_iter().filter(|s| s.name.starts_with("shaft/")).collect();
        assert_eq!(surfaces.len(), faces);
        let walls: Vec<_> = physics.colliders.iter().filter_map(|(_, c)| match Touchable::decode(c.user_data) {
            Some(Touchable::Wall(i)) => Some((i, c)),
            _ => None,
        }).collect();
        assert_eq!(walls.len(), faces);
        for s in &surfaces {
            let i = world.wall_index(&s.name).unwrap();
            let c = walls.iter().find(|(k, _)| *k == i).unwrap().1;
            assert!((c.friction() as f64 - 1.0).abs() < 1e-6);
            let middle = s.polygon.iter().fold(Vector3::zeros(), |a, p| a + p.coords) / s.polygon.len() as f64;
            let d = c.shape().distance_to_point(c.position(), to_glam(&(middle + s.normal * 0.01)), true);
            assert!((d - 0.01).abs() < 1e-5, "{}: {d}", s.name);
            assert!(c.shape().contains_point(c.position(), to_glam(&(middle - s.normal * 0.01))), "{}", s.name);
            for (_, other) in &walls {
                assert!(!other.shape().contains_point(other.position(), to_glam(&(middle + s.normal * 0.01))), "{}: inside another face's wall", s.name);
            }
        }
    }

    /// A turned hold's collider: its grasp face lies on the box's surface (every corner,
    /// and the middle 1 cm out is 1 cm away), and it carries the hold's friction.
    #[test]
    fn a_holds_collider_is_its_grasp_face() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../worlds/worlds/parallel_walls.toml");
        let mut world = World::load(&path).unwrap();
        world.holds.push(worlds::Hold { name: "h".into(), wall: "left".into(), u: 0.2, v: 1.1, size: [0.1, 0.04, 0.03], angle_deg: 35.0, tilt_deg: 0.0, mu: 0.65, surface: worlds::HoldSurface::Rough });
        let robot = RobotModel::load(robots::find_robot("silvia", std::path::Path::new(".")).unwrap()).unwrap();
        let q = vec![0.0; robot.joints.len()];
        let physics = Physics::new(&robot, &world, &PhysicsSettings::default(), &Isometry3::translation(0.0, 0.0, 2.5), &q, BuildOptions::default()).unwrap();
        let surface = world.contact_surfaces().into_iter().find(|s| s.kind == worlds::SurfaceKind::Hold).unwrap();
        assert_eq!((surface.name.as_str(), surface.mu), ("h", 0.65));
        let hold = physics.colliders.iter().find(|(_, c)| Touchable::decode(c.user_data) == Some(Touchable::Hold(0))).unwrap().1;
        assert!((hold.friction() - 0.65).abs() < 1e-6);
        for p in &surface.polygon {
            let d = hold.shape().distance_to_point(hold.position(), to_glam(&p.coords), true);
            assert!(d.abs() < 1e-5, "corner {p} is {d} m off the box");
        }
        let centre = surface.polygon.iter().fold(Vector3::zeros(), |a, p| a + p.coords) / 4.0;
        let d = hold.shape().distance_to_point(hold.position(), to_glam(&(centre + surface.normal * 0.01)), true);
        assert!((d - 0.01).abs() < 1e-5, "{d}");
    }
}
