//! The coupled planner's two-mode formulation (section 5.2.4.3, Fig 5.12 top right; issue
//! #17): a ground mode and a wall mode learned from two kinds of envelope data (a Gaussian
//! mixture of two, `chimney envelope-modes`), one binary a posture choosing which, so that
//! SiLVIA's plan from the ground onto the walls switches from walking to climbing by itself
//! and the binaries say where it does.

use crate::common;

use sim::physics::Touchable;
use sim::Setup;

fn chimney(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_chimney")).args(args).current_dir(common::root()).output().unwrap()
}

#[test]
fn silvia_steps_from_the_ground_onto_the_walls_and_the_modes_say_where() {
    let setup = Setup::load(common::root().join("worlds/scenarios/ground_to_wall.toml")).unwrap();
    let sim::tasks::TaskPlan::Climb(climb) = &setup.task else { panic!("a climb") };
    let report = climb.coupled.clone().expect("the coupled planner made the postures");
    println!("{}", report.line());
    // One binary a posture over the two learned modes.
    assert!(report.envelope.ends_with("envelopes/ground_wall.toml"), "{report:?}");
    assert_eq!(report.modes.len(), 5, "{report:?}");
    // Each posture's mode is the kind of surface its feet stand on: the start on the
    // ground (walking), every round after on the walls (climbing).
    let plan = &climb.plan;
    for (j, (modes, round)) in report.modes.iter().zip(&plan.rounds).enumerate() {
        for (c, (mode, &r)) in modes.iter().zip(&round.regions).enumerate() {
            let Some(mode) = mode else { continue };
            let up = plan.region_data[r].faces_up();
            assert_eq!(mode, if up { "ground" } else { "wall" }, "round {j}, contact {c} on {}", plan.region_names[r]);
        }
        let chosen: Vec<&String> = modes.iter().flatten().collect();
        assert!(!chosen.is_empty() && chosen.iter().all(|m| *m == chosen[0]), "round {j}: one mode a posture, {modes:?}");
    }
    assert!(report.modes[0].iter().flatten().all(|m| m == "ground") && report.modes[1..].iter().flatten().flatten().all(|m| m == "wall"), "{:?}", report.modes);
    // Measured: 0.142 m of 0.140, slip 1.20 mm, forces 2.3 % / 6.0 %, simulated S_mu 1.58.
    let r = crate::coupled::climbs(&setup, &report, "ground to wall", 0.12, 0.01, 4);
    // Every foot ends pressed on its wall, none on the ground.
    let last = plan.rounds.last().unwrap();
    for (leg, &reg) in plan.legs.iter().zip(&last.regions) {
        let name = &setup.robot.legs[*leg].name;
        let wall = setup.world.wall_index(&plan.region_names[reg]).expect("a wall");
        let fc = &r.feet.iter().find(|f| &f.leg == name).unwrap().final_contact;
        assert!(fc.touching == Some(Touchable::Wall(wall)) && fc.normal_force > 15.0, "{name}: {fc:?}");
    }
}

/// The wall-only learned envelope (worlds/envelopes/climb_patches.toml) has no box for a
/// foot on the ground: P1 of the same climb has no solution, named as such (exit 1).
#[test]
fn one_wall_mode_cannot_hold_the_start_on_the_ground() {
    let loaded = sim::Loaded::load(common::root().join("worlds/scenarios/ground_to_wall.toml")).unwrap();
    let worlds::Task::Climb(mut task) = loaded.scenario.task.clone() else { panic!("a climb") };
    task.coupled.as_mut().unwrap().insert("envelope".into(), "../envelopes/climb_patches.toml".into());
    let message = crate::coupled::no_force_plan(&loaded, &task);
    assert!(message.contains("no coupled plan"), "{message}");
}

/// `chimney envelope-modes` on the two shipped datasets reproduces the shipped envelope
/// byte for byte (the mixture starts deterministically); bad input is exit 2 naming the
/// file and field, in the command and in a scenario's envelope file.
#[test]
fn the_modes_are_learned_again_as_shipped_and_bad_input_is_named() {
    let dir = common::scratch("two-mode");
    let out = dir.join("modes.toml");
    let o = chimney(&["envelope-modes", "--train", "worlds/envelopes/ground_train.jsonl", "--train", "worlds/envelopes/climb_patches_train.jsonl", "--out", out.to_str().unwrap()]);
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    assert_eq!(o.status.code(), Some(0), "{text}{}", String::from_utf8_lossy(&o.stderr));
    println!("{text}");
    let shipped = std::fs::read_to_string(common::root().join("worlds/envelopes/ground_wall.toml")).unwrap();
    assert_eq!(std::fs::read_to_string(&out).unwrap(), shipped, "the shipped envelope is what the command makes");
    // Each file's feasible problems fall in their own mode's boxes, none in the other's.
    // (The README's counts: 262 of the ground's 288, 184 of the walls' 356.)
    for (file, own, other, count) in [("ground_train.jsonl", "ground", "wall", 262), ("climb_patches_train.jsonl", "wall", "ground", 184)] {
        let line = text.lines().find(|l| l.contains(file) && l.contains("in the modes' boxes")).unwrap();
        let held = |mode: &str| line.split(&format!("{mode}: ")).nth(1).and_then(|r| r.split(' ').next()).unwrap().parse::<usize>().unwrap();
        assert!(held(own) == count && held(other) == 0, "{line}");
    }
    // Bad input to the command.
    let robot = dir.join("scaler.jsonl");
    let data = std::fs::read_to_string(common::root().join("worlds/envelopes/ground_train.jsonl")).unwrap();
    std::fs::write(&robot, data.replacen("\"robot\":\"SiLVIA\"", "\"robot\":\"SCALER\"", 1)).unwrap();
    for (args, named) in [
        (vec!["--train", "worlds/envelopes/ground_train.jsonl", "--clusters", "1"], "--clusters".to_string()),
        (vec!["--train", "worlds/envelopes/ground_train.jsonl", "--train", robot.to_str().unwrap()], robot.display().to_string()),
        (vec!["--train", "worlds/envelopes/nowhere.jsonl"], "nowhere.jsonl".to_string()),
    ] {
        let mut all = vec!["envelope-modes", "--out", out.to_str().unwrap()];
        all.extend(args);
        let o = chimney(&all);
        let e = String::from_utf8_lossy(&o.stderr).into_owned();
        assert_eq!(o.status.code(), Some(2), "{all:?}: {e}");
        assert!(e.contains(&named) && !e.contains("panicked"), "{all:?}: {e}");
    }
    // Bad multi-mode files named by a scenario.
    let scenario = std::fs::read_to_string(common::root().join("worlds/scenarios/ground_to_wall.toml")).unwrap().replace("world = \"../worlds/", &format!("world = \"{}/worlds/worlds/", common::root().display()));
    let second = shipped.match_indices("[[modes]]").nth(1).unwrap().0;
    let bad = [
        ("one.toml", shipped[..second].to_string(), "one mode"),
        ("twice.toml", shipped.replacen("name = \"wall\"", "name = \"ground\"", 1), "modes[1].name"),
        ("both.toml", format!("{shipped}\n[[limbs]]\nleg = \"LF\"\nposition = [[0, 0, 0], [1, 1, 1]]\nforce = [[0, 0, 0], [1, 1, 1]]\n"), "not both"),
        ("leg.toml", shipped.replacen("leg = \"RR\"", "leg = \"LF\"", 1), "modes.ground.limbs"),
    ];
    for (name, body, field) in bad {
        std::fs::write(dir.join(name), &body).unwrap();
        let s = dir.join(format!("s-{name}"));
        std::fs::write(&s, scenario.replace("\"../envelopes/ground_wall.toml\"", &format!("{:?}", dir.join(name).display().to_string()))).unwrap();
        let o = chimney(&["plan", s.to_str().unwrap()]);
        let e = String::from_utf8_lossy(&o.stderr).into_owned();
        assert_eq!(o.status.code(), Some(2), "{name}: {e}");
        assert!(e.contains("task.coupled.envelope") && e.contains(name) && e.contains(field) && !e.contains("panicked"), "{name}: {e}");
    }
}

/// Table 5.2's columns for the two-mode envelope on each terrain's held-back problems
/// (P1 with a binary a mode is feasible when P1 in one mode's boxes is): on the walls it
/// keeps the wall-only fit's record, on the ground it is feasible where P is about as
/// often as the ground's own fit.
#[test]
fn the_two_modes_tell_each_terrains_held_back_problems_apart() {
    use planners::coupled::learning::validate::{validate, validate_modes, Validation};
    use planners::coupled::learning::{cluster, Dataset};
    let env = sim::tasks::climb::coupled::read_envelope(&common::root().join("worlds/envelopes/ground_wall.toml")).unwrap();
    for (scenario, train, held, want) in [
        // Measured: 2 modes 97.6 % correct feasible, 100 % correct infeasible (100 % where
        // only the moments make P infeasible); the wall-only fit 95.7 %, 100 %.
        ("climb_patches.toml", "climb_patches_train.jsonl", "climb_patches_validate.jsonl", [0.95, 1.0]),
        // Measured: 87.1 % correct feasible (no held-back ground problem is infeasible with
        // five feet down); the ground-only fit 89.7 %.
        ("walk_stairs.toml", "ground_train.jsonl", "ground_validate.jsonl", [0.84, 0.0]),
    ] {
        let base = sim::Loaded::load(common::root().join("worlds/scenarios").join(scenario)).unwrap();
        let held = Dataset::read(&common::root().join("worlds/envelopes").join(held)).unwrap();
        let (family, _) = sim::envelope_data::family_of(&base, Some(held.header.down), held.header.cells, held.header.family.clone()).unwrap();
        let legs: Vec<String> = family.base.limbs.iter().map(|l| l.leg.clone()).collect();
        let boxes: Vec<Vec<_>> = env.modes.iter().map(|m| legs.iter().map(|leg| m.limbs.iter().find(|l| &l.leg == leg).unwrap().clone()).collect()).collect();
        let refs: Vec<&[_]> = boxes.iter().map(|b| b.as_slice()).collect();
        let two = validate_modes(&family, &held, &refs, 2).unwrap();
        let own = cluster::fit(&Dataset::read(&common::root().join("worlds/envelopes").join(train)).unwrap(), &Default::default()).unwrap();
        let one = validate(&family, &held, &own, 2).unwrap();
        println!("{scenario}:\n{}\n{}\n{}", Validation::HEADER, two.row("2 modes"), one.row("own fit"));
        assert!(two.p1_correct_feasible >= want[0] && two.p1_correct_feasible >= one.p1_correct_feasible - 0.05, "{scenario}: {two:?} vs {one:?}");
        assert!(two.infeasible == 0 || two.p1_correct_infeasible >= want[1].min(one.p1_correct_infeasible), "{scenario}: {two:?} vs {one:?}");
    }
}

/// `mode_binary = "limb"`: a binary a mode for each limb at each posture (where an
/// instant has it down there). On the first two rounds of the same climb, every limb's
/// mode is the kind of surface its foothold of that round is on.
#[test]
fn a_mode_a_limb_follows_each_foot_from_the_ground_onto_its_wall() {
    let mut loaded = sim::Loaded::load(common::root().join("worlds/scenarios/ground_to_wall.toml")).unwrap();
    let worlds::Task::Climb(mut task) = loaded.scenario.task.clone() else { panic!("a climb") };
    task.posture.insert("rounds".into(), toml::Value::Integer(2));
    task.coupled.as_mut().unwrap().insert("mode_binary".into(), "limb".into());
    task.coupled.as_mut().unwrap().insert("max_nodes".into(), toml::Value::Integer(20));
    loaded.scenario.task = worlds::Task::Climb(task.clone());
    let stance = sim::stance::plan_stance(&loaded.robot, &loaded.world, &loaded.scenario, &[]).unwrap();
    let (problem, ps, _, order) = sim::tasks::climb::posture_problem(&loaded.robot, &loaded.world, &loaded.scenario, &task, &stance, &[]).unwrap();
    let c = sim::tasks::climb::coupled::coupled_problem(&loaded.robot, &loaded.scenario, &task, &problem, &ps, &order).unwrap().unwrap();
    let p1 = c.problem.solve_p1(&ps, &c.settings).unwrap();
    println!("{} binaries; modes {:?}", p1.binaries, p1.modes);
    // A mode a limb and posture where an instant has the limb down there: the start's
    // five (the first limb to move never stands on its start foothold at a lift instant),
    // round 1's six, the last round's five (the last limb to move leaves it unloaded).
    let used: usize = p1.modes.iter().map(|r| r.iter().flatten().count()).sum();
    assert_eq!(used, 5 + 6 + 5, "{:?}", p1.modes);
    let plan = &p1.plan;
    for (j, (modes, round)) in p1.modes.iter().zip(&plan.rounds).enumerate() {
        for (mode, &r) in modes.iter().zip(&round.regions) {
            if let Some(k) = mode {
                assert_eq!(c.problem.modes[*k].name, if plan.region_data[r].faces_up() { "ground" } else { "wall" }, "round {j}: {}", plan.region_names[r]);
            }
        }
    }
}
