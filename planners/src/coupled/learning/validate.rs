//! Validation of an envelope on held-back labelled problems, the columns of Table 5.2:
//! P1 correct feasible (P feasible and P1 feasible: condition 1), P1 correct infeasible
//! (P infeasible and P1 infeasible: condition 2), P1 → P2 correct feasible (P1's arms
//! kept, the forces solved with the moments exact: condition 3, the convex projection),
//! and P1 → P2 by the "NLP" projection (the arms and forces solved together: here the
//! moments linearised about P1's solution until exact, [`StanceProblem::refine`]).
//!
//! [`StanceProblem::refine`]: crate::coupled::stance::StanceProblem::refine

use super::family::Family;
use super::{Dataset, Label};
use crate::coupled::stance::Moments;
use crate::coupled::LimbEnvelope;
use crate::PlannerError;

/// One row of Table 5.2.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Validation {
    /// The labelled problems: feasible and infeasible.
    pub feasible: usize,
    pub infeasible: usize,
    pub p1_correct_feasible: f64,
    pub p1_correct_infeasible: f64,
    /// The infeasible problems whose P̄ (the moments dropped) is feasible: those only the
    /// moments make infeasible, where the envelope decides.
    pub infeasible_by_moments: usize,
    pub p1_correct_infeasible_by_moments: f64,
    pub p2_correct_feasible: f64,
    pub nlp_correct_feasible: f64,
    /// P1's mean solve time, s (not deterministic; not for comparisons across runs).
    #[serde(skip)]
    pub p1_time: f64,
}

impl Validation {
    /// The row as the table prints it.
    pub fn row(&self, name: &str) -> String {
        // A share of no problems is not a number: "—".
        let pct = |share: f64, of: usize, width: usize| if of == 0 { format!("{:>width$}  ", "—") } else { format!("{:>width$.2} %", 100.0 * share) };
        format!(
            "{name:<10} {} {} {} {} {}   ({} feasible, {} infeasible, {} by the moments; P1 {:.1} ms)",
            pct(self.p1_correct_feasible, self.feasible, 7),
            pct(self.p1_correct_infeasible, self.infeasible, 9),
            pct(self.p2_correct_feasible, self.feasible, 9),
            pct(self.nlp_correct_feasible, self.feasible, 9),
            pct(self.p1_correct_infeasible_by_moments, self.infeasible_by_moments, 11),
            self.feasible,
            self.infeasible,
            self.infeasible_by_moments,
            1e3 * self.p1_time
        )
    }

    pub const HEADER: &'static str = "envelope   P1 correct  P1 correct  P1→P2 correct  P1→P2 (NLP)  P1 correct infeasible\n           feasible    infeasible  feasible       correct feas.  where only the moments are";
}

/// Per labelled problem: (P feasible, P1 feasible, P2 feasible, NLP feasible, P1 time).
type Outcome = (bool, bool, bool, bool, f64);

/// Whether a labelled problem is infeasible with a P̄ point (only its moments fail).
fn by_moments(s: &super::Sample) -> bool {
    s.label == Label::Infeasible && !s.points.is_empty()
}

/// The envelope `env` on the labelled problems of `data`, on `jobs` threads.
pub fn validate(family: &Family, data: &Dataset, env: &[LimbEnvelope], jobs: usize) -> Result<Validation, PlannerError> {
    validate_modes(family, data, &[env], jobs)
}

/// A multi-mode envelope (section 5.2.4.3; one entry: one envelope) on the labelled
/// problems of `data`: P1 of one posture with a binary a mode is feasible when P1 in some
/// mode's boxes is, and P2 projects the first such mode's solution.
pub fn validate_modes(family: &Family, data: &Dataset, modes: &[&[LimbEnvelope]], jobs: usize) -> Result<Validation, PlannerError> {
    let labelled: Vec<usize> = (0..data.samples.len()).filter(|&i| data.samples[i].label != Label::Undecided).collect();
    let next = std::sync::atomic::AtomicUsize::new(0);
    let out = std::sync::Mutex::new(Vec::<(usize, Result<Outcome, PlannerError>)>::new());
    std::thread::scope(|scope| {
        for _ in 0..jobs.max(1) {
            scope.spawn(|| loop {
                let k = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                let Some(&i) = labelled.get(k) else { break };
                let s = &data.samples[i];
                let problem = family.problem(&s.down, &s.terrains);
                let c = &family.coupled;
                let r = (|| -> Result<Outcome, PlannerError> {
                    let t = std::time::Instant::now();
                    let mut p1 = None;
                    for env in modes {
                        p1 = problem.solve(c, &Moments::Envelope(env))?;
                        if p1.is_some() {
                            break;
                        }
                    }
                    let time = t.elapsed().as_secs_f64();
                    let Some(p1) = p1 else { return Ok((s.label == Label::Feasible, false, false, false, time)) };
                    if s.label != Label::Feasible {
                        return Ok((false, true, false, false, time));
                    }
                    let p2 = problem.solve(c, &Moments::Arms(&p1.arms, p1.body))?.is_some();
                    let nlp = problem.refine(c, &p1)?.is_some();
                    Ok((true, true, p2, nlp, time))
                })();
                out.lock().expect("a worker panicked").push((i, r));
            });
        }
    });
    let mut out = out.into_inner().expect("a worker panicked");
    out.sort_by_key(|(i, _)| *i);
    let (mut nf, mut ni, mut f1, mut i1, mut f2, mut fn_, mut time) = (0, 0, 0, 0, 0, 0, 0.0);
    let (mut nm, mut im) = (0, 0);
    for (i, r) in out {
        let (p, p1, p2, nlp, t) = r?;
        if by_moments(&data.samples[i]) {
            nm += 1;
            im += !p1 as usize;
        }
        time += t;
        if p {
            nf += 1;
            f1 += p1 as usize;
            f2 += p2 as usize;
            fn_ += nlp as usize;
        } else {
            ni += 1;
            i1 += !p1 as usize;
        }
    }
    let share = |a: usize, n: usize| if n == 0 { 0.0 } else { a as f64 / n as f64 };
    Ok(Validation {
        feasible: nf,
        infeasible: ni,
        p1_correct_feasible: share(f1, nf),
        p1_correct_infeasible: share(i1, ni),
        infeasible_by_moments: nm,
        p1_correct_infeasible_by_moments: share(im, nm),
        p2_correct_feasible: share(f2, nf),
        nlp_correct_feasible: share(fn_, nf),
        p1_time: time / (nf + ni).max(1) as f64,
    })
}
