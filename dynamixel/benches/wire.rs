//! The wire between a controller and the servos, in one run:
//! - round trip of an 18-servo position sync read over a pseudo-terminal pair (a thread
//!   serving the emulated bus on the master side, the client on the slave side, as
//!   `chimney run --dxl-pty` and `chimney control` do), against the same read on the
//!   emulated bus in-process (encoding, dispatch and parsing only), and against the wire
//!   time of a real 1 Mbps bus (the emulated bus's timing model);
//! - the control-cycle rate two buses reach over ptys when nothing paces them (goal sync
//!   write + position sync read on each), against the 7 ms cycle of the bus model.
//!
//! Run: `cargo bench -p dynamixel --bench wire`

use dynamixel::pty::Pty;
use dynamixel::{table, Bus, BusSettings, Client, Device, Model, Serial};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

fn bus() -> Bus {
    let mut bus = Bus::new(1_000_000, BusSettings::default());
    for id in 1..=18 {
        let mut d = Device::new(Model::Mx106, id);
        d.table.set(table::RETURN_DELAY_TIME, 0); // as SiLVIA's servos are configured
        bus.add(d);
    }
    bus
}

/// Serves a bus on a new pty until `stop`; returns the slave path.
fn serve(stop: Arc<AtomicBool>) -> (String, std::thread::JoinHandle<()>) {
    let mut pty = Pty::open().unwrap();
    let path = pty.path.clone();
    let h = std::thread::spawn(move || {
        let mut bus = bus();
        while !stop.load(Ordering::Relaxed) {
            let bytes = pty.read_available();
            if bytes.is_empty() {
                std::thread::sleep(Duration::from_micros(20));
                continue;
            }
            let t = bus.transact(&bytes);
            if !t.response.is_empty() {
                let _ = pty.write_all(&t.response);
            }
        }
    });
    (path, h)
}

fn main() {
    let ids: Vec<u8> = (1..=18).collect();
    let goals: Vec<(u8, Vec<u8>)> = ids.iter().map(|&i| (i, 2048i32.to_le_bytes().to_vec())).collect();
    // In-process: the emulated bus as the transport.
    let mut local = Client::new(bus());
    let n = 20_000;
    let t = Instant::now();
    for _ in 0..n {
        assert!(local.sync_read(table::PRESENT_POSITION, 4, &ids).unwrap().iter().all(Option::is_some));
    }
    let in_process = t.elapsed().as_secs_f64() / n as f64;
    let wire = bus().transact(&dynamixel::instructions::sync_read(table::PRESENT_POSITION, 4, &ids)).duration;

    let stop = Arc::new(AtomicBool::new(false));
    let (path_a, ha) = serve(stop.clone());
    let (path_b, hb) = serve(stop.clone());
    let mut a = Client::new(Serial::open(&path_a, 1_000_000).unwrap());
    let mut b = Client::new(Serial::open(&path_b, 1_000_000).unwrap());
    for _ in 0..200 {
        a.sync_read(table::PRESENT_POSITION, 4, &ids).unwrap(); // warm up
    }
    let n = 2_000;
    let mut samples = Vec::with_capacity(n);
    for _ in 0..n {
        let t = Instant::now();
        assert!(a.sync_read(table::PRESENT_POSITION, 4, &ids).unwrap().iter().all(Option::is_some));
        samples.push(t.elapsed().as_secs_f64());
    }
    samples.sort_by(f64::total_cmp);
    let (median, p99) = (samples[n / 2], samples[n * 99 / 100]);
    println!("18-servo sync read round trip over a pty: median {:.0} µs, p99 {:.0} µs; in-process {:.1} µs ({:.0}x); a 1 Mbps bus's wire time (RDT 0) {:.0} µs", median * 1e6, p99 * 1e6, in_process * 1e6, median / in_process, wire * 1e6);

    let cycles = 1_000;
    let t = Instant::now();
    for _ in 0..cycles {
        for c in [&mut a, &mut b] {
            c.sync_write(table::GOAL_POSITION, 4, &goals).unwrap();
            c.sync_read(table::PRESENT_POSITION, 4, &ids).unwrap();
        }
    }
    let period = t.elapsed().as_secs_f64() / cycles as f64;
    let modelled = 0.007; // 2 x 18 MX-106 at 1 Mbps: 4.06 ms of wire + 2 ms of host, on 1 ms steps
    println!(
        "two buses over ptys, unpaced: a cycle every {:.2} ms ({:.0} Hz), {:.1}x the bus model's {:.0} Hz; retries {}, timeouts {}",
        period * 1e3,
        1.0 / period,
        modelled / period,
        1.0 / modelled,
        a.stats.retries + b.stats.retries,
        a.stats.timeouts + b.stats.timeouts
    );
    stop.store(true, Ordering::Relaxed);
    let _ = (ha.join(), hb.join());
}
