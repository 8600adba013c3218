//! The evolutionary approach of section 5.2.2.2: a genetic algorithm whose chromosome is
//! the envelope's lower and upper bounds (per leg, its arm's and force's six axes).
//! Uniform crossover takes each lower/upper pair whole from one parent; a mutation moves a
//! pair, at a rate that falls with the generation. The fitness is the bilevel one of the
//! text: each individual's P1 is solved on `k` labelled problems drawn from the training
//! set, `a` is the share of infeasible ones P1 finds feasible, `b` the share of feasible
//! ones it finds infeasible; minimise `a` keeping `b ≤ δ` (a penalty beyond).

use super::family::Family;
use super::{Dataset, Label};
use crate::coupled::stance::Moments;
use crate::coupled::LimbEnvelope;
use crate::PlannerError;
use worlds::SplitMix64;

/// Settings of the search.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GaSettings {
    pub population: usize,
    pub generations: usize,
    /// Labelled problems each individual is tested on per generation (K).
    pub k: usize,
    /// The most feasible problems P1 may lose, δ.
    pub delta: f64,
    /// Penalty per unit of `b` beyond δ.
    pub penalty: f64,
    /// Mutation rate at the first generation (per gene pair), falling linearly to a tenth.
    pub mutation: f64,
    pub seed: u64,
}

impl Default for GaSettings {
    fn default() -> Self {
        GaSettings { population: 16, generations: 12, k: 16, delta: 0.1, penalty: 10.0, mutation: 0.2, seed: 1 }
    }
}

/// An individual: per leg, per axis (3 arm, 3 force), `[lower, upper]`.
type Genes = Vec<[[f64; 2]; 6]>;

fn envelope(legs: &[String], g: &Genes) -> Vec<LimbEnvelope> {
    legs.iter()
        .zip(g)
        .map(|(leg, a)| LimbEnvelope { leg: leg.clone(), position: [[a[0][0], a[1][0], a[2][0]], [a[0][1], a[1][1], a[2][1]]], force: [[a[3][0], a[4][0], a[5][0]], [a[3][1], a[4][1], a[5][1]]] })
        .collect()
}

/// What the search found: the best individual's envelope and its last measured (a, b).
#[derive(Debug, Clone)]
pub struct GaResult {
    pub envelope: Vec<LimbEnvelope>,
    pub a: f64,
    pub b: f64,
    /// Per generation: the population's mean fitness and its variance (Fig 5.11).
    pub history: Vec<(f64, f64)>,
}

/// `(a, b)` of `env` on these labelled problems.
fn rates(family: &Family, data: &Dataset, env: &[LimbEnvelope], picks: &[usize]) -> Result<(f64, f64), PlannerError> {
    let (mut a, mut na, mut b, mut nb) = (0usize, 0usize, 0usize, 0usize);
    for &i in picks {
        let s = &data.samples[i];
        let p1 = family.problem(&s.down, &s.terrains).solve(&family.coupled, &Moments::Envelope(env))?.is_some();
        match s.label {
            Label::Infeasible => {
                na += 1;
                a += p1 as usize;
            }
            Label::Feasible => {
                nb += 1;
                b += !p1 as usize;
            }
            Label::Undecided => {}
        }
    }
    Ok((a as f64 / na.max(1) as f64, b as f64 / nb.max(1) as f64))
}

/// The search on `data` (its labelled problems), on `jobs` threads.
pub fn search(family: &Family, data: &Dataset, s: &GaSettings, jobs: usize) -> Result<GaResult, PlannerError> {
    let legs = &data.header.legs;
    let labelled: Vec<usize> = (0..data.samples.len()).filter(|&i| data.samples[i].label != Label::Undecided).collect();
    if labelled.is_empty() || s.population < 2 {
        return Err(PlannerError::Coupled("the genetic search needs labelled problems and a population of at least 2".into()));
    }
    // Each gene's range: the data's over both sets (arms and forces of each leg).
    let mut span = vec![[[f64::INFINITY, f64::NEG_INFINITY]; 6]; legs.len()];
    for x in &data.samples {
        for (&l, p) in x.down.iter().zip(&x.points) {
            for k in 0..6 {
                span[l][k][0] = span[l][k][0].min(p[k]);
                span[l][k][1] = span[l][k][1].max(p[k]);
            }
        }
    }
    let mut rng = SplitMix64(s.seed ^ 0x4741_0000_0000_0001);
    let random = |rng: &mut SplitMix64| -> Genes {
        span.iter()
            .map(|axes| {
                std::array::from_fn(|k| {
                    let [lo, hi] = axes[k];
                    let (u, v) = (rng.unit(), rng.unit());
                    let (a, b) = (lo + (hi - lo) * 0.5 * u.min(v), hi - (hi - lo) * 0.5 * (1.0 - u.max(v)));
                    [a, b.max(a + 1e-6)]
                })
            })
            .collect()
    };
    let mut population: Vec<Genes> = (0..s.population).map(|_| random(&mut rng)).collect();
    let mut history = Vec::new();
    let mut best: Option<(f64, Genes, f64, f64)> = None;
    for generation in 0..s.generations.max(1) {
        let picks: Vec<usize> = (0..s.k.max(1)).map(|_| labelled[(rng.next_u64() % labelled.len() as u64) as usize]).collect();
        let scores: Vec<Result<(f64, f64), PlannerError>> = {
            let next = std::sync::atomic::AtomicUsize::new(0);
            let out = std::sync::Mutex::new((0..population.len()).map(|_| None).collect::<Vec<Option<Result<(f64, f64), PlannerError>>>>());
            std::thread::scope(|scope| {
                for _ in 0..jobs.max(1) {
                    scope.spawn(|| loop {
                        let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                        let Some(g) = population.get(i) else { break };
                        let r = rates(family, data, &envelope(legs, g), &picks);
                        out.lock().expect("a worker panicked")[i] = Some(r);
                    });
                }
            });
            out.into_inner().expect("a worker panicked").into_iter().map(|r| r.expect("every individual scored")).collect()
        };
        let mut fitness = Vec::new();
        for (g, r) in population.iter().zip(scores) {
            let (a, b) = r?;
            let f = -a - s.penalty * (b - s.delta).max(0.0);
            if best.as_ref().is_none_or(|(bf, ..)| f > *bf) {
                best = Some((f, g.clone(), a, b));
            }
            fitness.push(f);
        }
        let mean = fitness.iter().sum::<f64>() / fitness.len() as f64;
        history.push((mean, fitness.iter().map(|f| (f - mean).powi(2)).sum::<f64>() / fitness.len() as f64));
        // The next generation: the best kept, the rest children of tournament winners.
        let rate = s.mutation * (1.0 - 0.9 * generation as f64 / s.generations.max(1) as f64);
        let winner = |rng: &mut SplitMix64| {
            let (i, j) = ((rng.next_u64() % fitness.len() as u64) as usize, (rng.next_u64() % fitness.len() as u64) as usize);
            if fitness[i] >= fitness[j] { i } else { j }
        };
        let elite = fitness.iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1)).map(|(i, _)| i).expect("a population");
        let mut next = vec![population[elite].clone()];
        while next.len() < population.len() {
            let (x, y) = (winner(&mut rng), winner(&mut rng));
            let mut child = population[x].clone();
            for (l, axes) in child.iter_mut().enumerate() {
                for k in 0..6 {
                    if rng.unit() < 0.5 {
                        axes[k] = population[y][l][k];
                    }
                    if rng.unit() < rate {
                        let w = 0.1 * (span[l][k][1] - span[l][k][0]);
                        let (a, b) = (axes[k][0] + w * rng.normal(), axes[k][1] + w * rng.normal());
                        axes[k] = [a.min(b), a.max(b) + 1e-6];
                    }
                }
            }
            next.push(child);
        }
        population = next;
    }
    let (_, genes, a, b) = best.expect("at least one generation");
    Ok(GaResult { envelope: envelope(legs, &genes), a, b, history })
}
