//! Two independent readings of the same URDFs agree: `robots::chain` (the planners'
//! limb kinematics) and rapier3d-urdf's multibody (the simulator's). At random joint
//! angles, every limb's tip frame relative to the root is the same in both, to float
//! precision (rapier runs in f32): on SiLVIA and on public URDFs with fixed joints,
//! rotated joint frames and massless links (../shared/robots).

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};
use rapier3d::prelude::*;
use rapier3d_urdf::{UrdfLoaderOptions, UrdfMultibodyOptions, UrdfRobot};
use robots::chain::Chain;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

fn iso(p: &Pose) -> Isometry3<f64> {
    let (t, r) = (p.translation, p.rotation);
    Isometry3::from_parts(Translation3::new(t.x as f64, t.y as f64, t.z as f64), UnitQuaternion::from_quaternion(Quaternion::new(r.w as f64, r.x as f64, r.y as f64, r.z as f64)))
}

/// Every link's pose (world) in rapier with the revolute joints at `q` (by joint name).
fn rapier_poses(urdf: &urdf_rs::Robot, q: &HashMap<String, f64>) -> HashMap<String, Isometry3<f64>> {
    let options = UrdfLoaderOptions {
        create_colliders_from_collision_shapes: false,
        create_colliders_from_visual_shapes: false,
        apply_imported_mass_props: true,
        make_roots_fixed: true,
        ..Default::default()
    };
    let robot = UrdfRobot::from_robot(urdf, options, Path::new("."));
    let link_names: Vec<String> = robot.links.iter().map(|l| urdf.links[l.urdf_link_index].name.clone()).collect();
    let joint_names: Vec<String> = robot.joints.iter().map(|j| urdf.joints[j.urdf_joint_index].name.clone()).collect();
    let (mut bodies, mut colliders, mut joints) = (RigidBodySet::new(), ColliderSet::new(), MultibodyJointSet::new());
    let h = robot.insert_using_multibody_joints(&mut bodies, &mut colliders, &mut joints, UrdfMultibodyOptions::DISABLE_SELF_CONTACTS);
    let first = h.joints.iter().find_map(|j| j.joint).expect("a multibody joint");
    let ndofs = joints.get(first).unwrap().0.ndofs();
    let mut disp = vec![0.0f32; ndofs];
    for (jh, name) in h.joints.iter().zip(&joint_names) {
        let (Some(handle), Some(v)) = (jh.joint, q.get(name)) else { continue };
        let (mb, id) = joints.get(handle).unwrap();
        let link = mb.link(id).unwrap();
        disp[link.assembly_id()] = *v as f32 - link.joint().coords()[3];
    }
    let (mb, _) = joints.get_mut(first).unwrap();
    mb.apply_displacements(&disp);
    mb.forward_kinematics(&bodies, true);
    mb.update_rigid_bodies(&mut bodies, true);
    link_names.iter().zip(&h.links).map(|(n, l)| (n.clone(), iso(bodies[l.body].position()))).collect()
}

fn shared(robot: &str) -> PathBuf {
    robots::shared_robots_dir().expect("a shared/robots folder beside the checkout or at /work/shared (set CHIMNEY_SHARED)").join(robot)
}

#[test]
fn chain_and_rapier_put_every_tip_in_the_same_place() {
    let silvia = Path::new(robots::ROBOTS_DIR).join("silvia/silvia.urdf");
    let cases: Vec<(PathBuf, &str, Vec<&str>)> = vec![
        (silvia, "body", vec!["LF_tibia", "LM_tibia", "LR_tibia", "RF_tibia", "RM_tibia", "RR_tibia"]),
        (shared("go1/go1.urdf"), "base", vec!["FR_foot", "FL_foot", "RR_foot", "RL_foot"]),
        (shared("anymal_c/anymal_c.urdf"), "base", vec!["LF_FOOT", "RF_FOOT", "LH_FOOT", "RH_FOOT"]),
        // rapier3d-urdf drops PhantomX's root `base_link` (a bare frame: no inertial, no
        // geometry), so the comparison starts at the body it is fixed to.
        (shared("phantomx/phantomx.urdf"), "MP_BODY", vec!["tibia_rf", "tibia_rm", "tibia_rr", "tibia_lf", "tibia_lm", "tibia_lr"]),
    ];
    let mut seed = 0x5EED_u64;
    let mut unit = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    for (path, root, tips) in cases {
        let urdf = urdf_rs::read_file(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let chains: Vec<Chain> = tips.iter().map(|t| Chain::from_urdf(&urdf, &path, root, t).unwrap()).collect();
        let mut worst: (f64, f64) = (0.0, 0.0);
        for _ in 0..10 {
            let mut q = HashMap::new();
            let mut per_chain = Vec::new();
            for c in &chains {
                let v: Vec<f64> = c.coordinates().iter().map(|j| {
                    let (lo, hi) = (j.limits[0].max(-3.0), j.limits[1].min(3.0));
                    lo + unit() * (hi - lo)
                }).collect();
                for (j, x) in c.coordinates().iter().zip(&v) {
                    q.insert(j.name.clone(), *x);
                }
                per_chain.push(v);
            }
            let poses = rapier_poses(&urdf, &q);
            for (c, v) in chains.iter().zip(&per_chain) {
                let in_rapier = poses[root].inverse() * poses[&c.tip];
                let ours = c.frames(v).1;
                let dp = (in_rapier.translation.vector - ours.translation.vector).norm();
                let dr = (in_rapier.rotation.inverse() * ours.rotation).angle();
                worst = (worst.0.max(dp), worst.1.max(dr));
            }
        }
        println!("{}: {} limbs, tips agree to {:.1e} m and {:.1e} rad", path.file_name().unwrap().to_string_lossy(), chains.len(), worst.0, worst.1);
        // rapier is f32: measured 0.5-2.5e-7 m and 2.4-5.1e-7 rad; asserted 2e-6.
        assert!(worst.0 < 2e-6 && worst.1 < 2e-6, "{}: {worst:?}", path.display());
    }
}
