//! Envelope learning (dissertation section 5.2.2): the McCormick boxes of the coupled
//! planner's P1 fit to data of solved single-posture problems ([`super::stance`]), so
//! that P1 is feasible where P is and infeasible where P is not (the theorem's conditions
//! 1 and 2), tighter than the heuristic boxes.
//!
//! - [`family`]: the terrains θ ~ G(θ) (each foot's plane tilted within a cone, moved
//!   along its normal, its μ drawn from a range) and Algorithm 1's solve of each.
//! - A dataset ([`Dataset`]): JSON lines, a header and then one problem a line: its θ,
//!   its label (feasible, infeasible, undecided) and its (p, f) per foot down: P's
//!   solution for the feasible set S, P̄'s (the moments dropped) for the infeasible set S̄.
//!   `chimney envelope-data` makes one (parallel, with progress, resumable).
//! - [`cluster`]: Algorithm 2 (the clustering approach), [`mixture`]: with n clusters
//!   (a multi-mode envelope: ground and wall), [`ga`]: the evolutionary one.
//! - [`validate`]: the columns of Table 5.2 on held-back labelled data.

pub mod cluster;
pub mod family;
pub mod ga;
pub mod mixture;
pub mod validate;

use super::stance::Terrain;
use std::path::{Path, PathBuf};

pub const FORMAT: &str = "chimney-envelope-data/1";

/// The first line of a dataset: which problems it holds.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Header {
    /// [`FORMAT`].
    pub format: String,
    pub robot: String,
    /// The scenario whose start stance the terrains vary.
    pub scenario: String,
    /// The contact legs, in the scenario's order (a sample's `down` indexes them).
    pub legs: Vec<String>,
    /// Feet down in each problem.
    pub down: usize,
    /// Cells per arm axis of the accurate formulation.
    pub cells: usize,
    pub family: family::FamilySettings,
    pub seed: u64,
}

/// What the accurate formulation decided of a problem.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Label {
    Feasible,
    Infeasible,
    /// The grid had a solution and no exact one was found near it.
    Undecided,
}

/// One problem.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sample {
    pub index: usize,
    /// The feet down, as indices into the header's legs.
    pub down: Vec<usize>,
    /// Per foot down, its terrain.
    pub terrains: Vec<Terrain>,
    pub label: Label,
    /// Per foot down: its arm (m) and force (N) in the start's body frame, `[px, py, pz,
    /// fx, fy, fz]`: P's solution (feasible) or P̄'s (infeasible; empty if P̄ has none).
    pub points: Vec<[f64; 6]>,
    /// Branch-and-bound nodes of the accurate formulation.
    pub nodes: usize,
}

pub use crate::jsonl::DatasetError;

#[derive(Debug, Clone, PartialEq)]
pub struct Dataset {
    pub path: PathBuf,
    pub header: Header,
    pub samples: Vec<Sample>,
}

impl Dataset {
    /// Reads a dataset, each sample checked against the header: its feet among the legs,
    /// a terrain and (if any) a point per foot, every number finite, normals of unit length.
    pub fn read(path: &Path) -> Result<Dataset, DatasetError> {
        let header_ok = |h: &Header| if h.format == FORMAT { Ok(()) } else { Err(format!("format `{}`, expected `{FORMAT}`", h.format)) };
        let (header, samples) = crate::jsonl::read(path, "an envelope dataset", header_ok, check_sample)?;
        Ok(Dataset { path: path.to_path_buf(), header, samples })
    }

    /// That it is of `robot`'s contact legs `legs`, and holds both feasible and
    /// infeasible problems (a fit needs both sets).
    pub fn check_fits(&self, robot: &str, legs: &[String]) -> Result<(), DatasetError> {
        let bad = |line: usize, message: String| DatasetError { path: self.path.clone(), line, message };
        if self.header.robot != robot {
            return Err(bad(1, format!("robot: a dataset of `{}`, not `{robot}`", self.header.robot)));
        }
        if self.header.legs != legs {
            return Err(bad(1, format!("legs: {:?}; this scenario's contact legs are {legs:?}", self.header.legs)));
        }
        for label in [Label::Feasible, Label::Infeasible] {
            if !self.samples.iter().any(|s| s.label == label && !s.points.is_empty()) {
                return Err(bad(0, format!("no {label:?} problem with a point: a fit needs both sets (more --samples, or a wider family)").to_lowercase()));
            }
        }
        Ok(())
    }

    /// Datasets of one robot, its legs and feet down (e.g. a ground stance's and a wall
    /// stance's) as one: the first's header, naming each's scenario.
    pub fn combined(sets: &[Dataset]) -> Result<Dataset, DatasetError> {
        let Some(first) = sets.first() else { return Err(DatasetError { path: PathBuf::new(), line: 0, message: "no dataset".into() }) };
        let mut out = first.clone();
        for d in &sets[1..] {
            let h = &d.header;
            if (&h.robot, &h.legs, h.down) != (&first.header.robot, &first.header.legs, first.header.down) {
                return Err(DatasetError {
                    path: d.path.clone(),
                    line: 1,
                    message: format!("robot `{}`, legs {:?}, {} feet down; {} has `{}`, {:?}, {}: the data to combine must share them", h.robot, h.legs, h.down, first.path.display(), first.header.robot, first.header.legs, first.header.down),
                });
            }
            out.header.scenario = format!("{} + {}", out.header.scenario, h.scenario);
            out.samples.extend(d.samples.iter().cloned());
        }
        Ok(out)
    }

    /// Per leg of the header, the points of its foot over the samples labelled `label`.
    pub fn points(&self, label: Label) -> Vec<Vec<[f64; 6]>> {
        let mut out = vec![Vec::new(); self.header.legs.len()];
        for s in self.samples.iter().filter(|s| s.label == label) {
            for (&leg, p) in s.down.iter().zip(&s.points) {
                out[leg].push(*p);
            }
        }
        out
    }
}

fn check_sample(h: &Header, s: &Sample) -> Result<(), String> {
    if s.down.len() != h.down || s.terrains.len() != h.down {
        return Err(format!("{} feet down and {} terrains; the header says {} feet down", s.down.len(), s.terrains.len(), h.down));
    }
    if let Some(&l) = s.down.iter().find(|&&l| l >= h.legs.len()) {
        return Err(format!("down: leg {l} of {} legs", h.legs.len()));
    }
    if !s.points.is_empty() && s.points.len() != h.down {
        return Err(format!("{} points for {} feet down", s.points.len(), h.down));
    }
    for (k, t) in s.terrains.iter().enumerate() {
        let n = nalgebra::Vector3::from(t.normal);
        if !(t.point.iter().chain(&t.normal).all(|v| v.is_finite()) && t.mu.is_finite() && t.mu >= 0.0) {
            return Err(format!("terrains.{k}: not finite (or μ below 0): {t:?}"));
        }
        if (n.norm() - 1.0).abs() > 1e-6 {
            return Err(format!("terrains.{k}.normal: length {}, not a unit vector", n.norm()));
        }
    }
    if let Some(k) = s.points.iter().position(|p| p.iter().any(|v| !v.is_finite())) {
        return Err(format!("points.{k}: not a finite number: {:?}", s.points[k]));
    }
    Ok(())
}
