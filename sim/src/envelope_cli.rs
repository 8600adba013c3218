//! `chimney envelope-data` and `chimney envelope-fit` (section 5.2.2's Algorithms 1 and 2,
//! the genetic algorithm, Table 5.2's validation): bad input is exit 2 naming the file
//! and field.

use crate::envelope_data::{counts, family_of, generate, header};
use crate::Loaded;
use planners::coupled::learning::cluster::{self, ClusterSettings};
use planners::coupled::learning::family::{Family, FamilySettings};
use planners::coupled::learning::ga::{self, GaSettings};
use planners::coupled::learning::validate::{validate, Validation};
use planners::coupled::learning::Dataset;
use planners::coupled::{Envelope, LimbEnvelope};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

fn bad(message: impl std::fmt::Display) -> ExitCode {
    eprintln!("error: {message}");
    ExitCode::from(2)
}

fn jobs_or_cores(jobs: Option<usize>) -> usize {
    jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
}

/// `chimney envelope-data`.
#[allow(clippy::too_many_arguments)]
pub fn data(scenario: &Path, samples: usize, seed: u64, down: Option<usize>, cells: usize, settings: FamilySettings, jobs: Option<usize>, out: &Path) -> ExitCode {
    if samples == 0 {
        return bad("--samples: must be at least 1");
    }
    if jobs == Some(0) {
        return bad("--jobs: must be at least 1");
    }
    if let Err(m) = settings.check() {
        return bad(format!("--{}", m.replacen('_', "-", 1)));
    }
    let base = match Loaded::load(scenario) {
        Ok(l) => l,
        Err(e) => return bad(e),
    };
    let family = match family_of(&base, down, cells, settings) {
        Ok((f, _)) => f,
        Err(e) => return bad(e),
    };
    let jobs = jobs_or_cores(jobs);
    let h = header(&family, &base, seed);
    let down = h.down;
    println!(
        "chimney envelope-data: {} ({}), {samples} problems of {down} of {:?} feet down, tilts up to {}°, offsets up to {} m, μ in {:?}, grid of {cells} cells an axis, seed {seed}, {jobs} jobs -> {}",
        base.scenario.name,
        scenario.display(),
        h.legs,
        h.family.tilt_max,
        h.family.offset,
        h.family.mu,
        out.display()
    );
    match generate(&family, &h, samples, jobs, out, true) {
        Ok(d) => {
            let [f, i, u] = counts(&d);
            println!("{} problems: {f} feasible, {i} infeasible, {u} undecided (no grid solution or proof within the node limit, or none projecting) -> {}", d.samples.len(), out.display());
            ExitCode::SUCCESS
        }
        Err(e) => bad(e),
    }
}

/// The files of `chimney envelope-fit`.
pub struct FitFiles {
    pub train: PathBuf,
    /// A multi-mode envelope to validate beside the fits (`chimney envelope-modes`).
    pub modes: Option<PathBuf>,
    pub validate: Option<PathBuf>,
    pub out: Option<PathBuf>,
    pub ga_out: Option<PathBuf>,
    pub json: Option<PathBuf>,
}

/// One method's row of the validation table, for `--json`.
#[derive(serde::Serialize)]
struct Row {
    method: String,
    #[serde(flatten)]
    validation: Validation,
    limbs: Vec<LimbEnvelope>,
}

/// The family `data` is of, from `base`: the header's feet down, cells and ranges.
fn family_for(base: &Loaded, data: &Dataset) -> Result<(Family, Vec<LimbEnvelope>), String> {
    let (family, heuristic) = family_of(base, Some(data.header.down), data.header.cells, data.header.family.clone()).map_err(|e| e.to_string())?;
    let legs: Vec<String> = family.base.limbs.iter().map(|l| l.leg.clone()).collect();
    data.check_fits(&base.robot.name, &legs).map_err(|e| e.to_string())?;
    if data.header.scenario != base.scenario.name {
        return Err(format!("{}:1: scenario: data of `{}`, not of `{}`", data.path.display(), data.header.scenario, base.scenario.name));
    }
    Ok((family, heuristic))
}

/// `chimney envelope-fit`.
pub fn fit(scenario: &Path, files: &FitFiles, p_th: f64, generations: Option<usize>, jobs: Option<usize>) -> ExitCode {
    if !(0.0..1.0).contains(&p_th) {
        return bad(format!("--p-th: {p_th}, a probability in [0, 1)"));
    }
    if jobs == Some(0) || generations == Some(0) {
        return bad("--jobs and --generations: at least 1");
    }
    let jobs = jobs_or_cores(jobs);
    let base = match Loaded::load(scenario) {
        Ok(l) => l,
        Err(e) => return bad(e),
    };
    let train = match Dataset::read(&files.train) {
        Ok(d) => d,
        Err(e) => return bad(e),
    };
    let (family, heuristic) = match family_for(&base, &train) {
        Ok(f) => f,
        Err(e) => return bad(e),
    };
    let held = match &files.validate {
        Some(p) => match Dataset::read(p) {
            Ok(d) if (&d.header.legs, d.header.down, d.header.cells, &d.header.family, &d.header.robot) == (&train.header.legs, train.header.down, train.header.cells, &train.header.family, &train.header.robot) => d,
            Ok(d) => return bad(format!("{}:1: not of the training data's family ({:?} vs {:?})", p.display(), d.header, train.header)),
            Err(e) => return bad(e),
        },
        None => train.clone(),
    };
    let [f, i, u] = counts(&train);
    println!("training data {}: {f} feasible, {i} infeasible, {u} undecided", files.train.display());
    let mut methods: Vec<(String, Vec<LimbEnvelope>)> = Vec::new();
    match cluster::fit(&train, &ClusterSettings { p_th, ..ClusterSettings::default() }) {
        Ok(env) => methods.push(("cluster".into(), env)),
        Err(e) => return bad(format!("{}: {e}", files.train.display())),
    }
    if let Some(generations) = generations {
        let t = std::time::Instant::now();
        match ga::search(&family, &train, &GaSettings { generations, ..GaSettings::default() }, jobs) {
            Ok(r) => {
                println!("genetic algorithm: {generations} generations in {:.1} s; best a = {:.2}, b = {:.2} on its last draw; mean fitness by generation {:?}", t.elapsed().as_secs_f64(), r.a, r.b, r.history.iter().map(|h| (h.0 * 1e3).round() / 1e3).collect::<Vec<_>>());
                methods.push(("GA".into(), r.envelope));
            }
            Err(e) => return bad(e),
        }
    }
    methods.push(("heuristic".into(), heuristic));
    // A multi-mode envelope's boxes for this family's legs, each mode's.
    let mut multi: Option<(String, Vec<Vec<LimbEnvelope>>)> = None;
    if let Some(path) = &files.modes {
        let env = match crate::tasks::climb::coupled::read_envelope(path) {
            Ok(e) => e,
            Err(e) => return bad(format!("--modes: {e}")),
        };
        let legs: Vec<String> = family.base.limbs.iter().map(|l| l.leg.clone()).collect();
        if env.modes.is_empty() || env.robot != base.robot.name {
            return bad(format!("--modes: {}: not a multi-mode envelope of {} ([[modes]])", path.display(), base.robot.name));
        }
        let mut boxes = Vec::new();
        for m in &env.modes {
            match legs.iter().map(|leg| m.limbs.iter().find(|l| &l.leg == leg).cloned().ok_or_else(|| format!("--modes: {}: modes.{}.limbs: no box for leg `{leg}`", path.display(), m.name))).collect::<Result<Vec<_>, _>>() {
                Ok(b) => boxes.push(b),
                Err(e) => return bad(e),
            }
        }
        multi = Some((format!("{} modes", env.modes.len()), boxes));
    }
    let [f, i, _] = counts(&held);
    println!("validation on {} ({f} feasible, {i} infeasible{}):", held.path.display(), if files.validate.is_none() { "; the training data itself: give --validate for held-back data" } else { "" });
    println!("{}", Validation::HEADER);
    let mut rows = Vec::new();
    for (name, env) in &methods {
        match validate(&family, &held, env, jobs) {
            Ok(v) => {
                println!("{}", v.row(name));
                rows.push(Row { method: name.clone(), validation: v, limbs: env.clone() });
            }
            Err(e) => return bad(e),
        }
    }
    if let Some((name, boxes)) = &multi {
        let refs: Vec<&[LimbEnvelope]> = boxes.iter().map(|b| b.as_slice()).collect();
        match planners::coupled::learning::validate::validate_modes(&family, &held, &refs, jobs) {
            Ok(v) => {
                println!("{}", v.row(name));
                rows.push(Row { method: name.clone(), validation: v, limbs: boxes.concat() });
            }
            Err(e) => return bad(e),
        }
    }
    let about = |method: &str| format!("{}, learned by the {method} from {} ({} problems)", base.scenario.name, files.train.display(), train.samples.len());
    for (path, name, source) in [(&files.out, "cluster", "clustering approach (Algorithm 2)"), (&files.ga_out, "GA", "genetic algorithm")] {
        let (Some(path), Some((_, env))) = (path, methods.iter().find(|m| m.0 == name)) else { continue };
        let file = Envelope { robot: base.robot.name.clone(), source: format!("{source}, {}", files.train.display()), modes: Vec::new(), limbs: env.clone() };
        if let Err(e) = crate::tasks::climb::coupled::write_envelope(path, &file, &about(source)) {
            return bad(e);
        }
        println!("{name} envelope written to {}", path.display());
    }
    if files.ga_out.is_some() && generations.is_none() {
        return bad("--ga-out: give --ga to run the genetic algorithm");
    }
    if let Some(path) = &files.json {
        if let Err(e) = std::fs::write(path, serde_json::to_string_pretty(&rows).expect("serializable")) {
            return bad(format!("{}: {e}", path.display()));
        }
    }
    ExitCode::SUCCESS
}

/// `chimney envelope-modes`.
pub fn modes(train: &[PathBuf], clusters: usize, p_th: f64, out: &Path) -> ExitCode {
    if !(0.0..1.0).contains(&p_th) {
        return bad(format!("--p-th: {p_th}, a probability in [0, 1)"));
    }
    if clusters < 2 {
        return bad(format!("--clusters: {clusters}; a multi-mode envelope has at least 2 (one: chimney envelope-fit)"));
    }
    let mut sets = Vec::new();
    for path in train {
        match Dataset::read(path) {
            Ok(d) => sets.push(d),
            Err(e) => return bad(e),
        }
    }
    let data = match Dataset::combined(&sets) {
        Ok(d) => d,
        Err(e) => return bad(e),
    };
    for d in &sets {
        let [f, i, u] = counts(d);
        println!("training data {} ({}): {f} feasible, {i} infeasible, {u} undecided", d.path.display(), d.header.scenario);
    }
    let modes = match planners::coupled::learning::mixture::fit_modes(&data, clusters, &ClusterSettings { p_th, ..ClusterSettings::default() }) {
        Ok(m) => m,
        Err(e) => return bad(format!("{}: {e}", train.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(" + "))),
    };
    // Which mode holds each file's problems: the clusters against the kinds of terrain.
    let inside = |m: &planners::coupled::EnvelopeMode, s: &planners::coupled::learning::Sample| {
        s.down.iter().zip(&s.points).all(|(&l, p)| {
            let e = &m.limbs[l];
            (0..3).all(|k| p[k] >= e.position[0][k] && p[k] <= e.position[1][k] && p[k + 3] >= e.force[0][k] && p[k + 3] <= e.force[1][k])
        })
    };
    for d in &sets {
        let feasible: Vec<_> = d.samples.iter().filter(|s| s.label == planners::coupled::learning::Label::Feasible && !s.points.is_empty()).collect();
        let infeasible: Vec<_> = d.samples.iter().filter(|s| s.label == planners::coupled::learning::Label::Infeasible && !s.points.is_empty()).collect();
        let shares: Vec<String> = modes
            .iter()
            .map(|m| format!("{}: {} of {} feasible, {} of {} infeasible", m.name, feasible.iter().filter(|s| inside(m, s)).count(), feasible.len(), infeasible.iter().filter(|s| inside(m, s)).count(), infeasible.len()))
            .collect();
        println!("  {} in the modes' boxes: {}", d.path.display(), shares.join("; "));
    }
    let names: Vec<String> = train.iter().map(|p| p.display().to_string()).collect();
    let source = format!("Gaussian mixture of {clusters} and Algorithm 2 per cluster, {}", names.join(" + "));
    let file = Envelope { robot: data.header.robot.clone(), source: source.clone(), limbs: Vec::new(), modes };
    let about = format!("{} modes ({}), learned by the {source} ({} problems)", clusters, file.modes.iter().map(|m| m.name.as_str()).collect::<Vec<_>>().join(", "), data.samples.len());
    if let Err(e) = crate::tasks::climb::coupled::write_envelope(out, &file, &about) {
        return bad(e);
    }
    println!("envelope of {} modes written to {}", file.modes.len(), out.display());
    ExitCode::SUCCESS
}
