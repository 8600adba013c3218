//! Envelope learning's data and fits for a climb scenario (section 5.2.2;
//! [`planners::coupled::learning`]): the family of single-posture problems about the
//! scenario's start stance (each foot's terrain varied), Algorithm 1 over it as a batch
//! job (`chimney envelope-data`), and the envelopes fit to it by the clustering and the
//! evolutionary approach with their Table 5.2 validation (`chimney envelope-fit`).

use crate::tasks::climb::posture_problem;
use crate::{Loaded, SimError};
use planners::coupled::learning::family::{Family, FamilySettings};
use planners::coupled::learning::{Dataset, Header, Label, Sample, FORMAT};
use planners::coupled::stance::{StanceLimb, StanceProblem, Terrain};
use planners::coupled::{heuristic_envelope, CoupledSettings, LimbEnvelope};
use std::path::Path;
use worlds::Task;

/// Half-size of each foot's terrain patch about its start point, m.
pub const PATCH: f64 = 0.1;

/// The family of `base` (a climb) and the heuristic envelope of its coupled planner (the
/// "expert" baseline of Table 5.2): `down` feet down in each problem (`None`: every
/// contact but one, as each of the gait's lift instants has), the accurate
/// formulation with `cells` cells an arm axis, θ's ranges `settings`. The statics'
/// settings are the scenario's `[task.coupled]` (its defaults if it has none).
pub fn family_of(base: &Loaded, down: Option<usize>, cells: usize, settings: FamilySettings) -> Result<(Family, Vec<LimbEnvelope>), SimError> {
    let Task::Climb(task) = &base.scenario.task else {
        return Err(SimError::field(&base.scenario, "task.kind", "envelope data needs a climb scenario (its start stance is the family's)"));
    };
    let (robot, world, scenario) = (&base.robot, &base.world, &base.scenario);
    let grippers = crate::grasp::fit_grippers(robot, world)?;
    let stance = crate::stance::plan_stance(robot, world, scenario, &grippers)?;
    let (problem, ps, _, order) = posture_problem(robot, world, scenario, task, &stance, &grippers)?;
    let coupled = crate::tasks::climb::coupled::coupled_problem(robot, scenario, task, &problem, &ps, &order)?;
    let coupled_settings = coupled.as_ref().map_or_else(CoupledSettings::default, |c| c.settings.clone());
    let n = problem.start.contacts.len();
    let down = down.unwrap_or(n.saturating_sub(1).max(1));
    if down == 0 || down > n {
        return Err(SimError::field(scenario, "--down", format!("{down}: feet down in each problem, 1 to the {n} contacts")));
    }
    if cells == 0 {
        return Err(SimError::field(scenario, "--cells", "0: at least 1 cell an axis"));
    }
    settings.check().map_err(|m| SimError::field(scenario, "--family", m))?;
    let legs: Vec<String> = problem.start.contacts.iter().map(|c| robot.legs[c.leg].name.clone()).collect();
    let weight = robot.total_mass * scenario.physics.gravity;
    let heuristic = heuristic_envelope(&problem, &ps, &coupled_settings, weight, &legs);
    let limbs = problem
        .start
        .contacts
        .iter()
        .zip(&problem.nominal)
        .zip(&legs)
        .map(|((c, v), leg)| StanceLimb { leg: leg.clone(), nominal: v.coords, terrain: Terrain { point: c.point.into(), normal: c.normal.into(), mu: c.mu } })
        .collect();
    let base = StanceProblem {
        body: problem.start.body,
        limbs,
        weight,
        workspace_radius: ps.workspace_radius,
        body_travel: ps.body_step.iter().copied().fold(0.0, f64::max),
        patch: PATCH,
    };
    Ok((Family { base, settings, down, cells, coupled: coupled_settings }, heuristic))
}

/// The header of `family`'s dataset of seed `seed`.
pub fn header(family: &Family, base: &Loaded, seed: u64) -> Header {
    Header {
        format: FORMAT.into(),
        robot: base.robot.name.clone(),
        scenario: base.scenario.name.clone(),
        legs: family.base.limbs.iter().map(|l| l.leg.clone()).collect(),
        down: family.down,
        cells: family.cells,
        family: family.settings.clone(),
        seed,
    }
}

/// Writes (or completes) the dataset of `samples` problems at `out` (Algorithm 1), on
/// `jobs` threads, with progress. A problem the solver fails on (not an infeasible one:
/// a numerical failure) is labelled undecided and said on stderr.
pub fn generate(family: &Family, header: &Header, samples: usize, jobs: usize, out: &Path, progress: bool) -> Result<Dataset, String> {
    let read = |p: &Path| Dataset::read(p).map(|d| (d.header, d.samples)).map_err(|e| e.to_string());
    let solve = |index: usize| match family.solve(header.seed, index) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("problem {index}: the solver failed ({e}); labelled undecided");
            let (down, terrains) = family.theta(header.seed, index);
            Sample { index, down, terrains, label: Label::Undecided, points: Vec::new(), nodes: 0 }
        }
    };
    let samples = crate::dataset_job::generate(out, header, samples, jobs, progress, "problems", read, solve)?;
    Ok(Dataset { path: out.to_path_buf(), header: header.clone(), samples })
}

/// How many problems of each label.
pub fn counts(data: &Dataset) -> [usize; 3] {
    [Label::Feasible, Label::Infeasible, Label::Undecided].map(|l| data.samples.iter().filter(|s| s.label == l).count())
}
