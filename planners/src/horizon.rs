//! Long climbs planned in segments (a receding horizon over rounds).
//!
//! The posture program of section 5.1.3 grows with its rounds: each round adds every
//! foot's region choices, and the branch-and-bound's tree grows with their product. The
//! dissertation plans 8 rounds; a 1 m climb of SCALER on a ladder of holds 8 cm apart
//! needs 13, whose program (about 6,000 variables, 700 binaries) does not close in ten
//! minutes here. Planned as successive programs of `segment_rounds` rounds, each from
//! the posture the one before ends in, toward the point of the straight path from the
//! start to the goal that its last round is due at (its share of the climb), every
//! segment is small and proven optimal; the whole plan is optimal per segment, not over
//! the whole climb (it cannot trade a later segment's cost against an earlier one's),
//! which the plan reports ([`PosturePlan::segments`]).

use crate::posture::{PlannedRound, PosturePlan, PostureProblem, PostureSettings};
use crate::PlannerError;
use nalgebra::{Isometry3, Translation3};

/// The plan of `problem` in programs of `segment` rounds (the last one shorter if
/// `settings.rounds` is not a multiple), with every segment's branch-and-bound as
/// `settings` says; `solve` solves one segment's problem (the exact search, or learned
/// strategies). The result is one plan of `settings.rounds` rounds: its rotations turn
/// from the first start's orientation, its solution sums the segments' objectives,
/// bounds, nodes and times, its gap is the largest of theirs and it is proven when each
/// segment is.
pub fn solve_in_segments(
    problem: &PostureProblem,
    settings: &PostureSettings,
    segment: usize,
    mut solve: impl FnMut(&PostureProblem, &PostureSettings) -> Result<PosturePlan, PlannerError>,
) -> Result<PosturePlan, PlannerError> {
    assert!(segment >= 1, "a segment has at least one round");
    let total = settings.rounds;
    let (start, goal) = (problem.start.body, problem.goal_body);
    let mut sub = problem.clone();
    let mut whole: Option<PosturePlan> = None;
    let mut done = 0;
    while done < total {
        let rounds = segment.min(total - done);
        // The turn so far counts against the largest turn (|Θ_s + Θ| ≤ Θ_max, kept by
        // |Θ| ≤ Θ_max − |Θ_s|: conservative, exact in the linearised turns).
        let turned = whole.as_ref().map_or([0.0; 3], |w| w.rounds[done].rotation);
        let rotation_max = std::array::from_fn(|k| (settings.rotation_max[k] - turned[k].abs()).max(0.0));
        let s = PostureSettings { rounds, rotation_max, ..*settings };
        sub.goal_body = along(&start, &goal, (done + rounds) as f64 / total as f64);
        let part = solve(&sub, &s).map_err(|e| PlannerError::Segment { first: done + 1, last: done + rounds, source: Box::new(e) })?;
        let w = match whole {
            None => part,
            Some(w) => append(w, part),
        };
        done += rounds;
        sub.start = w.posture(done);
        whole = Some(w);
    }
    let mut plan = whole.expect("at least one round");
    plan.segments = total.div_ceil(segment);
    Ok(plan)
}

/// The pose a fraction `t` of the way from `a` to `b` (straight, the turn slerped).
fn along(a: &Isometry3<f64>, b: &Isometry3<f64>, t: f64) -> Isometry3<f64> {
    let p = a.translation.vector.lerp(&b.translation.vector, t);
    Isometry3::from_parts(Translation3::from(p), a.rotation.slerp(&b.rotation, t))
}

/// `next` (planned from `plan`'s last posture) appended to `plan`: its rounds' turns
/// added to the turn it starts from (the planner's linearised turns compose by adding,
/// eq 5.5: the rotation steps and bounds hold exactly in the whole plan; the exact
/// rotations differ from the segment's by second order, 1e-4 rad at 0.01 and 0.03 rad),
/// its solution added in.
fn append(mut plan: PosturePlan, next: PosturePlan) -> PosturePlan {
    let turned = plan.rounds.last().expect("a plan has its start").rotation;
    for r in next.rounds.into_iter().skip(1) {
        let rotation = std::array::from_fn(|k| turned[k] + r.rotation[k]);
        plan.rounds.push(PlannedRound { rotation, ..r });
    }
    let (a, b) = (&mut plan.solution, &next.solution);
    a.objective += b.objective;
    a.bound += b.bound;
    a.gap = a.gap.max(b.gap);
    a.nodes += b.nodes;
    a.iterations += b.iterations;
    a.proven &= b.proven;
    a.lost += b.lost;
    a.time += b.time;
    a.x.clear();
    plan.variables += next.variables;
    plan.binaries += next.binaries;
    plan.constraints += next.constraints;
    plan
}
