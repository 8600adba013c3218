//! The `chimney` command line.

use crate::run::{RunOptions, RunResult, Setup};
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
    /// Run a scenario headless and print a summary.
    Run {
        /// Scenario file (TOML): robot, world, stance, task, duration, success criteria.
        scenario: PathBuf,
        /// Simulated time to run, s (default: the scenario's duration).
        #[arg(long, value_name = "S", allow_negative_numbers = true)]
        duration: Option<f64>,
        /// Write the full result (metrics, per-foot and per-joint data, trace) as JSON.
        #[arg(long, value_name = "FILE")]
        json: Option<PathBuf>,
        /// Trace sample rate in the JSON, Hz of simulated time (0: no trace).
        #[arg(long, value_name = "HZ", default_value_t = 50.0, allow_negative_numbers = true)]
        trace_rate: f64,
        /// Expose each Dynamixel bus on a pseudo-terminal (paths printed) for the ROBOTIS
        /// SDK or your robot code; the scenario's controller is off and the body is held
        /// on a stand. Runs in real time unless --realtime-factor says otherwise.
        #[arg(long)]
        dxl_pty: bool,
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
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    let (scenario, duration, json, trace_rate, dxl_pty, realtime_factor, rerun, rerun_rate) = match cli.command {
        Some(Command::Run { scenario, duration, json, trace_rate, dxl_pty, realtime_factor, rerun, rerun_rate }) => {
            (scenario, duration, json, trace_rate, dxl_pty, realtime_factor, rerun, rerun_rate)
        }
        None => (default_scenario(), None, None, 50.0, false, None, None, 60.0),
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
    let extra = Extra { dxl_pty, realtime_factor, rerun: rerun.map(|s| (s, rerun_rate)) };
    match run(&scenario, duration, json.as_deref(), trace_rate, extra) {
        Ok(result) => ExitCode::from(if result.outcome.success { 0 } else { 1 }),
        Err(e) => {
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
    realtime_factor: Option<f64>,
    rerun: Option<(String, f64)>,
}

fn run(scenario: &std::path::Path, duration: Option<f64>, json: Option<&std::path::Path>, trace_rate: f64, extra: Extra) -> anyhow::Result<RunResult> {
    use anyhow::Context;
    let setup = Setup::load(scenario)?;
    let sc = &setup.scenario;
    println!("chimney: {} ({}), robot {}, world {}", sc.name, scenario.display(), setup.robot.name, sc.world_path().display());
    let options = RunOptions { duration, trace_rate, progress: !extra.dxl_pty, dxl_pty: extra.dxl_pty, realtime_factor: extra.realtime_factor, rerun: extra.rerun, ..Default::default() };
    let started = std::time::Instant::now();
    let result = crate::run::run(&setup, &options)?;
    let wall = started.elapsed().as_secs_f64();
    print_summary(&result, wall);
    if let Some(path) = json {
        let text = serde_json::to_string_pretty(&result).context("serialising the result")?;
        std::fs::write(path, text).with_context(|| format!("{}: cannot write the JSON result", path.display()))?;
        println!("result written to {}", path.display());
    }
    Ok(result)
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
    println!("{}: {}", if r.outcome.success { "SUCCESS" } else { "FAILURE" }, r.outcome.reason);
}
