use planners::contact::{Contact, Posture};
use planners::posture::*;
use nalgebra::*;
fn main() {
    let robot = robots::RobotModel::load(concat!(env!("CARGO_MANIFEST_DIR"), "/../robots/silvia/robot.toml")).unwrap();
    let wpath = std::env::args().nth(1).unwrap_or("worlds/worlds/parallel_walls.toml".into());
    let rounds: usize = std::env::args().nth(2).map(|s| s.parse().unwrap()).unwrap_or(6);
    let z0: f64 = std::env::args().nth(3).map(|s| s.parse().unwrap()).unwrap_or(0.8);
    let world = worlds::World::load(&wpath).unwrap();
    let body = Isometry3::translation(0.0, 0.0, z0);
    let xs = [0.28, 0.0, -0.28];
    let mut contacts = vec![];
    let surf = world.contact_surfaces();
    for (leg, l) in robot.legs.iter().enumerate() {
        let left = l.name.starts_with('L');
        let x = xs[leg % 3];
        let wall = &world.walls[world.wall_index(if left {"left"} else {"right"}).unwrap()];
        let face = wall.face().unwrap();
        let p = face.intersect_line(&Point3::new(x, 0.0, z0 - 0.12), &Vector3::y()).unwrap();
        let s = planners::contact::surface_at(&surf, &p, 1e-3).unwrap();
        contacts.push(Contact { leg, point: p, normal: s.normal, mu: s.mu });
    }
    let start = Posture { body, contacts };
    let nominal = start.contacts.iter().map(|c| body.inverse() * c.point).collect();
    let regions = wall_regions(&world, 0.03);
    for r in &regions { println!("region {} n={:?} min={:?} max={:?}", r.name, r.normal.as_slice(), r.min.coords.as_slice(), r.max.coords.as_slice()); }
    let problem = PostureProblem { start, goal_body: Isometry3::translation(0.0, 0.0, z0 + 0.6), nominal, regions };
    let mut s = PostureSettings { rounds, max_nodes: std::env::var("NODES").ok().and_then(|v| v.parse().ok()).unwrap_or(2000), ..Default::default() };
    if std::env::var("BIGM").is_ok() { s.formulation = RegionFormulation::BigM; }
    if std::env::var("GCS").is_ok() { s.formulation = RegionFormulation::Gcs; }
    let t = std::time::Instant::now();
    let plan = problem.solve(&s).unwrap();
    println!("time {:?} nodes {} gap {} obj {} vars {} bins {} cons {}", t.elapsed(), plan.solution.nodes, plan.solution.gap, plan.solution.objective, plan.variables, plan.binaries, plan.constraints);
    for (j, r) in plan.rounds.iter().enumerate() {
        let post = plan.posture(j);
        let ok = post.model(&robot, 9.81).map(|_| "ik ok".to_string()).unwrap_or_else(|e| e.to_string());
        let fp = planners::force::plan_forces(&robot, &post, &Default::default()).map(|f| format!("s_tau {:.2}", f.s_tau)).unwrap_or_else(|e| e.to_string());
        println!("round {j}: body {:.3?} rot {:.3?} regions {:?} {ok} {fp}", r.body_position, r.rotation, r.regions);
        for f in &r.feet { print!(" {:.3?}", f); }
        println!();
    }
}
