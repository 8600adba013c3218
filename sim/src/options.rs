//! How to run a scenario, beyond what the scenario says: the command line's choices.

use crate::physics::BuildOptions;

/// How to run, beyond what the scenario says.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Override of the scenario's duration, s.
    pub duration: Option<f64>,
    /// Rate of the trace in the result, Hz of simulated time (0 = no trace).
    pub trace_rate: f64,
    pub build: BuildOptions,
    /// Show progress on stderr (only when it is a terminal).
    pub progress: bool,
    /// Expose each bus on a pseudo-terminal for outside clients (the ROBOTIS SDK, robot
    /// code): the scenario's own controller is off and the body stays on its stand.
    pub dxl_pty: bool,
    /// With `dxl_pty`: the robot is free (not held) and is the outside controller's
    /// (`chimney control` in another process); the run starts at its first packet, the
    /// IMU streams on a pty of its own, and the scenario's task is judged as in-process.
    pub free: bool,
    /// Pace the run against the wall clock: 1.0 is real time (default with `dxl_pty`).
    pub realtime_factor: Option<f64>,
    /// Stream the run to Rerun: the sink (`out.rrd`, `spawn`, `connect[=URL]`) and the
    /// logging rate in Hz of sim time. Needs the `rerun` feature.
    pub rerun: Option<(String, f64)>,
}

impl Default for RunOptions {
    fn default() -> Self {
        RunOptions { duration: None, trace_rate: 50.0, build: BuildOptions::default(), progress: false, dxl_pty: false, free: false, realtime_factor: None, rerun: None }
    }
}
