//! Learned integer strategies (issue 18, item 2; chapter 7): the shipped dataset of
//! solved step-climb problems (`chimney posture-data worlds/scenarios/climb_step.toml
//! --samples 600 --seed 1 --out worlds/strategies/climb_step.jsonl`), each problem kept
//! out in turn (leave-one-out): the K nearest of the others (by the metric learned from
//! them) propose their strategies,
//! and the best feasible one is the plan. It never beats the proven optimum, always
//! passes the posture planner's constraint check, and is within 1 % of the optimum on
//! most; a scenario names a dataset and plans from it; bad datasets are exit 2.

use crate::common;
use crate::posture_plan::check_constraints;

use planners::strategies::metric::{self, MetricSettings};
use planners::strategies::reduce::{self, Reduce, ReduceSettings};
use planners::strategies::{plan, Dataset, Knn, KnnSettings, StrategySolver};
use sim::posture_data::Family;
use sim::Loaded;

fn shipped() -> Dataset {
    Dataset::read(&common::root().join("worlds/strategies/climb_step.jsonl")).unwrap()
}

/// A learned plan for the dataset's problem `s` against its proven optimum: never below
/// it (beyond the gap it was proven to), its bound and gap consistent, through the
/// constraint check. The optimum, the plan's objective and how far above it is.
fn judge(problem: &planners::posture::PostureProblem, settings: &planners::posture::PostureSettings, plan: &planners::posture::PosturePlan, s: &planners::strategies::Sample) -> (f64, f64, f64) {
    let optimum = s.objective.unwrap();
    let got = plan.solution.objective;
    assert!(got >= optimum * (1.0 - settings.gap) - 1e-9, "problem {}: {got} below the optimum {optimum}", s.index);
    assert!(plan.solution.bound <= got + 1e-9 && plan.solution.gap >= 0.0);
    check_constraints(problem, settings, plan);
    (optimum, got, (got - optimum) / optimum.abs())
}

#[test]
fn nearest_strategies_plan_problems_kept_out_of_the_dataset() {
    let data = shipped();
    let family = Family::of(Loaded::load(common::root().join("worlds/scenarios/climb_step.toml")).unwrap()).unwrap();
    assert_eq!(data.header.theta, family.names);
    let solved: Vec<_> = data.samples.iter().filter(|s| s.strategy.is_some()).collect();
    assert!(solved.len() >= 100, "{} solved problems of {}", solved.len(), data.samples.len());
    let (mut within, mut tried, mut times) = (0, 0, Vec::new());
    for s in solved.iter().take(12) {
        let mut others = data.clone();
        others.samples.retain(|o| o.index != s.index);
        // The nearest by the metric learned from the others (a scenario's default).
        let knn = Knn::with_scale(&others, metric::fit(&others, &MetricSettings::default()).scale);
        let (problem, settings) = family.problem(&s.theta).unwrap();
        let t = std::time::Instant::now();
        let learned = plan(&problem, &settings, &knn, &s.theta, &KnnSettings { fallback: false, ..KnnSettings::default() }).unwrap_or_else(|e| panic!("problem {}: {e}", s.index));
        times.push(t.elapsed().as_secs_f64());
        tried += 1;
        let (optimum, got, rel) = judge(&problem, &settings, &learned.plan, s);
        println!("problem {}: optimum {optimum:.6}, learned {got:.6} (+{:.2} %), {} of {} feasible, {:.3} s", s.index, rel * 100.0, learned.feasible, learned.tried, times.last().unwrap());
        if rel <= 0.01 {
            within += 1;
        }
    }
    println!("{within} of {tried} within 1 % of the optimum; median {:.3} s", {
        times.sort_by(f64::total_cmp);
        times[times.len() / 2]
    });
    // (Measured: 12 of 12, the worst +0.99 %, with the 600-problem dataset; 8 of 12, the
    // worst +8.5 %, with the 120 it had before. Asserted at 10 of 12.)
    assert!(within * 12 >= tried * 10, "only {within} of {tried} within 1 %");
}

/// The metric learned from the shipped dataset by leave-one-out (`planners::strategies::
/// metric`): more of its problems find their own strategy among their 10 nearest than by
/// θ's spread alone, the steps' depths (2-6 cm, which no foothold stands on) weigh
/// nothing, and every other component at least its spread's share.
#[test]
fn the_learned_metric_finds_more_problems_their_strategy_and_weighs_the_depths_least() {
    let data = shipped();
    let m = metric::fit(&data, &MetricSettings::default());
    println!("weights {:?} on {:?}: {} of {} find their own strategy among their 10 nearest ({} by the spread alone)", m.weights, data.header.theta, m.matched, m.judged, m.matched_unweighted);
    // (Measured: 402 of 452 against 318; weights [2, 2, 0, 2, 2, 0, 1]. Asserted: 40 more,
    // the depths' 0 and the others at least 1.)
    assert!(m.matched >= m.matched_unweighted + 40, "{} weighted against {} by the spread", m.matched, m.matched_unweighted);
    for (name, w) in data.header.theta.iter().zip(&m.weights) {
        if name.ends_with("_depth") {
            assert_eq!(*w, 0.0, "{name}: weights {:?}", m.weights);
        } else {
            assert!(*w >= 1.0, "{name}: weights {:?}", m.weights);
        }
    }
}

/// One kept solver for every strategy a problem's neighbours propose (each strategy's
/// data written into a solver of one structure, holding only the lazy rows the
/// strategies so far needed): each plan as a solver set up for that strategy alone with
/// every row gives it (within the interior-point tolerance), through the constraint
/// check (which checks every row, the lazy ones too); the solver holds fewer than a
/// third of the rows; two solvers given the same strategies in the same order agree bit
/// for bit, in another order within the tolerance.
#[test]
fn one_kept_solver_solves_each_strategy_as_its_own_solver_does() {
    let data = shipped();
    let family = Family::of(Loaded::load(common::root().join("worlds/scenarios/climb_step.toml")).unwrap()).unwrap();
    let knn = Knn::new(&data);
    let theta = family.theta(data.header.seed + 7, 0); // a problem the dataset has not seen
    let (problem, settings) = family.problem(&theta).unwrap();
    let proposals = knn.propose(&theta, 10);
    let mut a = StrategySolver::new(&problem, &settings, proposals[0]).unwrap();
    let mut b = StrategySolver::new(&problem, &settings, proposals[0]).unwrap();
    let mut feasible = 0;
    let forward: Vec<_> = proposals
        .iter()
        .map(|st| {
            let plan = a.solve(st).unwrap();
            // Its program rewritten from the last one's is the one built for it alone.
            let own = problem.strategy_model(&settings, st).unwrap();
            let rows = |p: &planners::mip::Program| p.rows.iter().map(|r| format!("{} {:?} {:?} {} {}", r.name, r.terms, r.sense, r.rhs, r.lazy)).collect::<Vec<_>>();
            assert_eq!(rows(a.program()), rows(&own), "a rewritten program's rows");
            assert_eq!((&a.program().lower, &a.program().upper, &a.program().linear), (&own.lower, &own.upper, &own.linear));
            plan
        })
        .collect();
    for (st, kept) in proposals.iter().zip(&forward) {
        let own = problem.solve_strategy(&settings, st, None).unwrap();
        match (kept, own) {
            (Some(k), Some(o)) => {
                let (x, y) = (k.solution.objective, o.solution.objective);
                // (Both stop within 1e-7 in objective units of the optimum, ~0.3 here.)
                assert!((x - y).abs() <= 1e-6 * y.abs().max(1.0), "kept {x} vs its own solver's {y}");
                check_constraints(&problem, &settings, k);
                feasible += 1;
            }
            (None, None) => {}
            (k, o) => panic!("kept solver {:?}, its own {:?}", k.as_ref().map(|p| p.solution.objective), o.map(|p| p.solution.objective)),
        }
    }
    assert!(feasible >= 2, "{feasible} of {} proposals feasible: too few to compare", proposals.len());
    // (Each time the rows grew, the strategy was solved again, by a solver set up anew.)
    assert_eq!(a.rewritten(), proposals.len() + a.grown(), "a strategy's program of another structure");
    assert!(3 * a.rows() < a.program().rows.len(), "the kept solver holds {} of {} rows", a.rows(), a.program().rows.len());
    let bits = |p: &Option<planners::posture::PosturePlan>| p.as_ref().map(|p| p.solution.x.iter().map(|v| v.to_bits()).collect::<Vec<_>>());
    let again: Vec<_> = proposals.iter().map(|st| b.solve(st).unwrap()).collect();
    for (f, g) in forward.iter().zip(&again) {
        assert_eq!(bits(f), bits(g), "the same strategies in the same order differ");
    }
    let mut c = StrategySolver::new(&problem, &settings, proposals[0]).unwrap();
    let backward: Vec<_> = proposals.iter().rev().map(|st| c.solve(st).unwrap()).collect();
    for (f, r) in forward.iter().zip(backward.iter().rev()) {
        let (x, y) = (f.as_ref().map(|p| p.solution.objective), r.as_ref().map(|p| p.solution.objective));
        assert_eq!(x.is_some(), y.is_some(), "feasible in one order only");
        if let (Some(x), Some(y)) = (x, y) {
            assert!((x - y).abs() <= 1e-6 * y.abs().max(1.0), "{x} forward, {y} backward");
        }
    }
}

/// Each solved problem of a dataset keeps its plan's active lazy rows (the reachable
/// boxes and step bounds it meets within 2 cm: section 7.1.2's stored active sets), and
/// `chimney posture-data` fills them in for a dataset written before they were kept (the
/// shipped file's first four problems, their rows taken out): the same rows as the
/// shipped ones, a small share of the lazy rows. Seeded with its own rows, a problem's
/// strategy solver needs no row they lack, and its plan is the exact optimum stored.
#[test]
fn a_dataset_keeps_each_plans_active_rows_and_posture_data_fills_in_an_old_ones() {
    let dir = common::scratch("active-rows");
    let shipped_text = std::fs::read_to_string(common::root().join("worlds/strategies/climb_step.jsonl")).unwrap();
    let old: Vec<String> = shipped_text
        .lines()
        .take(5)
        .map(|line| {
            let mut v: serde_json::Value = serde_json::from_str(line).unwrap();
            v.as_object_mut().unwrap().remove("active");
            v.to_string()
        })
        .collect();
    let out = dir.join("old.jsonl");
    std::fs::write(&out, old.join("\n") + "\n").unwrap();
    let scenario = common::root().join("worlds/scenarios/climb_step.toml");
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_chimney")).args(["posture-data", scenario.to_str().unwrap(), "--samples", "4", "--seed", "1", "--jobs", "2", "--out", out.to_str().unwrap()]).output().unwrap();
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let filled = Dataset::read(&out).unwrap();
    let shipped = shipped();
    assert_eq!(filled.samples.len(), 4);
    let family = Family::of(Loaded::load(&scenario).unwrap()).unwrap();
    for (f, s) in filled.samples.iter().zip(&shipped.samples) {
        assert_eq!((&f.theta, &f.strategy, f.objective), (&s.theta, &s.strategy, s.objective), "problem {}: more than its rows changed", f.index);
        let Some(strategy) = &f.strategy else { continue };
        let active = f.active.as_ref().expect("filled in");
        assert_eq!(Some(active), s.active.as_ref(), "problem {}: other rows than the shipped file's", f.index);
        let (problem, settings) = family.problem(&f.theta).unwrap();
        let prog = problem.strategy_model(&settings, strategy).unwrap();
        let lazy = prog.rows.iter().filter(|r| r.lazy).count();
        // The README's counts: 1,536 rows, 1,356 of them lazy (1,068 reachable-box rows,
        // 288 step bounds).
        assert_eq!((prog.rows.len(), lazy, prog.rows.iter().filter(|r| r.lazy && r.name.starts_with("reach")).count()), (1536, 1356, 1068));
        assert!(!active.is_empty() && 5 * active.len() < lazy, "problem {}: {} of {lazy} lazy rows active", f.index, active.len());
        let names: Vec<&str> = active.iter().map(String::as_str).collect();
        let mut solver = StrategySolver::seeded(&problem, &settings, strategy, &names).unwrap();
        let plan = solver.solve(strategy).unwrap().expect("its own strategy is feasible");
        assert_eq!(solver.grown(), 0, "problem {}: its own active rows did not suffice", f.index);
        let optimum = f.objective.unwrap();
        assert!((plan.solution.objective - optimum).abs() <= 1e-6 * optimum.abs().max(1.0), "problem {}: {} against the stored optimum {optimum}", f.index, plan.solution.objective);
        check_constraints(&problem, &settings, &plan);
    }
}

/// A learned plan without the relaxation's bound (`KnnSettings::bound` false): its bound
/// −∞, its gap ∞, not proven, through the constraint check; the same proposals as with
/// the bound but the relaxation's rounding, so never better than the bounded plan
/// (within the interior-point tolerance: the two split their proposals between the
/// solvers differently) and equal to it within it unless the rounding won. Each plan is
/// the same bit for bit when made again (each thread solves a fixed share).
#[test]
fn a_plan_without_the_relaxation_bound_states_no_gap_and_plans_do_not_depend_on_the_threads() {
    let data = shipped();
    let family = Family::of(Loaded::load(common::root().join("worlds/scenarios/climb_step.toml")).unwrap()).unwrap();
    let knn = Knn::new(&data);
    let theta = family.theta(data.header.seed + 7, 1); // a problem the dataset has not seen
    let (problem, settings) = family.problem(&theta).unwrap();
    let knn_plan = |bound: bool| plan(&problem, &settings, &knn, &theta, &KnnSettings { bound, fallback: false, ..KnnSettings::default() }).unwrap();
    let bounded = knn_plan(true);
    let unbounded = knn_plan(false);
    let (b, u) = (&bounded.plan.solution, &unbounded.plan.solution);
    assert!(b.bound.is_finite() && b.bound <= b.objective + 1e-9, "bounded: bound {}", b.bound);
    assert!(u.bound == f64::NEG_INFINITY && u.gap == f64::INFINITY && !u.proven, "unbounded: bound {}, gap {}, proven {}", u.bound, u.gap, u.proven);
    check_constraints(&problem, &settings, &unbounded.plan);
    let tol = 1e-6 * b.objective.abs().max(1.0);
    assert!(u.objective >= b.objective - tol, "without the bound {} below the bounded {}", u.objective, b.objective);
    if u.objective > b.objective + tol {
        assert_eq!(bounded.tried, unbounded.tried + 1, "the bounded plan is better ({} vs {}) but not by the relaxation's rounding", b.objective, u.objective);
    }
    let bits = |p: &planners::strategies::LearnedPlan| p.plan.solution.x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
    for _ in 0..3 {
        assert_eq!(bits(&knn_plan(true)), bits(&bounded), "a bounded plan made again differs");
        assert_eq!(bits(&knn_plan(false)), bits(&unbounded), "an unbounded plan made again differs");
    }
}

/// ReDUCE (section 7.2.2.1), each problem kept out in turn: the forest fitted on the
/// others ranks the clusters for it, and the reduced programs of the two most voted
/// (fewer open region choices than the whole program's binaries) are proven within
/// their clusters, the better kept. Never below the proven
/// optimum, its gap stated against the whole relaxation, every plan through the
/// constraint check, and within 1 % of the optimum on most.
#[test]
fn reduce_plans_problems_kept_out_of_the_dataset_from_their_cluster() {
    let data = shipped();
    let family = Family::of(Loaded::load(common::root().join("worlds/scenarios/climb_step.toml")).unwrap()).unwrap();
    let solved: Vec<_> = data.samples.iter().filter(|s| s.strategy.is_some()).collect();
    let (mut within, mut tried, mut none) = (0, 0, 0);
    for s in solved.iter().take(12) {
        let mut others = data.clone();
        others.samples.retain(|o| o.index != s.index);
        let model = Reduce::fit(&others, &ReduceSettings::default()).unwrap();
        assert!(model.clusters.len() > 1, "{} clusters", model.clusters.len());
        let (problem, settings) = family.problem(&s.theta).unwrap();
        let binaries = problem.program(&settings).unwrap().binaries();
        let c = model.classify(&s.theta).unwrap();
        let open = model.clusters[c].open_choices();
        assert!(open < binaries, "problem {}: cluster {c} leaves {open} choices of {binaries}", s.index);
        tried += 1;
        let t = std::time::Instant::now();
        let learned = match reduce::plan(&problem, &settings, &model, &s.theta, false) {
            Ok(l) => l,
            Err(e) => {
                println!("problem {}: cluster {c}: {e}", s.index);
                none += 1;
                continue;
            }
        };
        let (optimum, got, rel) = judge(&problem, &settings, &learned.plan, s);
        println!("problem {}: optimum {optimum:.6}, ReDUCE {got:.6} (+{:.2} %), cluster {c} of {} ({open} open choices of {binaries}), {} nodes, {:.3} s", s.index, rel * 100.0, model.clusters.len(), learned.plan.solution.nodes, t.elapsed().as_secs_f64());
        if rel <= 0.01 {
            within += 1;
        }
    }
    println!("{within} of {tried} within 1 % of the optimum, {none} without a plan in their cluster");
    // (Measured: 12 of 12 within 1 % from the two clusters most voted for; 11 of 12 from
    // smartcore's forest's one cluster, the miss +61 %, its regions not holding the
    // optimal strategy; every cluster with a plan. Asserted at 9 of 12 and at most 2
    // without.)
    assert!(within * 12 >= tried * 9, "only {within} of {tried} within 1 %");
    assert!(none <= 2, "{none} of {tried} clusters without a plan");
}

/// A climb scenario that names the dataset plans from it (`chimney plan` says so), and a
/// dataset that does not fit is exit 2 naming the file.
#[test]
fn a_scenario_plans_from_its_dataset_and_bad_datasets_are_exit_2() {
    let dir = common::scratch("strategies");
    let data = common::root().join("worlds/strategies/climb_step.jsonl");
    let sc = std::fs::read_to_string(common::root().join("worlds/scenarios/climb_step.toml")).unwrap().replace("world = \"../worlds/", &format!("world = \"{}/worlds/worlds/", common::root().display()));
    let with = |file: &std::path::Path, name: &str| {
        let text = sc.replace("[task.posture]", &format!("[task.posture]\nstrategies = {:?}\nneighbours = 5", file.display().to_string()));
        assert!(text.contains("strategies ="));
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        path
    };
    let chimney = |path: &std::path::Path| std::process::Command::new(env!("CARGO_BIN_EXE_chimney")).arg("plan").arg(path).output().unwrap();
    let out = chimney(&with(&data, "ok.toml"));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{stdout}{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("from learned strategies: ") && stdout.contains("proposals feasible here") && stdout.contains("nearest by the learned metric, θ's weights ["), "{stdout}");
    // A learner without a dataset is exit 2 naming it.
    let alone = dir.join("learner-alone.toml");
    std::fs::write(&alone, sc.replace("[task.posture]", "[task.posture]\nlearner = \"reduce\"")).unwrap();
    let out = chimney(&alone);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("task.posture.learner") && stderr.contains("strategies"), "{stderr}");
    // ReDUCE instead of the nearest strategies; a learner it does not know is exit 2; the
    // nearest without the relaxation's bound say their gap is unknown; a bound that is
    // not true or false, or one for ReDUCE, is exit 2; the nearest by θ's spread alone
    // (not the learned metric) plan; a metric it does not know, or one for ReDUCE, is exit 2.
    let ok = with(&data, "ok.toml");
    let cases = [
        ("reduce", "learner = \"reduce\"", 0, "from learned strategies (ReDUCE)"),
        ("forest", "learner = \"forest\"", 2, "task.posture.learner"),
        ("unbounded", "relaxation_bound = false", 0, "its gap unknown ([task.posture] relaxation_bound = false)"),
        ("bound-one", "relaxation_bound = 1", 2, "task.posture.relaxation_bound"),
        ("reduce-bound", "learner = \"reduce\"\nrelaxation_bound = false", 2, "task.posture.relaxation_bound"),
        ("spread", "metric = \"spread\"", 0, "nearest by θ's spread)"),
        ("metric-bad", "metric = \"cosine\"", 2, "task.posture.metric"),
        ("reduce-metric", "learner = \"reduce\"\nmetric = \"spread\"", 2, "task.posture.metric"),
    ];
    for (name, line, code, what) in cases {
        let path = dir.join(format!("{name}.toml"));
        std::fs::write(&path, std::fs::read_to_string(&ok).unwrap().replace("neighbours = 5", &format!("neighbours = 5\n{line}"))).unwrap();
        let out = chimney(&path);
        let text = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
        assert_eq!(out.status.code(), Some(code), "{name}: {text}");
        assert!(text.contains(what), "{name}: {text}");
        if name == "unbounded" {
            assert!(text.contains("NOT proven: learned"), "{text}");
        }
    }
    let text = std::fs::read_to_string(&data).unwrap();
    let (header, rest) = text.split_once('\n').unwrap();
    let first = rest.lines().next().unwrap();
    let cases = [
        ("other-robot.jsonl", header.replace("\"robot\":\"SiLVIA\"", "\"robot\":\"SCALER\"") + "\n" + rest, "robot `SCALER`"),
        ("other-size.jsonl", header.replace("\"rounds\":6", "\"rounds\":5") + "\n", "rounds"),
        ("empty.jsonl", String::new(), "empty"),
        ("only-header.jsonl", header.to_string() + "\n", "no solved problem"),
        ("nan.jsonl", format!("{header}\n{}\n", first.replacen("\"theta\":[", "\"theta\":[NaN,", 1)), ":2:"),
        ("huge.jsonl", format!("{header}\n{}\n", first.replacen("\"theta\":[", "\"theta\":[1e999,", 1)), ":2:"),
        ("active-not-names.jsonl", format!("{header}\n{}\n", first.replacen("\"active\":[", "\"active\":[7,", 1)), ":2:"),
    ];
    for (name, body, what) in cases {
        let file = dir.join(name);
        std::fs::write(&file, body).unwrap();
        let out = chimney(&with(&file, &format!("{name}.toml")));
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{name}: {stderr}");
        assert!(stderr.contains("task.posture.strategies") && stderr.contains(name) && stderr.contains(what), "{name}: {stderr}");
    }
}
