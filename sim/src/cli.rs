//! The `chimney` command line.

use crate::run::RunOptions;
use crate::{Loaded, RunResult, Setup, SimError};
use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

/// The scenario `chimney` runs when given no arguments.
pub const DEFAULT_SCENARIO: &str = "worlds/scenarios/brace.toml";

#[derive(Parser, Debug)]
#[command(
    name = "chimney",
    version,
    about = "Simulation-first physics testbed for multi-limbed climbing robots",
    long_about = "Simulation-first physics testbed for multi-limbed climbing robots.\n\n\
        With no arguments, runs the default scenario (worlds/scenarios/brace.toml: SiLVIA braced \
        between parallel walls).\n\n\
        Exit codes: 0 the scenario's success criteria held, 1 they did not, 2 bad input."
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Run every point of a parameter sweep (plan-only or simulated), in parallel,
    /// resumable (finished points are skipped), shardable (--shard or the Slurm /
    /// Kubernetes index in the environment); writes JSON lines, CSV and a map.
    Batch {
        /// Sweep file (TOML): base scenario, mode, parameters (see worlds/sweeps/).
        sweep: PathBuf,
        /// Worker threads (default: all cores).
        #[arg(long, value_name = "N")]
        jobs: Option<usize>,
        /// Run only shard K of N (0-based), e.g. 2/8; also read from SLURM_ARRAY_TASK_ID +
        /// SLURM_ARRAY_TASK_COUNT or JOB_COMPLETION_INDEX + CHIMNEY_SHARDS.
        #[arg(long, value_name = "K/N")]
        shard: Option<String>,
        /// Output folder (default: out/<sweep name>).
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
        /// Stop after this many new points (resume later by running the same command).
        #[arg(long, value_name = "M")]
        max_points: Option<usize>,
        /// Also log the feasible-region map to Rerun: a file (`map.rrd`), `spawn` (start
        /// the viewer) or `connect[=URL]`; each point's result is its label. Needs the
        /// `rerun` feature.
        #[arg(long, value_name = "SINK")]
        rerun: Option<String>,
    },
    /// Merge result files (or folders of them, e.g. the shards') into one results.jsonl,
    /// results.csv and map.png.
    Merge {
        /// Result files (.jsonl) or folders holding them.
        inputs: Vec<PathBuf>,
        /// Output folder.
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
    },
    /// Draw the feasible-region map of a results file as a PNG (x: α, y: μ).
    Plot {
        /// results.jsonl of a sweep.
        results: PathBuf,
        /// PNG to write (default: map.png beside the results).
        #[arg(long, value_name = "FILE")]
        out: Option<PathBuf>,
        /// A simulate-mode results file of the same sweep: also draw where plan and
        /// simulation agree (agreement.png).
        #[arg(long, value_name = "SIM_RESULTS")]
        agreement: Option<PathBuf>,
    },
    /// Plan a climbing scenario without simulating it: the posture plan (mixed-integer,
    /// section 5.1.3) with its optimality gap, nodes and time, and the force plan of
    /// every critical instant (section 5.1.4), or the coupled planner's P1 → P2 (section
    /// 5.2, `[task.coupled]`). Optionally export the posture program (and the coupled
    /// planner's P1) as MPS for any MIP solver.
    Plan {
        /// Scenario file with `[task] kind = "climb"`.
        scenario: PathBuf,
        /// Write the posture program in MPS (QUADOBJ, QCMATRIX for the workspace balls).
        #[arg(long, value_name = "FILE")]
        mps: Option<PathBuf>,
        /// Write the plan (rounds, footholds, regions, solver statistics) as JSON.
        #[arg(long, value_name = "FILE")]
        json: Option<PathBuf>,
        /// Write the coupled planner's McCormick boxes ([task.coupled]: the heuristic ones
        /// unless the scenario names an envelope file) as an envelope file (TOML), a
        /// starting point to tighten and name in `[task.coupled] envelope`.
        #[arg(long, value_name = "FILE")]
        envelope: Option<PathBuf>,
    },
    /// Write the synthetic spine-gripper shear dataset (section 3.4: the dissertation
    /// gives no data): samples of a documented ground truth plus noise, from a seed,
    /// labelled synthetic in its header (planners::grasp::synthetic). Then fits the
    /// gripper's Gaussian process to it and prints the hyperparameters and how far its
    /// mean is from the truth at fresh states.
    GraspData {
        /// Samples to draw.
        #[arg(long, value_name = "N", default_value_t = 200)]
        samples: usize,
        /// The generator's seed.
        #[arg(long, value_name = "S", default_value_t = 1)]
        seed: u64,
        /// The CSV to write.
        #[arg(long, value_name = "FILE", default_value = "robots/scaler/grasp_shear.csv")]
        out: PathBuf,
    },
    /// Solve posture problems for learned integer strategies (chapter 7): the climb
    /// scenario's terrain and goal varied at random (its steps' height, size and depth,
    /// its obstacles' place, the climb's height), each problem proven optimal by the
    /// branch-and-bound, its parameters, region strategy and active rows (the reachable
    /// boxes and step bounds its plan meets, which seed the solvers of problems near it)
    /// a line of a JSON-lines dataset. Parallel, with progress; run again, it resumes a
    /// dataset it finds at --out (and fills in the active rows of one written before they
    /// were kept). `cargo bench -p sim --bench strategies` measures what the strategies
    /// buy.
    PostureData {
        /// A climb scenario (TOML).
        scenario: PathBuf,
        /// Problems to solve.
        #[arg(long, value_name = "N", default_value_t = 200)]
        samples: usize,
        /// The sampler's seed.
        #[arg(long, value_name = "S", default_value_t = 1)]
        seed: u64,
        /// Worker threads (default: every core).
        #[arg(long, value_name = "N")]
        jobs: Option<usize>,
        /// The dataset to write (or complete).
        #[arg(long, value_name = "FILE")]
        out: PathBuf,
    },
    /// Envelope learning's data (Algorithm 1, section 5.2.2): single-posture problems about
    /// the climb scenario's start stance, each foot down on a terrain of its own (its
    /// plane tilted up to --tilt-max from the start's, moved up to --offset along its
    /// normal, μ drawn from --mu; which feet are down drawn too), each decided by the
    /// accurate formulation (McCormick envelopes on a grid of --cells cells an arm axis,
    /// refined while its solution does not project onto P). A feasible problem's (p, f)
    /// joins the feasible set; an infeasible one's, with the moments dropped, the
    /// infeasible set. JSON lines; parallel, with progress; run again, it resumes a dataset
    /// it finds at --out. `chimney envelope-fit` fits envelopes to it.
    EnvelopeData {
        /// A climb scenario (TOML); its `[task.coupled]` settings are the statics'.
        scenario: PathBuf,
        /// Problems to solve.
        #[arg(long, value_name = "N", default_value_t = 400)]
        samples: usize,
        /// The sampler's seed.
        #[arg(long, value_name = "S", default_value_t = 1)]
        seed: u64,
        /// Feet down in each problem (default: every contact but one, as each of the
        /// coupled planner's instants lifts one).
        #[arg(long, value_name = "N")]
        down: Option<usize>,
        /// Cells an arm axis of the accurate formulation's first grid.
        #[arg(long, value_name = "N", default_value_t = 2)]
        cells: usize,
        /// Largest tilt of a foot's terrain from its start normal, degrees.
        #[arg(long, value_name = "DEG", default_value_t = 30.0)]
        tilt_max: f64,
        /// Largest move of a foot's terrain along its normal, m.
        #[arg(long, value_name = "M", default_value_t = 0.02)]
        offset: f64,
        /// μ's range.
        #[arg(long, value_name = "LO,HI", value_delimiter = ',', default_value = "0.1,1.2")]
        mu: Vec<f64>,
        /// Worker threads (default: every core).
        #[arg(long, value_name = "N")]
        jobs: Option<usize>,
        /// The dataset to write (or complete).
        #[arg(long, value_name = "FILE")]
        out: PathBuf,
    },
    /// Fit the coupled planner's envelope to envelope data (section 5.2.2): Algorithm 2
    /// (the clustering approach), and with --ga the evolutionary one too; then validate
    /// each, and the heuristic envelope, on held-back data as Table 5.2 does (P1 correct
    /// feasible and infeasible, P1 → P2 correct feasible by the convex and the "NLP"
    /// projection). Writes the envelopes as files a scenario names in
    /// `[task.coupled] envelope`.
    EnvelopeFit {
        /// The climb scenario the data is of.
        scenario: PathBuf,
        /// The training data (`chimney envelope-data`).
        #[arg(long, value_name = "FILE")]
        train: PathBuf,
        /// Held-back data to validate on, of the same family (default: the training data,
        /// said in the table).
        #[arg(long, value_name = "FILE")]
        validate: Option<PathBuf>,
        /// Algorithm 2's threshold probability p_th.
        #[arg(long, value_name = "P", default_value_t = 0.01)]
        p_th: f64,
        /// Also run the genetic algorithm.
        #[arg(long)]
        ga: bool,
        /// The genetic algorithm's generations.
        #[arg(long, value_name = "N", default_value_t = 12)]
        generations: usize,
        /// Write the clustering approach's envelope here (TOML).
        #[arg(long, value_name = "FILE")]
        out: Option<PathBuf>,
        /// Write the genetic algorithm's envelope here (TOML).
        #[arg(long, value_name = "FILE")]
        ga_out: Option<PathBuf>,
        /// Write the validation table here (JSON).
        #[arg(long, value_name = "FILE")]
        json: Option<PathBuf>,
        /// Also validate this multi-mode envelope (`chimney envelope-modes`): P1 feasible
        /// when it is in some mode's boxes.
        #[arg(long, value_name = "FILE")]
        modes: Option<PathBuf>,
        /// Worker threads (default: every core).
        #[arg(long, value_name = "N")]
        jobs: Option<usize>,
    },
    /// Fit a multi-mode envelope (section 5.2.4.3) to envelope data of several kinds of
    /// terrain (e.g. a ground stance's and a wall stance's `chimney envelope-data`): a
    /// Gaussian mixture of --clusters components splits the feasible problems, and each
    /// cluster's boxes are fit by Algorithm 2 against every infeasible problem. Each mode
    /// is named by its problems' terrains (`ground`, `wall`). Writes a file with
    /// `[[modes]]` a scenario names in `[task.coupled] envelope`: P1 then puts each posture
    /// (or each limb at each posture: `[task.coupled] mode_binary = "limb"`) in one mode,
    /// a binary a mode, and reports which it chose.
    EnvelopeModes {
        /// The training data, one file a kind of terrain (the same robot, legs and feet down).
        #[arg(long = "train", value_name = "FILE", required = true)]
        train: Vec<PathBuf>,
        /// Clusters (modes), at least 2.
        #[arg(long, value_name = "N", default_value_t = 2)]
        clusters: usize,
        /// Algorithm 2's threshold probability p_th.
        #[arg(long, value_name = "P", default_value_t = 0.01)]
        p_th: f64,
        /// Write the envelope here (TOML).
        #[arg(long, value_name = "FILE")]
        out: PathBuf,
    },
    /// Describe a robot as chimney reads it (its URDF and robot.toml): mass, legs and
    /// their joints, actuators, limits and feet, where each foot is at rest, any inertia
    /// repaired, and whether the simulator can build it; exit 2 naming the file and
    /// field if it does not load or cannot be simulated.
    Robot {
        /// A robot.toml, or the name of a robot shipped in robots/ (e.g. `silvia`).
        robot: String,
    },
    /// Drive a robot's servos with the scenario's controller (stance or climb, with its
    /// plans), alone, over serial ports: the robot's (U2D2 or any USB-RS485 adapter) or
    /// those `chimney run --dxl-pty --free` prints. Checks every servo first (model,
    /// operating mode, limits) and writes nothing if one does not match. Exit codes: 0
    /// done, 1 a port was lost mid-run, 2 bad input (a port, a servo, a flag).
    Control {
        /// Scenario file (TOML), as for `chimney run`.
        scenario: PathBuf,
        /// A bus of the robot and its port, NAME=PATH, once per [[buses]] of robot.toml.
        #[arg(long = "bus", value_name = "NAME=PATH")]
        buses: Vec<String>,
        /// The IMU's port (WitMotion WT901 format); a climb needs it.
        #[arg(long, value_name = "PATH")]
        imu: Option<String>,
        /// Only check the servos and print the report; write nothing.
        #[arg(long)]
        check: bool,
        /// Seconds to drive (default: until the task is done, else the scenario's duration).
        #[arg(long, value_name = "S", allow_negative_numbers = true)]
        duration: Option<f64>,
        /// When a port is lost: leave the servos holding (`hold`) or switch the torque off
        /// on the buses still reachable (`torque-off`).
        #[arg(long, value_enum, default_value = "hold")]
        on_loss: crate::control::OnLoss,
    },
    /// Run a scenario headless and print a summary.
    Run {
        /// Scenario file (TOML): robot, world, stance, task, duration, success criteria.
        scenario: PathBuf,
        /// Simulated time to run, s (default: the scenario's duration).
        #[arg(long, value_name = "S", allow_negative_numbers = true)]
        duration: Option<f64>,
        /// Write the full result (metrics, per-foot and per-joint data, trace) as JSON.
        /// It is deterministic: the same scenario and seed give the same bytes.
        #[arg(long, value_name = "FILE")]
        json: Option<PathBuf>,
        /// Write the wall-clock figures (planning, simulation, solver times), which the
        /// result leaves out, as JSON.
        #[arg(long, value_name = "FILE")]
        timings: Option<PathBuf>,
        /// Trace sample rate in the JSON, Hz of simulated time (0: no trace).
        #[arg(long, value_name = "HZ", default_value_t = 50.0, allow_negative_numbers = true)]
        trace_rate: f64,
        /// Expose each Dynamixel bus on a pseudo-terminal (paths printed) for the ROBOTIS
        /// SDK or your robot code; the scenario's controller is off and the body is held
        /// on a stand. Runs in real time unless --realtime-factor says otherwise.
        #[arg(long)]
        dxl_pty: bool,
        /// With --dxl-pty: the robot is not held; it is driven by a controller in another
        /// process (`chimney control`). The IMU gets a port too (WitMotion WT901 format),
        /// the run starts at the controller's first write, and the task is judged as
        /// in-process.
        #[arg(long, requires = "dxl_pty")]
        free: bool,
        /// Pace the run: simulated seconds per wall-clock second (1 = real time).
        #[arg(long, value_name = "X", allow_negative_numbers = true)]
        realtime_factor: Option<f64>,
        /// Stream the run to Rerun: a file (`out.rrd`), `spawn` (starts the viewer, from
        /// `pip install rerun-sdk==0.36.3`) or `connect[=URL]` (a running viewer).
        /// Needs a build with `--features rerun`.
        #[arg(long, value_name = "SINK")]
        rerun: Option<String>,
        /// Rerun logging rate, Hz of simulated time.
        #[arg(long, value_name = "HZ", default_value_t = 60.0, allow_negative_numbers = true)]
        rerun_rate: f64,
    },
}

/// Runs the CLI; returns the process exit code.
pub fn main() -> ExitCode {
    // A reader that stops early (`chimney plan … | head`) ends the process as it ends any
    // Unix tool, by SIGPIPE, instead of `println!` panicking on the broken pipe.
    #[cfg(unix)]
    // SAFETY: restoring a signal's default disposition before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    let (scenario, duration, json, timings, trace_rate, dxl_pty, free, realtime_factor, rerun, rerun_rate) = match cli.command {
        Some(Command::Run { scenario, duration, json, timings, trace_rate, dxl_pty, free, realtime_factor, rerun, rerun_rate }) => {
            (scenario, duration, json, timings, trace_rate, dxl_pty, free, realtime_factor, rerun, rerun_rate)
        }
        None => (default_scenario(), None, None, None, 50.0, false, false, None, None, 60.0),
        Some(Command::Control { scenario, buses, imu, check, duration, on_loss }) => return control(&scenario, buses, imu, check, duration, on_loss),
        Some(Command::Batch { sweep, jobs, shard, out, max_points, rerun }) => return batch(&sweep, jobs, shard, out, max_points, rerun.as_deref()),
        Some(Command::Merge { inputs, out }) => return merge(&inputs, &out),
        Some(Command::Plot { results, out, agreement }) => return plot(&results, out, agreement),
        Some(Command::Robot { robot }) => {
            let found = robots::find_robot(&robot, std::path::Path::new("."));
            return match found.and_then(robots::RobotModel::load) {
                Ok(r) => {
                    print!("{}", r.summary());
                    match crate::loaded::simulable(&r) {
                        Ok(()) if r.joints.iter().any(|j| j.model_number.is_none()) => {
                            println!("simulator: can build it, its servos on the emulated buses; its actuators given by a law each behind a law bridge (model number {}, position mode)", dynamixel::table::LAW_BRIDGE_MODEL_NUMBER);
                            ExitCode::SUCCESS
                        }
                        Ok(()) => {
                            println!("simulator: can build it, its servos on the emulated buses");
                            ExitCode::SUCCESS
                        }
                        Err(e) => {
                            eprintln!("error: the simulator cannot build it: {e}");
                            ExitCode::from(2)
                        }
                    }
                }
                Err(e) => {
                    eprintln!("error: {e}");
                    ExitCode::from(2)
                }
            };
        }
        Some(Command::GraspData { samples, seed, out }) => return grasp_data(samples, seed, &out),
        Some(Command::PostureData { scenario, samples, seed, jobs, out }) => return posture_data(&scenario, samples, seed, jobs, &out),
        Some(Command::EnvelopeData { scenario, samples, seed, down, cells, tilt_max, offset, mu, jobs, out }) => {
            let family = planners::coupled::learning::family::FamilySettings { tilt_max, offset, mu: [mu.first().copied().unwrap_or(f64::NAN), mu.get(1).copied().unwrap_or(f64::NAN)] };
            if mu.len() != 2 {
                eprintln!("error: --mu: two values LO,HI, got {mu:?}");
                return ExitCode::from(2);
            }
            return crate::envelope_cli::data(&scenario, samples, seed, down, cells, family, jobs, &out);
        }
        Some(Command::EnvelopeFit { scenario, train, validate, p_th, ga, generations, out, ga_out, json, modes, jobs }) => {
            let files = crate::envelope_cli::FitFiles { train, modes, validate, out, ga_out, json };
            return crate::envelope_cli::fit(&scenario, &files, p_th, ga.then_some(generations), jobs);
        }
        Some(Command::EnvelopeModes { train, clusters, p_th, out }) => return crate::envelope_cli::modes(&train, clusters, p_th, &out),
        Some(Command::Plan { scenario, mps, json, envelope }) => {
            return match plan(&scenario, mps.as_deref(), json.as_deref(), envelope.as_deref()) {
                Ok(()) => ExitCode::SUCCESS,
                Err(e) => failed(&e),
            }
        }
    };
    if !(rerun_rate > 0.0 && rerun_rate.is_finite()) {
        eprintln!("error: --rerun-rate: must be a positive number of Hz, got {rerun_rate}");
        return ExitCode::from(2);
    }
    if let Some(x) = realtime_factor {
        if !(x > 0.0 && x.is_finite()) {
            eprintln!("error: --realtime-factor: must be a positive number, got {x}");
            return ExitCode::from(2);
        }
    }
    if let Some(d) = duration {
        if !(d > 0.0 && d.is_finite()) {
            eprintln!("error: --duration: must be a positive number of seconds, got {d}");
            return ExitCode::from(2);
        }
    }
    if !(trace_rate >= 0.0 && trace_rate.is_finite()) {
        eprintln!("error: --trace-rate: must be >= 0 Hz, got {trace_rate}");
        return ExitCode::from(2);
    }
    let extra = Extra { dxl_pty, free, realtime_factor, rerun: rerun.map(|s| (s, rerun_rate)), timings };
    match run(&scenario, duration, json.as_deref(), trace_rate, extra) {
        Ok(result) => ExitCode::from(if result.outcome.success { 0 } else { 1 }),
        Err(e) => failed(&e),
    }
}

/// The exit of a run or plan that could not start: 1 when no plan of the scenario
/// exists (a physical verdict, named), 2 on bad input.
fn failed(e: &anyhow::Error) -> ExitCode {
    match e.downcast_ref::<SimError>() {
        Some(SimError::Infeasible { path, reason, message }) => {
            println!("FAILURE: {reason}: {message} ({})", path.display());
            ExitCode::from(1)
        }
        _ => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}

/// The default scenario, found from the working directory or from the source tree.
fn default_scenario() -> PathBuf {
    let here = PathBuf::from(DEFAULT_SCENARIO);
    if here.is_file() {
        return here;
    }
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..").join(DEFAULT_SCENARIO)
}

/// Options of `chimney run` beyond the basic ones.
struct Extra {
    dxl_pty: bool,
    free: bool,
    realtime_factor: Option<f64>,
    rerun: Option<(String, f64)>,
    timings: Option<PathBuf>,
}

fn run(scenario: &std::path::Path, duration: Option<f64>, json: Option<&std::path::Path>, trace_rate: f64, extra: Extra) -> anyhow::Result<RunResult> {
    use anyhow::Context;
    let loaded = Loaded::load(scenario)?;
    let sc = &loaded.scenario;
    let carrying = sc.payload.as_ref().map_or(String::new(), |p| format!(" carrying {} kg", p.mass));
    println!("chimney: {} ({}), robot {}{carrying}, world {}", sc.name, scenario.display(), loaded.robot.name, sc.world_path().display());
    for r in &loaded.robot.repaired_inertias {
        eprintln!("warning: {}: {r}", loaded.robot.urdf_path.display());
    }
    let options = RunOptions { duration, trace_rate, progress: !extra.dxl_pty, dxl_pty: extra.dxl_pty, free: extra.free, realtime_factor: extra.realtime_factor, rerun: extra.rerun, ..Default::default() };
    let started = std::time::Instant::now();
    let setup = Setup::plan(loaded)?;
    let planned = started.elapsed().as_secs_f64();
    let result = crate::run::run(&setup, &options)?;
    let wall = started.elapsed().as_secs_f64();
    print_summary(&result, wall);
    if let Some(path) = &extra.timings {
        let c = result.climb.as_ref();
        let t = serde_json::json!({
            "wall_time": wall,
            "plan_time": planned,
            "run_time": wall - planned,
            "real_time_factor": result.sim_time / (wall - planned).max(1e-9),
            "stance_force_plan_time": result.force_plan.as_ref().map(|p| p.solve_time),
            "posture_plan_time": c.map(|c| c.posture_solution.time),
            "force_plans_time": c.map(|c| c.force_plan_time),
        });
        std::fs::write(path, serde_json::to_string_pretty(&t)?).with_context(|| format!("{}: cannot write the timings", path.display()))?;
    }
    if let Some(path) = json {
        let text = serde_json::to_string_pretty(&result).context("serialising the result")?;
        std::fs::write(path, text).with_context(|| format!("{}: cannot write the JSON result", path.display()))?;
        println!("result written to {}", path.display());
    }
    Ok(result)
}

fn plan(scenario: &std::path::Path, mps: Option<&std::path::Path>, json: Option<&std::path::Path>, envelope: Option<&std::path::Path>) -> anyhow::Result<()> {
    use anyhow::Context;
    let setup = Loaded::load(scenario)?;
    let worlds::Task::Climb(task) = &setup.scenario.task else {
        anyhow::bail!("{}: task: `chimney plan` plans climbs; this scenario's task is {:?}", scenario.display(), setup.scenario.task);
    };
    let grippers = crate::grasp::fit_grippers(&setup.robot, &setup.world)?;
    let stance = crate::stance::plan_stance(&setup.robot, &setup.world, &setup.scenario, &grippers)?;
    if mps.is_some() || envelope.is_some() {
        // A climb after a transition starts from the transition's goal.
        let goal = match &task.transition {
            Some(t) => Some(crate::tasks::climb::transition::transition_problem(&setup.robot, &setup.world, &setup.scenario, t, &stance)?.2),
            None => None,
        };
        let (problem, settings, _, order) = crate::tasks::climb::posture_problem(&setup.robot, &setup.world, &setup.scenario, task, goal.as_ref().unwrap_or(&stance), &grippers)?;
        if let Some(path) = mps {
            let program = problem.program(&settings).map_err(|e| anyhow::anyhow!("{}: task: {e}", scenario.display()))?;
            std::fs::write(path, planners::mip::to_mps(&program, &setup.scenario.name)).with_context(|| format!("{}: cannot write", path.display()))?;
            println!("posture program written to {} (objective constant {:.12e})", path.display(), program.constant);
        }
        if let Some(c) = crate::tasks::climb::coupled::coupled_problem(&setup.robot, &setup.scenario, task, &problem, &settings, &order)? {
            if let Some(path) = mps {
                let program = c.problem.program(&settings, &c.settings).map_err(|e| anyhow::anyhow!("{}: task.coupled: {e}", scenario.display()))?;
                let path = path.with_extension("coupled.mps");
                std::fs::write(&path, planners::mip::to_mps(&program, &format!("{}-coupled-p1", setup.scenario.name))).with_context(|| format!("{}: cannot write", path.display()))?;
                println!("coupled planner's P1 written to {} (McCormick envelopes of the moments; objective constant {:.12e})", path.display(), program.constant);
            }
            if let Some(path) = envelope {
                let file = planners::coupled::Envelope { robot: setup.robot.name.clone(), source: c.envelope_source.clone(), limbs: if c.problem.modes.is_empty() { c.problem.envelope.clone() } else { Vec::new() }, modes: c.problem.modes.clone() };
                crate::tasks::climb::coupled::write_envelope(path, &file, &format!("{}, from {}", setup.scenario.name, c.envelope_source)).map_err(|e| anyhow::anyhow!(e))?;
                println!("envelope written to {}", path.display());
            }
        }
    }
    if envelope.is_some() && task.coupled.is_none() {
        anyhow::bail!("{}: task.coupled: --envelope writes the coupled planner's boxes; this scenario has no [task.coupled]", scenario.display());
    }
    if let (Some(path), Some(t)) = (mps, &task.transition) {
        let (problem, settings, _) = crate::tasks::climb::transition::transition_problem(&setup.robot, &setup.world, &setup.scenario, t, &stance)?;
        let program = problem.program(&setup.robot, &settings).map_err(|e| anyhow::anyhow!("{}: task.transition: {e}", scenario.display()))?;
        let path = path.with_extension("transition.mps");
        std::fs::write(&path, planners::mip::to_mps(&program, &format!("{}-transition", setup.scenario.name))).with_context(|| format!("{}: cannot write", path.display()))?;
        println!("transition program written to {} (about the straight line's arms; objective constant {:.12e})", path.display(), program.constant);
    }
    let started = std::time::Instant::now();
    let climb = crate::tasks::climb::plan_climb(&setup.robot, &setup.world, &setup.scenario, task, &stance, &grippers)?;
    let total = started.elapsed().as_secs_f64();
    if let Some(t) = &climb.transition {
        let (p, sol) = (&t.plan, &t.plan.solution);
        println!(
            "transition plan: {} rounds, sequence {} ({}){}; {} variables ({} binary), {} constraints; gap {:.2e}{}, {} nodes, {} solves, moments left {:.1e} N·m, {:.3} s",
            p.rounds.len() - 1,
            p.sequence(),
            p.groups(),
            if t.task.sequence.is_some() { ", given by hand" } else { "" },
            p.variables,
            p.binaries,
            p.constraints,
            sol.gap,
            if sol.proven { " (proven)" } else { " (NOT proven: node limit)" },
            sol.nodes,
            p.iterations,
            p.moment_residual,
            p.time
        );
        for (i, r) in p.rounds.iter().enumerate() {
            let feet: Vec<String> = (0..p.legs.len()).map(|f| format!("{}{}:{}", if r.lifted[f] { "^" } else { "" }, p.leg_names[f], p.region_name(i, f))).collect();
            println!("  round {i}: body z {:.3} m, {}", r.body_position[2], feet.join(" "));
        }
        println!("  (^: lifted in that round)");
    }
    let (p, sol) = (&climb.plan, &climb.plan.solution);
    println!(
        "posture plan: {} rounds, {} variables ({} binary), {} constraints; objective {:.6}, gap {:.2e}{}, {} nodes, {:.3} s",
        p.rounds.len() - 1,
        p.variables,
        p.binaries,
        p.constraints,
        sol.objective,
        sol.gap,
        proof(sol.proven, p.segments, if climb.learned.as_ref().is_some_and(|u| !u.exact) { "NOT proven: learned, see below" } else { "NOT proven: node limit" }),
        sol.nodes,
        sol.time
    );
    if let Some(c) = &climb.coupled {
        println!("  {}", c.line());
    }
    if !climb.weak_holds.is_empty() {
        let list: Vec<String> = climb.weak_holds.iter().map(|w| format!("{} not on {} ({:.1} N)", w.leg, w.hold, w.adhesion)).collect();
        println!("  holds left out: a gripper's cautious adhesion there is below {:.1} N ([task.posture] min_adhesion): {}", climb.min_adhesion, list.join(", "));
    }
    if let Some(u) = &climb.learned {
        if u.reduce && u.exact {
            println!("  ReDUCE: the reduced programs of the {} clusters the forest votes for most have no plan here; the exact branch-and-bound made it", u.tried);
        } else if u.reduce {
            println!("  from learned strategies (ReDUCE): the best of the reduced programs of the {} clusters the forest votes for most ({} with a plan), proven within its cluster; gap to the whole relaxation's bound {:.2e}", u.tried, u.feasible, sol.gap);
        } else if u.exact {
            println!("  learned strategies: none of {} proposals was feasible here; the exact branch-and-bound made it", u.tried);
        } else {
            let judged = if sol.bound.is_finite() { format!("gap to the relaxation's bound {:.2e}", sol.gap) } else { if u.relaxation_bound { "its gap unknown (the relaxation did not solve)".into() } else { "its gap unknown ([task.posture] relaxation_bound = false)".into() } };
            let what = if sol.bound.is_finite() { "the nearest, their vote, the relaxation rounded" } else { "the nearest and their vote" };
            let near = match &u.weights {
                Some(w) => format!("nearest by the learned metric, θ's weights {w:?}"),
                None => "nearest by θ's spread".into(),
            };
            println!("  from learned strategies: {} of {} proposals feasible here ({what}; {near}), the best taken; {judged}", u.feasible, u.tried);
        }
    }
    let names: Vec<&str> = setup.robot.legs.iter().map(|l| l.name.as_str()).collect();
    for (j, r) in p.rounds.iter().enumerate() {
        let regions: Vec<String> = r.regions.iter().zip(&p.legs).map(|(&g, &l)| format!("{}:{}", names[l], p.region_names[g])).collect();
        println!(
            "  round {j}: body ({:.3}, {:.3}, {:.3}) m, yaw {:.1}°, {}",
            r.body_position[0],
            r.body_position[1],
            r.body_position[2],
            r.rotation[2].to_degrees(),
            regions.join(" ")
        );
    }
    let (s_tau, s_mu) = climb.schedule.lowest_safety_factors();
    println!(
        "force plans: {} instants in {:.3} s, lowest S_tau {s_tau:.2}, S_mu {s_mu:.2}; whole plan {total:.3} s; gait {:.1} s for {:.3} m ({:.2} m/min)",
        climb.schedule.instants.len() + 1,
        climb.schedule.force_time,
        climb.schedule.duration,
        p.climb(),
        p.climb() / climb.schedule.duration * 60.0
    );
    if let Some(path) = json {
        std::fs::write(path, serde_json::to_string_pretty(p)?).with_context(|| format!("{}: cannot write", path.display()))?;
        println!("plan written to {}", path.display());
    }
    Ok(())
}

fn print_summary(r: &RunResult, wall: f64) {
    println!(
        "simulated {:.3} s in {} steps of {} ms: {:.2} s wall, {:.1}x real time",
        r.sim_time,
        r.steps,
        r.dt * 1e3,
        wall,
        r.sim_time / wall.max(1e-9)
    );
    let b = &r.body_end.position;
    println!(
        "body: start z {:.4} m, end ({:.4}, {:.4}, {:.4}) m, lowest {:.4} m, creep {}",
        r.body_start[2],
        b[0],
        b[1],
        b[2],
        r.min_body_height,
        r.creep_speed.map_or("n/a".into(), |v| format!("{:.4} mm/s", v * 1e3))
    );
    println!("feet:  leg   Fn [N]   Ft [N]   mu_c/mu    slip [mm]");
    for f in &r.feet {
        let c = &f.final_contact;
        println!(
            "       {:<4} {:7.2}  {:7.2}   {:5.3}/{:3.2}   {:7.3}",
            f.leg,
            c.normal_force,
            c.tangential_force,
            c.friction_used(),
            c.mu,
            f.max_slip * 1e3
        );
    }
    let worst = r.joints.iter().max_by(|a, b| a.peak_torque_ratio.total_cmp(&b.peak_torque_ratio));
    if let Some(j) = worst {
        println!("peak torque: {} {:.2} N·m of {:.1} N·m ({:.0} %)", j.joint, j.peak_torque, j.torque_max, j.peak_torque_ratio * 100.0);
    }
    println!("sum of normal forces {:.1} N", r.total_normal_force);
    if let Some(p) = &r.force_plan {
        let achieved = r
            .feet
            .iter()
            .filter(|f| f.final_contact.normal_force > 0.0)
            .map(|f| f.final_contact.mu / f.final_contact.friction_used())
            .fold(f64::INFINITY, f64::min);
        let peak = r.joints.iter().map(|j| j.torque_max / j.final_torque.abs()).fold(f64::INFINITY, f64::min);
        println!("force plan: S_tau {:.2}, S_mu {:.2} planned; {peak:.2}, {achieved:.2} in the simulation", p.s_tau, p.s_mu);
    }
    if let Some(g) = &r.grasps {
        let sum = |f: fn(&crate::grasp::GripperMetrics) -> usize| g.grippers.iter().map(f).sum::<usize>();
        let peak = g.grippers.iter().map(|m| m.peak_utilization).fold(0.0, f64::max);
        let planned = r.climb.as_ref().map_or(String::new(), |c| format!("planned {:.0} %, ", c.planned_grasp_utilization * 100.0));
        println!("grasps: {} made, {} failed, {} missed; peak use of a grasp's capacity: {planned}simulated {:.0} %", sum(|m| m.grasps), sum(|m| m.failures), sum(|m| m.missed), peak * 100.0);
    }
    if let Some(c) = &r.climb {
        let sol = &c.posture_solution;
        println!(
            "climb: {:.3} m of {:.3} m planned, {}/{} rounds at {:.2} m/min; max slip {:.2} mm; feet at most {:.1} mm off their footholds; peak torque {:.0} % of the limit",
            c.height_climbed,
            c.planned_climb,
            c.rounds_done,
            c.rounds_planned,
            c.speed,
            c.max_slip * 1e3,
            c.max_placement_error * 1e3,
            c.peak_torque_ratio * 100.0
        );
        if c.planned_advance.abs() > 0.05 {
            println!("  across: {:.3} m of {:.3} m planned", c.advance, c.planned_advance);
        }
        println!(
            "  safety factors: planned S_tau {:.2}, S_mu {:.2}; simulated {:.2}, {:.2}; forces vs plan: median {:.1} %, 90th pct {:.1} % over {} instants",
            c.planned_s_tau,
            c.planned_s_mu,
            c.simulated_s_tau,
            c.simulated_s_mu,
            c.force_error_median * 100.0,
            c.force_error_p90 * 100.0,
            c.instants.len()
        );
        if let Some(t) = &c.transition {
            println!(
                "  transition: {} ({}){}, {} rounds, gap {:.2e}{}, {} nodes, moments left {:.1e} N·m",
                t.sequence,
                t.groups,
                if t.given { ", given by hand" } else { "" },
                t.rounds.len() - 1,
                t.solution.gap,
                if t.solution.proven { " (proven)" } else { " (not proven)" },
                t.solution.nodes,
                t.moment_residual
            );
        }
        if let Some(co) = &c.coupled {
            println!("  {}", co.line());
        }
        println!(
            "  posture plan: {} variables ({} binary), gap {:.2e}{}, {} nodes, {:.3} s; {} force plans in {:.3} s; max yaw {:.1}°",
            c.posture_variables,
            c.posture_binaries,
            sol.gap,
            proof(sol.proven, c.posture_segments, "not proven"),
            sol.nodes,
            sol.time,
            c.force_plans,
            c.force_plan_time,
            c.max_yaw_deg
        );
    }
    println!("{}: {}", if r.outcome.success { "SUCCESS" } else { "FAILURE" }, r.outcome.reason);
}

fn batch(sweep_path: &std::path::Path, jobs: Option<usize>, shard: Option<String>, out: Option<PathBuf>, max_points: Option<usize>, rerun: Option<&str>) -> ExitCode {
    use crate::batch::{run_batch, BatchOptions, Shard};
    let sweep = match worlds::Sweep::load(sweep_path) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let record = match rerun.map(sweep_sink).transpose() {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: {}: --rerun: {e}", sweep_path.display());
            return ExitCode::from(2);
        }
    };
    let shard = match shard.map(|s| Shard::parse(&s).map(Some)).unwrap_or_else(Shard::from_env) {
        Ok(s) => s.unwrap_or(Shard::ALL),
        Err(e) => {
            eprintln!("error: --shard: {e}");
            return ExitCode::from(2);
        }
    };
    let jobs = jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    if jobs == 0 {
        eprintln!("error: --jobs: must be at least 1");
        return ExitCode::from(2);
    }
    let out_dir = out.unwrap_or_else(|| PathBuf::from("out").join(&sweep.name));
    let options = BatchOptions { jobs, shard, out_dir: out_dir.clone(), max_points, progress: true };
    println!("chimney batch: {} ({:?} mode), {} points, shard {}/{}, {jobs} jobs -> {}", sweep.name, sweep.mode, sweep.points().len(), shard.index, shard.count, out_dir.display());
    match run_batch(&sweep, &options) {
        Ok(s) => {
            let count = |f: &dyn Fn(&crate::batch::PointResult) -> bool| s.results.iter().filter(|r| f(r)).count();
            println!("{} points in this shard: {} already done, {} run now; {} good, {} not", s.points, s.skipped, s.ran, count(&|r| r.outcome.good()), count(&|r| !r.outcome.good()));
            println!("results: {} and {}", s.jsonl.display(), s.csv.display());
            let errors: Vec<&crate::batch::PointResult> = s.results.iter().filter(|r| r.outcome == crate::batch::PointOutcome::Error).collect();
            if let Some(sink) = &record {
                if let Err(e) = record_sweep(sink, &sweep, &s.results) {
                    eprintln!("error: {e}");
                    return ExitCode::from(2);
                }
            }
            if shard.count == 1 {
                let map = out_dir.join("map.png");
                match crate::plot::feasibility_map(&map, &sweep.name, &s.results) {
                    Ok(()) => println!("map: {}", map.display()),
                    Err(e) => eprintln!("warning: {}: cannot draw the map: {e}", map.display()),
                }
            } else {
                println!("merge the shards with: chimney merge {} --out {}", out_dir.display(), out_dir.display());
            }
            if let Some(first) = errors.first() {
                eprintln!("error: {} points could not be evaluated, e.g. point {}: {}", errors.len(), first.index, first.reason);
                return ExitCode::from(1);
            }
            ExitCode::from(0)
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}

/// The sink of `chimney batch --rerun`, checked before the sweep runs.
#[cfg(feature = "rerun")]
type SweepSink = crate::observers::record::Sink;
#[cfg(not(feature = "rerun"))]
type SweepSink = ();

#[cfg(feature = "rerun")]
fn sweep_sink(s: &str) -> Result<SweepSink, String> {
    crate::observers::record::Sink::parse(s)
}
#[cfg(not(feature = "rerun"))]
fn sweep_sink(_: &str) -> Result<SweepSink, String> {
    Err("this chimney was built without Rerun: build with `--features rerun`".into())
}

#[cfg(feature = "rerun")]
fn record_sweep(sink: &SweepSink, sweep: &worlds::Sweep, results: &[crate::batch::PointResult]) -> Result<(), crate::SimError> {
    crate::observers::record::sweep::record(sink, sweep, results)?;
    println!("sweep recording: {sink:?}");
    Ok(())
}
#[cfg(not(feature = "rerun"))]
fn record_sweep(_: &SweepSink, _: &worlds::Sweep, _: &[crate::batch::PointResult]) -> Result<(), crate::SimError> {
    Ok(())
}

fn control(scenario: &std::path::Path, buses: Vec<String>, imu: Option<String>, check: bool, duration: Option<f64>, on_loss: crate::control::OnLoss) -> ExitCode {
    use crate::control::{ControlError, ControlOptions};
    let fail = |code: u8, e: &dyn std::fmt::Display| {
        eprintln!("error: {e}");
        ExitCode::from(code)
    };
    let mut pairs = Vec::new();
    for b in &buses {
        match b.split_once('=') {
            Some((name, path)) if !name.is_empty() && !path.is_empty() => pairs.push((name.to_owned(), path.to_owned())),
            _ => return fail(2, &format!("--bus `{b}`: expected NAME=PATH, e.g. --bus left=/dev/ttyUSB0")),
        }
    }
    if let Some(d) = duration.filter(|d| !(*d > 0.0 && d.is_finite())) {
        return fail(2, &format!("--duration: must be a positive number of seconds, got {d}"));
    }
    let setup = match Setup::load(scenario) {
        Ok(s) => s,
        Err(e) => return fail(2, &e),
    };
    let options = ControlOptions { buses: pairs, imu, check_only: check, duration, on_loss };
    match crate::control::control(&setup, &options) {
        Ok(s) if check => {
            let _ = s;
            println!("every servo matches {}", setup.robot.description_path.display());
            ExitCode::SUCCESS
        }
        Ok(s) => {
            println!(
                "drove {} cycles in {:.2} s ({:.2} ms a cycle); {} retries, {} timeouts, {} corrupted frames; IMU: {} bad checksums",
                s.cycles,
                s.time,
                s.mean_period * 1e3,
                s.retries,
                s.timeouts,
                s.corrupt,
                s.imu_bad_checksums
            );
            for a in &s.alarms {
                println!("servo fault: {a}; the gait halted, every servo holding its goal");
            }
            ExitCode::SUCCESS
        }
        Err(ControlError::Input(e)) => fail(2, &format!("{}: {e}", scenario.display())),
        Err(ControlError::Lost(e)) => fail(1, &e),
    }
}

fn merge(inputs: &[PathBuf], out: &std::path::Path) -> ExitCode {
    if inputs.is_empty() {
        eprintln!("error: give result files or folders to merge");
        return ExitCode::from(2);
    }
    for i in inputs {
        if !i.exists() {
            eprintln!("error: {}: no such file or folder", i.display());
            return ExitCode::from(2);
        }
    }
    match crate::batch::merge(inputs, out) {
        Ok(r) => {
            let map = out.join("map.png");
            let _ = crate::plot::feasibility_map(&map, &folder_name(out), &r);
            println!("merged {} points into {} (and results.csv, map.png)", r.len(), out.join("results.jsonl").display());
            ExitCode::from(0)
        }
        Err(e) => {
            eprintln!("error: merge: {e}");
            ExitCode::from(2)
        }
    }
}

/// A results folder's name, the sweep's (`out/<name>`), for a map's title.
fn folder_name(dir: &std::path::Path) -> String {
    std::fs::canonicalize(dir).ok().as_deref().unwrap_or(dir).file_name().map_or("sweep".into(), |n| n.to_string_lossy().into_owned())
}

fn plot(results: &std::path::Path, out: Option<PathBuf>, agreement: Option<PathBuf>) -> ExitCode {
    let r = crate::batch::read_results(results);
    if r.is_empty() {
        eprintln!("error: {}: no results in it", results.display());
        return ExitCode::from(2);
    }
    let dir = results.parent().unwrap_or(std::path::Path::new("."));
    let out = out.unwrap_or_else(|| dir.join("map.png"));
    if let Err(e) = crate::plot::feasibility_map(&out, &folder_name(dir), &r) {
        eprintln!("error: {}: {e}", out.display());
        return ExitCode::from(2);
    }
    println!("map: {}", out.display());
    if let Some(sim) = agreement {
        let s = crate::batch::read_results(&sim);
        if s.is_empty() {
            eprintln!("error: {}: no results in it", sim.display());
            return ExitCode::from(2);
        }
        let a = dir.join("agreement.png");
        if let Err(e) = crate::plot::agreement_map(&a, &folder_name(dir), &r, &s) {
            eprintln!("error: {}: {e}", a.display());
            return ExitCode::from(2);
        }
        println!("agreement map: {}", a.display());
    }
    ExitCode::from(0)
}

/// `chimney posture-data`: solved posture problems for learned strategies.
fn posture_data(scenario: &std::path::Path, samples: usize, seed: u64, jobs: Option<usize>, out: &std::path::Path) -> ExitCode {
    if samples == 0 {
        eprintln!("error: --samples: must be at least 1");
        return ExitCode::from(2);
    }
    if jobs == Some(0) {
        eprintln!("error: --jobs: must be at least 1");
        return ExitCode::from(2);
    }
    let family = match Loaded::load(scenario).map_err(|e| e.to_string()).and_then(|l| crate::posture_data::Family::of(l).map_err(|e| e.to_string())) {
        Ok(f) => f,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let jobs = jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    println!("chimney posture-data: {} ({}), {samples} problems over {:?}, seed {seed}, {jobs} jobs -> {}", family.base.scenario.name, scenario.display(), family.names, out.display());
    match crate::posture_data::generate(&family, samples, seed, jobs, out, true) {
        Ok(d) => {
            let solved = d.samples.iter().filter(|s| s.strategy.is_some()).count();
            let strategies: std::collections::BTreeSet<_> = d.samples.iter().filter_map(|s| s.strategy.as_ref().map(|s| format!("{s:?}"))).collect();
            println!("{} problems: {solved} solved ({} distinct strategies), {} without a plan -> {}", d.samples.len(), strategies.len(), d.samples.len() - solved, out.display());
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}

/// `chimney grasp-data`: the synthetic shear dataset written, then fitted and checked.
fn grasp_data(samples: usize, seed: u64, out: &std::path::Path) -> ExitCode {
    use planners::grasp::{dataset, synthetic, ShearGp};
    if samples < 3 {
        eprintln!("error: --samples: a Gaussian process needs at least 3 samples, got {samples}");
        return ExitCode::from(2);
    }
    let data = synthetic::samples(samples, seed);
    if let Err(e) = std::fs::write(out, dataset::write(&data, &synthetic::header(samples, seed))) {
        eprintln!("error: --out {}: {e}", out.display());
        return ExitCode::from(2);
    }
    println!("wrote {samples} synthetic samples (seed {seed}) to {}", out.display());
    let start = std::time::Instant::now();
    let gp = match ShearGp::fit(&data) {
        Ok(gp) => gp,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    };
    let h = gp.hyper;
    println!("fitted in {:.2} s: sigma_f {:.3} N, length {:.3} (standardized inputs), sigma_n {:.3} N (the data's noise: {} N), log marginal likelihood {:.2}", start.elapsed().as_secs_f64(), h.sigma_f, h.length, h.sigma_n, synthetic::NOISE, gp.log_likelihood);
    let fresh = synthetic::samples(1000, seed ^ 0xF8E5);
    let errors: Vec<f64> = fresh.iter().map(|s| gp.predict(&s.state).0 - synthetic::truth(&s.state)).collect();
    let rms = (errors.iter().map(|e| e * e).sum::<f64>() / errors.len() as f64).sqrt();
    let cautious = fresh.iter().filter(|s| gp.cautious(&s.state, 2.0) <= synthetic::truth(&s.state)).count();
    println!("at 1000 fresh states: mean {rms:.3} N RMS from the truth; mean - 2 sigma below the truth at {:.1} %", cautious as f64 / 10.0);
    ExitCode::SUCCESS
}

/// How a posture plan's proof reads: whole, or per segment of a plan made in segments.
fn proof(proven: bool, segments: usize, not: &str) -> String {
    match (proven, segments) {
        (true, 1) => " (proven)".into(),
        (true, n) => format!(" (each of its {n} segments proven, not the whole climb)"),
        (false, 1) => format!(" ({not})"),
        (false, n) => format!(" ({not}, in one of its {n} segments)"),
    }
}
