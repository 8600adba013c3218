//! A sweep in the viewer (`chimney batch --rerun`): the feasible-region map of Fig 5.7,
//! each point at its two swept values (the first two parameters, α and μ when swept)
//! and coloured by its outcome, one entity per outcome so each can be hidden; a point's
//! values, outcome and reason are its label, shown in the selection panel.

use super::layout::{self, Node};
use super::Sink;
use crate::batch::{PointOutcome, PointResult};
use crate::SimError;
use std::collections::BTreeMap;

/// Side of the drawn map, in the 2D view's units.
const SIDE: f32 = 100.0;

fn kebab(o: PointOutcome) -> String {
    serde_json::to_value(o).ok().and_then(|v| v.as_str().map(str::to_owned)).unwrap_or_else(|| format!("{o:?}"))
}

/// Logs `results` of `sweep` to `sink`.
pub fn record(sink: &Sink, sweep: &worlds::Sweep, results: &[PointResult]) -> Result<(), SimError> {
    let err = |e: rerun::RecordingStreamError| SimError::Stance { path: sweep.path.clone(), field: "--rerun".into(), message: e.to_string() };
    let mut properties = vec![("sweep", sweep.name.clone()), ("sweep_file", sweep.path.display().to_string()), ("mode", format!("{:?}", sweep.mode)), ("points", results.len().to_string())];
    properties.extend(super::build_properties());
    let rec = sink.open(&format!("chimney-sweep-{}", sweep.name), &format!("sweep {}", sweep.name), &properties).map_err(err)?;
    let Some(((xn, xs), (yn, ys))) = crate::plot::axes(results) else {
        return rec.flush_blocking().map_err(|e| err_flush(sweep, e));
    };
    let span = |v: &[f64]| (v[0], (v[v.len() - 1] - v[0]).max(1e-12));
    let ((x0, xw), (y0, yw)) = (span(&xs), span(&ys));
    // The 2D view's y axis points down: μ grows upward.
    let at = |x: f64, y: f64| [((x - x0) / xw) as f32 * SIDE, SIDE - ((y - y0) / yw) as f32 * SIDE];
    let mut by_outcome: BTreeMap<PointOutcome, (Vec<[f32; 2]>, Vec<String>)> = BTreeMap::new();
    for r in results {
        let (Some(&x), y) = (r.params.get(&xn), r.params.get(&yn).copied().unwrap_or(y0)) else { continue };
        let e = by_outcome.entry(r.outcome).or_default();
        e.0.push(at(x, y));
        let values: Vec<String> = r.params.iter().map(|(k, v)| format!("{k} = {v}")).collect();
        e.1.push(format!("#{} {}: {} ({})", r.index, values.join(", "), kebab(r.outcome), r.reason));
    }
    let cell = 0.45 * SIDE / (xs.len().max(ys.len()) as f32).max(1.0);
    let log = |path: String, a: &dyn rerun::AsComponents| rec.log_static(path, a).map_err(err);
    for (o, (points, labels)) in by_outcome {
        log(format!("/sweep/points/{}", kebab(o)), &rerun::Points2D::new(points).with_radii([cell.min(3.0)]).with_colors([layout::outcome_color(o)]).with_labels(labels).with_show_labels(false))?;
    }
    // Axes, their ends labelled with their values, and a legend.
    let axis = rerun::LineStrips2D::new([vec![[0.0, SIDE + 4.0], [SIDE, SIDE + 4.0]], vec![[-4.0, SIDE], [-4.0, 0.0]]]).with_colors([layout::REFERENCE]);
    log("/sweep/axes".into(), &axis)?;
    let ticks = [
        ([0.0, SIDE + 8.0], format!("{xn} = {}", xs[0])),
        ([SIDE, SIDE + 8.0], format!("{}", xs[xs.len() - 1])),
        ([-10.0, SIDE], format!("{yn} = {}", ys[0])),
        ([-10.0, 0.0], format!("{}", ys[ys.len() - 1])),
    ];
    let (pos, text): (Vec<[f32; 2]>, Vec<String>) = ticks.into_iter().unzip();
    log("/sweep/axes/ticks".into(), &rerun::Points2D::new(pos).with_radii([0.5]).with_colors([layout::REFERENCE]).with_labels(text))?;
    let legend: Vec<PointOutcome> = [PointOutcome::Feasible, PointOutcome::InfeasibleForce, PointOutcome::InfeasibleKinematics, PointOutcome::Success, PointOutcome::Failure, PointOutcome::Error].into();
    log(
        "/sweep/legend".into(),
        &rerun::Points2D::new(legend.iter().enumerate().map(|(k, _)| [SIDE + 25.0, 10.0 * k as f32]))
            .with_radii([2.0])
            .with_colors(legend.iter().map(|&o| layout::outcome_color(o)))
            .with_labels(legend.iter().map(|&o| kebab(o))),
    )?;
    layout::send(&rec, super::APP_ID, Node::spatial2d(&format!("{}: {xn} × {yn}", sweep.name), "/sweep"), None).map_err(err)?;
    rec.flush_blocking().map_err(|e| err_flush(sweep, e))
}

fn err_flush(sweep: &worlds::Sweep, e: impl std::fmt::Display) -> SimError {
    SimError::Stance { path: sweep.path.clone(), field: "--rerun".into(), message: e.to_string() }
}
