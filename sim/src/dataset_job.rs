//! A dataset generated as a batch job: a JSON-lines file of a header and one solved
//! problem a line, the problems solved in parallel, each line appended as it finishes (an
//! interrupted generation loses only the problems in flight), a file that exists resumed
//! when its header matches, and the whole rewritten in index order at the end (the same
//! bytes whatever the jobs). The posture strategies' and the envelopes' datasets use it.

use std::io::Write;
use std::path::Path;

/// A problem's line: its index in the family.
pub trait Indexed: serde::Serialize + Send {
    fn index(&self) -> usize;
}

impl Indexed for planners::strategies::Sample {
    fn index(&self) -> usize {
        self.index
    }
}

impl Indexed for planners::coupled::learning::Sample {
    fn index(&self) -> usize {
        self.index
    }
}

/// Writes (or completes) the dataset at `out`: `header`, then problems `0..samples`, each
/// made by `solve` on `jobs` threads. `read` reads a dataset there (its header and its
/// lines); `progress` prints a line every ten problems, naming them `what`.
pub fn generate<H, S>(out: &Path, header: &H, samples: usize, jobs: usize, progress: bool, what: &str, read: impl Fn(&Path) -> Result<(H, Vec<S>), String>, solve: impl Fn(usize) -> S + Sync) -> Result<Vec<S>, String>
where
    H: serde::Serialize + PartialEq + std::fmt::Debug,
    S: Indexed,
{
    let mut done = std::collections::BTreeSet::new();
    if out.exists() {
        let (h, lines) = read(out)?;
        if h != *header {
            return Err(format!("{}: a dataset of other problems is there ({h:?}); give another --out", out.display()));
        }
        done.extend(lines.iter().map(|s| s.index()));
    } else {
        std::fs::write(out, serde_json::to_string(header).expect("serializable") + "\n").map_err(|e| format!("{}: {e}", out.display()))?;
    }
    let todo: Vec<usize> = (0..samples).filter(|i| !done.contains(i)).collect();
    let file = std::sync::Mutex::new(std::fs::OpenOptions::new().append(true).open(out).map_err(|e| format!("{}: {e}", out.display()))?);
    let next = std::sync::atomic::AtomicUsize::new(0);
    let finished = std::sync::atomic::AtomicUsize::new(0);
    let started = std::time::Instant::now();
    let failure = std::sync::Mutex::new(None::<String>);
    std::thread::scope(|scope| {
        for _ in 0..jobs.max(1) {
            scope.spawn(|| loop {
                let k = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                let Some(&index) = todo.get(k) else { break };
                let sample = solve(index);
                let line = serde_json::to_string(&sample).expect("serializable") + "\n";
                let mut f = file.lock().expect("a writer panicked");
                if let Err(e) = f.write_all(line.as_bytes()).and_then(|_| f.flush()) {
                    *failure.lock().expect("poisoned") = Some(format!("{}: {e}", out.display()));
                    break;
                }
                let n = finished.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
                if progress && (n % 10 == 0 || n == todo.len()) {
                    let t = started.elapsed().as_secs_f64();
                    eprintln!("{n}/{} {what} solved, {t:.1} s elapsed, ETA {:.0} s", todo.len(), t / n as f64 * (todo.len() - n) as f64);
                }
            });
        }
    });
    if let Some(e) = failure.into_inner().expect("poisoned") {
        return Err(e);
    }
    let (h, mut lines) = read(out)?;
    lines.sort_by_key(|s| s.index());
    rewrite(out, &h, &lines)?;
    Ok(lines)
}

/// Writes the dataset `header` and `lines` to `out` whole (through a temporary file, so
/// that a failure leaves the old one).
pub fn rewrite<H: serde::Serialize, S: serde::Serialize>(out: &Path, header: &H, lines: &[S]) -> Result<(), String> {
    let mut text = serde_json::to_string(header).expect("serializable") + "\n";
    for s in lines {
        text += &(serde_json::to_string(s).expect("serializable") + "\n");
    }
    let tmp = out.with_extension("jsonl.tmp");
    std::fs::write(&tmp, text).and_then(|_| std::fs::rename(&tmp, out)).map_err(|e| format!("{}: {e}", out.display()))
}

/// `f` of each of `items` on `jobs` threads, in the items' order.
pub fn parallel_map<T: Sync, R: Send>(items: &[T], jobs: usize, f: impl Fn(&T) -> R + Sync) -> Vec<R> {
    let next = std::sync::atomic::AtomicUsize::new(0);
    let done = std::sync::Mutex::new(Vec::with_capacity(items.len()));
    std::thread::scope(|scope| {
        for _ in 0..jobs.max(1) {
            scope.spawn(|| loop {
                let k = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                let Some(item) = items.get(k) else { break };
                let r = f(item);
                done.lock().expect("a worker panicked").push((k, r));
            });
        }
    });
    let mut done = done.into_inner().expect("a worker panicked");
    done.sort_by_key(|(k, _)| *k);
    done.into_iter().map(|(_, r)| r).collect()
}
