//! CPU time of a run of the braced SiLVIA with Rerun recording off, at 100 Hz of sim time, and at
//! the full physics rate (1 kHz), to an .rrd file, in the same run (issue 5).
//! Target: under 5 % overhead at the default rate.
//!
//! Run: `cargo bench -p sim --features rerun --bench record`

use sim::{run, RunOptions, Setup};

/// CPU time of this process (all threads: Rerun's batcher and writer count), s. Less
/// sensitive than wall time to other work on these shared machines.
fn cpu_time() -> f64 {
    // SAFETY: getrusage fills the struct we hand it.
    let mut u: libc::rusage = unsafe { std::mem::zeroed() };
    unsafe { libc::getrusage(libc::RUSAGE_SELF, &mut u) };
    let tv = |t: libc::timeval| t.tv_sec as f64 + t.tv_usec as f64 * 1e-6;
    tv(u.ru_utime) + tv(u.ru_stime)
}

fn main() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../worlds/scenarios/brace.toml");
    let setup = Setup::load(path).unwrap();
    let dir = std::env::temp_dir().join(format!("chimney-record-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let time = |rate: Option<f64>| {
        let rerun = rate.map(|r| (dir.join(format!("r{r}.rrd")).to_str().unwrap().to_owned(), r));
        let opts = RunOptions { duration: Some(10.0), trace_rate: 0.0, rerun, ..Default::default() };
        let t = cpu_time();
        run(&setup, &opts).unwrap();
        cpu_time() - t
    };
    time(None); // warm up
    // Interleaved rounds, so that a busy spell on the machine hits every mode alike;
    // the overhead is the median over rounds of each mode's time against the round's
    // time with recording off.
    let rates = [None, Some(60.0), Some(100.0), Some(1000.0)];
    let rounds = 7;
    let mut times = vec![Vec::new(); rates.len()];
    for _ in 0..rounds {
        for (k, r) in rates.iter().enumerate() {
            times[k].push(time(*r));
        }
    }
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let overhead = |k: usize| median((0..rounds).map(|i| times[k][i] / times[0][i] - 1.0).collect());
    let size = |r: f64| std::fs::metadata(dir.join(format!("r{r}.rrd"))).map(|m| m.len() as f64 / 1e6).unwrap_or(0.0);
    println!("braced SiLVIA, 10 s of sim time, CPU time of the process, {rounds} interleaved rounds:");
    println!("  recording off:        {:.3} s median", median(times[0].clone()));
    for (k, label) in [(1, "60 Hz (default)"), (2, "100 Hz"), (3, "full rate (1 kHz)")] {
        let r = rates[k].unwrap();
        println!("  {label:<20}  {:.3} s median, overhead {:+.1} %, {:.1} MB", median(times[k].clone()), overhead(k) * 100.0, size(r));
    }
    println!("  target: < 5 % at the default rate -> {}", if overhead(1) < 0.05 { "met" } else { "NOT met" });
    let _ = std::fs::remove_dir_all(&dir);
}
