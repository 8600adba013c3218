//! Force-planner solve time (issue 4). Target: at most 0.3 ms median per solve with 6
//! contacts (the dissertation reports ~10 ms per solve with Gurobi, model building
//! included). Measured in the same run: the whole plan (1 + 2 re-linearizations), the
//! 12 critical instants, and, as the baseline, the model building alone.
//!
//! Run: `cargo bench -p planners --bench force_plan`

use nalgebra::{Isometry3, Point3, Vector3};
use planners::contact::{Contact, Posture};
use planners::force::{critical_instants, plan_forces, plan_instants, ForceSettings};
use std::time::Instant;

fn brace(robot: &robots::RobotModel, z: f64) -> Posture {
    let contacts = robot
        .legs
        .iter()
        .enumerate()
        .map(|(leg, l)| {
            let side = if l.name.starts_with('L') { 1.0 } else { -1.0 };
            let x = match &l.name[1..] { "F" => 0.28, "M" => 0.0, _ => -0.28 };
            Contact { leg, point: Point3::new(x, 0.615 * side, z - 0.12), normal: Vector3::new(0.0, -side, 0.0), mu: 1.0, adhesion: 0.0, pull_off: 0.0 }
        })
        .collect();
    Posture { body: Isometry3::translation(0.0, 0.0, z), contacts }
}

fn median_ms(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2] * 1e3
}

fn main() {
    let robot = robots::RobotModel::load(robots::find_robot("silvia", std::path::Path::new(".")).unwrap()).unwrap();
    let posture = brace(&robot, 0.8);
    let one = ForceSettings { relinearizations: 0, ..Default::default() };
    let full = ForceSettings::default();
    let runs = 300;
    for _ in 0..20 {
        plan_forces(&robot, &posture, &one).unwrap();
    }
    let mut model_only = Vec::new();
    let mut solve_wall = Vec::new();
    let mut solve_clarabel = Vec::new();
    let mut plan_wall = Vec::new();
    let mut iterations = Vec::new();
    for _ in 0..runs {
        let t = Instant::now();
        let m = posture.model(&robot, 9.81).unwrap();
        std::hint::black_box(m);
        model_only.push(t.elapsed().as_secs_f64());
        let t = Instant::now();
        let p = plan_forces(&robot, &posture, &one).unwrap();
        solve_wall.push(t.elapsed().as_secs_f64());
        solve_clarabel.push(p.solve_time);
        iterations.push(p.solver_iterations as f64);
        let t = Instant::now();
        std::hint::black_box(plan_forces(&robot, &posture, &full).unwrap());
        plan_wall.push(t.elapsed().as_secs_f64());
    }
    let to = brace(&robot, 0.9);
    let order: Vec<usize> = (0..6).collect();
    let instants = critical_instants(&robot, &posture, &to, &order).unwrap();
    let mut instants_wall = Vec::new();
    for _ in 0..50 {
        let t = Instant::now();
        let plans = plan_instants(&robot, &instants, &full);
        assert!(plans.iter().all(|p| p.is_ok()));
        instants_wall.push(t.elapsed().as_secs_f64());
    }
    let solve = median_ms(solve_wall);
    println!("force planner, SiLVIA braced, 6 contacts, 19 variables, {runs} runs (medians):");
    println!("  model building alone (IK, Jacobians, stiffness): {:.4} ms (baseline)", median_ms(model_only.clone()));
    println!("  one solve, model building + Clarabel:            {solve:.4} ms ({:.1}x the baseline); Clarabel's own solve time {:.4} ms, {} iterations", solve / median_ms(model_only), median_ms(solve_clarabel), median_ms(iterations) / 1e3);
    println!("  whole plan (1 solve + 3 Newton steps on commands): {:.4} ms", median_ms(plan_wall));
    println!("  12 critical instants (12 whole plans):            {:.3} ms", median_ms(instants_wall));
    println!("  target: one solve <= 0.3 ms -> {}", if solve <= 0.3 { "met" } else { "NOT met" });
}
