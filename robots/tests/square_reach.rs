//! The squared reach (`LegKinematics::reach_square`, issue #19): a gripper limb of more
//! joints than a grasp's five conditions has a family of solutions; the reach names the
//! one nearest the limb's reference posture, so that a controller started from its last
//! solution gets the planner's. On SCALER's climbing limbs (closed 5-bars and a wrist)
//! and on a serial six-joint limb generated here, at random targets the limb reaches:
//! the conditions met, the solution stationary in distance to the reference along the
//! family (or held at a limit), no farther from it than Gauss-Newton from the position
//! inverse lands, and a warm start (the solution of a target 1 mm and 0.01 rad away, or
//! the posture the target was made from) giving the cold solution; tracked as the climb
//! controller does (`track_square`), a moving target stays with the exact reach, and
//! one out of reach is an error.

use nalgebra::{DMatrix, DVector, UnitQuaternion, Vector3};
use robots::{LegKinematics, RobotModel};
use std::path::Path;
use worlds::SplitMix64 as Rng;

fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>().sqrt()
}

/// The residual's Jacobian at `q` (`[J_p; ω × axis]`), for the stationarity check.
fn jacobian(leg: &LegKinematics, q: &[f64], axis: &Vector3<f64>) -> DMatrix<f64> {
    let fr = leg.frames(q);
    let a = fr.foot_link.rotation * axis;
    let (jp, jw) = (leg.point_jacobian(&fr, &fr.foot_center, usize::MAX), leg.angular_jacobian(&fr, usize::MAX));
    let mut j = DMatrix::zeros(6, q.len());
    for k in 0..q.len() {
        j.fixed_view_mut::<3, 1>(0, k).copy_from(&jp.column(k));
        j.fixed_view_mut::<3, 1>(3, k).copy_from(&jw.column(k).cross(&a));
    }
    j
}

fn check(name: &str, leg: &LegKinematics, targets: usize, seed: u64) {
    let axis = leg.square.expect("a squared limb");
    let mut rng = Rng(seed);
    let (mut done, mut tries, mut worst_warm, mut worst_slope, mut gained, mut worst_track) = (0, 0, 0.0f64, 0.0f64, 0.0f64, 0.0f64);
    while done < targets {
        tries += 1;
        assert!(tries < 50 * targets, "{name}: too few reachable targets");
        // The reference posture itself first (SCALER's is a wrist singularity, its outer
        // axes in line), then postures within 0.4 rad of it, inside the limits: their
        // foot and axis are the target.
        let q_s: Vec<f64> = match done {
            0 => leg.reference.clone(),
            _ => leg.limits.iter().zip(&leg.reference).map(|(l, r)| (r + (rng.unit() - 0.5) * 0.8).clamp(l[0], l[1])).collect(),
        };
        let fr = leg.frames(&q_s);
        let (center, along) = (fr.foot_center, fr.foot_link.rotation * axis);
        if !center.coords.iter().all(|v| v.is_finite()) {
            continue;
        }
        // A target of a posture inside the limits: it has a solution, the reach must find one.
        let cold = leg.reach_square(&center, &axis, &along, None).unwrap_or_else(|e| panic!("{name}: {q_s:?}'s own target: {e}"));
        if done == 0 {
            assert!(distance(&cold, &leg.reference) < 1e-6, "{name}: the reference's own target reached at {cold:?}");
        }
        let at = leg.frames(&cold);
        let (miss, turn) = ((at.foot_center - center).norm(), (at.foot_link.rotation * axis - along).norm());
        assert!(miss < 1e-8 && turn < 1e-7, "{name}: the reach misses by {miss:.1e} m, {turn:.1e} rad");
        // Stationary: the reference's pull, projected on the family's tangent (the free
        // joints'), vanishes.
        let free: Vec<usize> = (0..cold.len()).filter(|&k| cold[k] > leg.limits[k][0] + 1e-9 && cold[k] < leg.limits[k][1] - 1e-9).collect();
        let j = jacobian(leg, &cold, &axis).select_columns(&free);
        let pull = DVector::from_iterator(free.len(), free.iter().map(|&k| leg.reference[k] - cold[k]));
        let svd = j.clone().svd(true, true);
        let eps = svd.singular_values.max() * 1e-9;
        let pinv = svd.pseudo_inverse(eps).unwrap();
        let slope = ((DMatrix::identity(free.len(), free.len()) - &pinv * &j) * pull).norm();
        worst_slope = worst_slope.max(slope);
        // No farther from the reference than Gauss-Newton from the position inverse.
        let old = leg.inverse(&center).and_then(|q| leg.reach_oriented(&center, &axis, &along, &q));
        if let Ok(old) = old {
            let (d_new, d_old) = (distance(&cold, &leg.reference), distance(&old, &leg.reference));
            assert!(d_new <= d_old + 1e-7, "{name}: the nearest solution {d_new} rad from the reference, Gauss-Newton's {d_old}");
            gained = gained.max(d_old - d_new);
        }
        // A warm start from a target 1 mm and 0.01 rad away gets the same solution.
        let turned = UnitQuaternion::from_scaled_axis(Vector3::new(rng.unit() - 0.5, rng.unit() - 0.5, rng.unit() - 0.5).normalize() * 0.01);
        let (c2, a2) = (center + Vector3::new(rng.unit() - 0.5, rng.unit() - 0.5, rng.unit() - 0.5).normalize() * 1e-3, turned * along);
        let Ok(cold2) = leg.reach_square(&c2, &axis, &a2, None) else { continue };
        let warm2 = leg.reach_square(&c2, &axis, &a2, Some(&cold)).unwrap_or_else(|e| panic!("{name}: the warm start fails where the cold one does not: {e}"));
        // And started from the posture the target was made from (a solution of it, on
        // its family): the same nearest one.
        let from_own = leg.reach_square(&center, &axis, &along, Some(&q_s)).unwrap();
        worst_warm = worst_warm.max(distance(&cold2, &warm2)).max(distance(&cold, &from_own));
        // Tracked as a controller does (each cycle from its last answer, to
        // `robots::TRACKING`): a target moving 20 µm a cycle stays with the exact reach.
        let (dir, mut last) = (Vector3::new(rng.unit() - 0.5, rng.unit() - 0.5, rng.unit() - 0.5).normalize(), cold.clone());
        for k in 1..=20 {
            let c = center + dir * (2e-5 * k as f64);
            let Ok(exact) = leg.reach_square(&c, &axis, &along, Some(&last)) else { break };
            last = leg.track_square(&c, &axis, &along, Some(&last), robots::TRACKING).unwrap_or_else(|e| panic!("{name}: tracking fails where the exact reach does not: {e}"));
            worst_track = worst_track.max(distance(&exact, &last));
        }
        // A target far out of reach is an error from the last answer, not a posture.
        assert!(leg.track_square(&(center + dir * 1.0), &axis, &along, Some(&last), robots::TRACKING).is_err(), "{name}: a target 1 m away tracked");
        done += 1;
    }
    println!("{name}: {targets} targets ({tries} tried): slope along the family at most {worst_slope:.1e}, warm vs cold {worst_warm:.1e} rad, tracked within {worst_track:.1e} rad of the exact reach, up to {gained:.3} rad nearer the reference than Gauss-Newton");
    assert!(worst_slope < 1e-7, "{name}: not the nearest solution, slope {worst_slope}");
    assert!(worst_warm < 1e-7, "{name}: a warm start gives another solution, {worst_warm} rad away");
    // Converged to 1e-6 rad a step: within ten of it.
    assert!(worst_track < 1e-5, "{name}: tracking {worst_track} rad off the exact reach");
}

#[test]
fn scalers_gripper_limbs_reach_square_nearest_their_reference() {
    let r = RobotModel::load(robots::find_robot("scaler/climbing", Path::new(".")).unwrap()).unwrap().squaring_grippers();
    assert_eq!(r.legs.iter().filter(|l| l.kinematics.square.is_some()).count(), 4);
    for leg in r.legs.iter().take(2) {
        check(&format!("SCALER {}", leg.name), &leg.kinematics, 20, 7);
    }
}

#[test]
fn a_generated_six_joint_limb_reaches_square_nearest_its_reference() {
    let dir = std::env::temp_dir().join(format!("chimney-square-reach-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let reference = [0.0, -0.3, 1.2, 0.1, 0.4, 0.0];
    let path = robots::generated::hexapod(&dir, &robots::generated::six_joint_leg(), 0.12, &reference).unwrap();
    let mut r = RobotModel::load(&path).unwrap();
    // Its wrist's last axis squared: the foot link's x along the contact direction.
    let mut leg = r.legs.swap_remove(0).kinematics;
    leg.square = Some(Vector3::x());
    check("generated six-joint limb", &leg, 30, 11);
    std::fs::remove_dir_all(&dir).ok();
}
