//! The spine gripper's costs (issue #13 item 8) against a physics step of SCALER
//! (climbing) measured in the same run: a step with its LF gripper holding a hold (the
//! grasp checked every step), the same robot's step in a world without holds (no grasp
//! checks, the baseline), one GP prediction (eq 3.5-3.6) and one posterior draw, and
//! the GP's fit to the shipped 200 samples.
//!
//! Run: `cargo bench -p sim --bench grasp`.

use sim::{Run, Setup};
use std::hint::black_box;
use std::path::Path;
use std::time::Instant;

fn per_call(n: usize, mut f: impl FnMut(usize)) -> f64 {
    let t0 = Instant::now();
    for i in 0..n {
        f(i);
    }
    t0.elapsed().as_secs_f64() / n as f64
}

/// SCALER with its LF grasp point on a hold of a wall at y = 0.43 m (tests/suite/grasp.rs),
/// the body in the hand; `holds` false: the same wall without the hold.
fn scenario(dir: &Path, holds: bool) -> std::path::PathBuf {
    let hold = if holds { "[[holds]]\nname = \"h\"\nwall = \"left\"\nu = 0.1355\nv = 0.3\nsize = [0.08, 0.06, 0.03]\nmu = 0.9\n" } else { "" };
    let world = dir.join(format!("wall-{holds}.toml"));
    std::fs::write(&world, format!("[ground]\nheight = 0.0\nmu = 0.8\n\n[[walls]]\nname = \"left\"\npoint = [0.0, 0.43, 0.0]\nnormal = [0.0, -1.0, 0.0]\nwidth = 2.0\nheight = 2.0\nmu = 0.6\n\n{hold}")).unwrap();
    let robot = Path::new(robots::ROBOTS_DIR).join("scaler/climbing.toml");
    let feet = if holds { "LF = { hold = \"h\" }" } else { "LF = { wall = \"left\", x = 0.1355, z = -0.3 }" };
    let s = format!("name = \"grasp-bench\"\nrobot = {:?}\nworld = {:?}\nseed = 3\nduration = 60.0\n\n[physics]\nbacklash = false\nsubsteps = 2\n\n[bus]\nin_loop = false\n\n[stance]\nbody_position = [0.0, 0.0, 0.6]\npush = 0.01\npush_ramp = 60.0\nrelease = 1.0\n\n[stance.feet]\n{feet}\n\n[task]\nkind = \"hold\"\n\n[success]\nmax_creep_speed = 1.0\nmax_slip = 1.0\nmin_body_height = 0.3\nmax_torque_ratio = 10.0\n", robot.display().to_string(), world.display().to_string());
    let path = dir.join(format!("grasp-{holds}.toml"));
    std::fs::write(&path, s).unwrap();
    path
}

fn step_time(path: &Path) -> (f64, usize) {
    let setup = Setup::load(path).unwrap();
    let mut run = Run::new(&setup, Default::default()).unwrap();
    while run.physics().time < 0.5 {
        run.step();
    }
    let holding = (0..setup.robot.grippers.len()).filter(|&g| run.grasping().holding(g)).count();
    (per_call(2000, |_| run.step()), holding)
}

fn main() {
    let dir = std::env::temp_dir().join(format!("chimney-grasp-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let data = planners::grasp::dataset::read(&Path::new(robots::ROBOTS_DIR).join("scaler/grasp_shear.csv")).unwrap();
    let t0 = Instant::now();
    let gp = planners::grasp::ShearGp::fit(&data).unwrap();
    let fit = t0.elapsed().as_secs_f64();
    // Interleaved, twice each: the machine is noisy.
    let mut with = Vec::new();
    let mut without = Vec::new();
    for _ in 0..2 {
        let (t, holding) = step_time(&scenario(&dir, true));
        assert_eq!(holding, 1, "the LF gripper holds its hold");
        with.push(t);
        without.push(step_time(&scenario(&dir, false)).0);
    }
    let min = |v: &[f64]| v.iter().cloned().fold(f64::INFINITY, f64::min);
    let (step, base) = (min(&with), min(&without));
    let state = [0.1, -0.05, 0.3, 0.8];
    let predict = per_call(20_000, |i| {
        black_box(gp.predict(&[state[0] + 1e-9 * i as f64, state[1], state[2], state[3]]));
    });
    let mut rng = worlds::SplitMix64(1);
    let draw = per_call(20_000, |_| {
        black_box(gp.draw(&state, &mut rng));
    });
    println!("SCALER (climbing) physics step, 42 joints, 2 substeps:");
    println!("  without holds (baseline)      {:8.1} µs", base * 1e6);
    println!("  one gripper holding, checked  {:8.1} µs  ({:+.1} % of the baseline)", step * 1e6, (step / base - 1.0) * 100.0);
    println!("GP on {} samples:", data.len());
    println!("  prediction (eq 3.5-3.6)       {:8.2} µs  ({:.2} % of a step)", predict * 1e6, predict / base * 100.0);
    println!("  posterior draw                {:8.2} µs  ({:.2} % of a step)", draw * 1e6, draw / base * 100.0);
    println!("  fit (log marginal likelihood) {:8.2} s   ({:.0} steps)", fit, fit / base);
}
