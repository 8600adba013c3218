//! One leg of SiLVIA, body fixed, gravity off, pushing its foot into a wall: the
//! contact force against the limb stiffness model (eq 4.7) and the servo torque clamp.

use crate::common;

use nalgebra::Vector3;
use planners::compliance::limb_stiffness;
use sim::physics::BuildOptions;
use sim::{Run, Setup};
use sim::sensors::foot_contact;

const LEG: &str = "LM";

/// One leg of the brace, without gear play (the limb stiffness model has none).
fn one_leg_setup(push: f64) -> Setup {
    let mut loaded = common::without_play(common::brace());
    let sc = &mut loaded.scenario;
    sc.stance.feet.retain(|k, _| k == LEG);
    sc.stance.push = push;
    sc.physics.gravity = 0.0;
    Setup::plan(loaded).unwrap()
}

/// Runs to rest and returns (run, leg index).
fn settle(setup: &Setup, seconds: f64) -> (Run<'_>, usize) {
    let mut run = Run::new(setup, BuildOptions { fixed_base: true }).unwrap();
    let steps = (seconds / setup.scenario.physics.dt) as usize;
    for _ in 0..steps {
        run.step();
    }
    let leg = setup.robot.legs.iter().position(|l| l.name == LEG).unwrap();
    (run, leg)
}

#[test]
fn contact_force_matches_limb_stiffness_for_a_2cm_push() {
    let setup = one_leg_setup(0.02);
    let (run, leg) = settle(&setup, 1.5);
    let hold = setup.stance.footholds[leg].as_ref().unwrap();
    let body = setup.stance.body_pose;
    let kin = &setup.robot.legs[leg].kinematics;
    let toward = body.rotation.inverse() * -hold.normal;
    let j = kin.contact_jacobian(&hold.q_touch, &toward);
    let k_body = limb_stiffness(&j, &setup.robot.leg_joint_stiffness(leg)).unwrap();
    let r = body.rotation.to_rotation_matrix();
    let k_world = r * k_body * r.transpose();
    // The foot is commanded 2 cm into the wall and held there by it: f = K dx on the wall.
    let dx: Vector3<f64> = -hold.normal * 0.02;
    let predicted_on_foot = -(k_world * dx);
    let measured = foot_contact(run.physics(), leg).force();
    // The torques the servos report are the ones the wall's force balances: τ = −Jᵀf (eq 4.3).
    let l = &setup.robot.legs[leg];
    let q: Vec<f64> = l.joints.iter().map(|&jj| run.servos()[jj].position).collect();
    let reaction = kin.contact_jacobian(&q, &toward).transpose() * (r.transpose() * measured);
    // README: within 0.01 %; asserted at that, on the joints that carry the push.
    for k in 0..3 {
        let reported = run.servos()[l.joints[k]].torque();
        let rel = (reported + reaction[k]).abs() / reported.abs().max(1.0);
        println!("joint {k}: servo {reported:.6} N·m, Jᵀf {:.6} N·m, {:.5} % apart", -reaction[k], rel * 100.0);
        assert!(rel < 1e-4, "joint {k}: servo reports {reported}, contact gives {}", -reaction[k]);
    }
    let err = (measured - predicted_on_foot).norm() / predicted_on_foot.norm();
    println!("K (N/m) = {k_world:.1}\npredicted {predicted_on_foot:.3}\nmeasured  {measured:.3}\nrelative error {:.2} %", err * 100.0);
    assert!(predicted_on_foot.norm() > 20.0, "a 2 cm push should give tens of newtons");
    assert!(err < 0.05, "contact force off the stiffness model by {:.2} %", err * 100.0);
}

#[test]
fn a_push_beyond_the_limit_saturates_at_tau_max() {
    let setup = one_leg_setup(0.15);
    let (run, leg) = settle(&setup, 2.0);
    let l = &setup.robot.legs[leg];
    // The joint the law asks most of must be saturated...
    let (k_sat, demand) = l
        .joints
        .iter()
        .enumerate()
        .map(|(k, &j)| (k, run.servos()[j].demand().abs()))
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap();
    let tau_max = setup.robot.joints[l.joints[k_sat]].law.torque_max;
    assert!(demand > 1.2 * tau_max, "push should ask for more than the limit: {demand} vs {tau_max}");
    // ...and the torque the wall's force makes about it, τ = Jᵀf (eq 4.3), is the limit.
    let q: Vec<f64> = l.joints.iter().map(|&j| run.servos()[j].position).collect();
    let hold = setup.stance.footholds[leg].as_ref().unwrap();
    let body = setup.stance.body_pose;
    let toward = body.rotation.inverse() * -hold.normal;
    let j = l.kinematics.contact_jacobian(&q, &toward);
    let f_on_foot_body = body.rotation.inverse() * foot_contact(run.physics(), leg).force();
    let tau = j.transpose() * f_on_foot_body;
    let err = (tau[k_sat].abs() - tau_max).abs() / tau_max;
    println!("joint {} demand {demand:.2} N·m, torque from contact {:.3} N·m, limit {tau_max} N·m, error {:.3} %", l.kinematics.joint_names[k_sat], tau[k_sat], err * 100.0);
    assert!(err < 0.01, "saturated torque off the limit by {:.3} %", err * 100.0);
}
