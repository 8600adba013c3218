//! The coupled planner's fallback when P2 cannot project P1's solution: problem P itself
//! by sequential convex programming from P1's solution (section 5.2.2 falls back to an
//! accurate formulation; this is ours).

use super::{CoupledPlan, CoupledProblem, CoupledSettings, Instant, InstantForces, Statics};
use crate::mip::{self, BranchSettings};
use crate::posture::{Layout, PosturePlan, PostureSettings};
use crate::torque_map::TorqueMap;
use crate::PlannerError;
use nalgebra::Vector3;
use robots::RobotModel;

/// The refinement stops when no toe moved more than this between two solves, m.
pub const REFINE_TOLERANCE: f64 = 1e-3;
/// And after this many solves at most.
pub const REFINE_SOLVES: usize = 8;

/// The program's variable values of `plan`'s body and feet (the rest zero), to evaluate
/// expressions of `lay` on it.
fn plan_values(plan: &PosturePlan, lay: &Layout) -> Vec<f64> {
    let n = lay.body.iter().flatten().chain(lay.feet.iter().flatten().flatten()).copied().max().map_or(0, |m| m + 1);
    let mut x = vec![0.0; n];
    for (j, r) in plan.rounds.iter().enumerate().skip(1) {
        for k in 0..3 {
            x[lay.body[j - 1][k]] = r.body_position[k];
            for (i, f) in r.feet.iter().enumerate() {
                x[lay.feet[j][i][k]] = f[k];
            }
        }
    }
    x
}

/// A contact's reference at one instant: its arm and force (body frame) and its leg's
/// torque map there.
pub(super) struct Reference {
    pub(super) arm: Vector3<f64>,
    pub(super) force: Vector3<f64>,
    pub(super) torque: Option<TorqueMap>,
}

impl CoupledProblem {
    /// The fallback when P2 fails to project (section 5.2.2 falls back to an accurate
    /// formulation): P itself by sequential convex programming. Its bilinear moments are
    /// linearised about a reference, `p × f ≈ p̄ × f + p × f̄ − p̄ × f̄`, with each leg's
    /// torque limits at the reference's own posture (not the start's), starting from
    /// `from` (P1's positions and forces); the first solve is P's mixed-integer program
    /// (a foothold P1 chose where no forces balance may move to another region), the
    /// next keep its regions and solve again about each solution until the toes move less
    /// than [`REFINE_TOLERANCE`]: there the moments are exact (the residual is reported).
    pub fn refine(&self, robot: &RobotModel, ps: &PostureSettings, s: &CoupledSettings, from: &CoupledPlan, g: f64) -> Result<CoupledPlan, PlannerError> {
        self.check(s)?;
        let instants = self.instants(ps.rounds, s.instants);
        let mut plan = from.plan.clone();
        let mut forces = from.body_forces();
        let mut solves = 0;
        let mut moved = f64::INFINITY;
        while solves < REFINE_SOLVES && moved >= REFINE_TOLERANCE {
            let refs = self.references(robot, &plan, &forces, &instants, g);
            let (mut p, lay) = self.posture.build(ps)?;
            self.slick(&mut p, &lay, s)?;
            if solves > 0 {
                self.posture.fix_strategy(&mut p, &lay, ps, &plan.strategy())?;
            }
            let vars = self.statics(&mut p, &lay, ps, s, &Statics::Linearized(&refs));
            let branch = BranchSettings { gap: s.gap, max_nodes: if solves == 0 { s.max_nodes } else { 1 }, ..BranchSettings::default() };
            let sol = match mip::solve(&p, &branch) {
                Ok(sol) => sol,
                Err(PlannerError::ProgramInfeasible) => {
                    return Err(PlannerError::Projection(format!(
                        "the refinement of P (moments linearised about {}) has no solution at solve {}",
                        if solves == 0 { "P1's plan" } else { "the last solve's" },
                        solves + 1
                    )))
                }
                Err(e) => return Err(PlannerError::PosturePlan(Box::new(e))),
            };
            let x = &sol.x;
            forces = vars.f.iter().map(|row| row.iter().map(|fv| fv.map_or(Vector3::zeros(), |v| Vector3::new(x[v[0]], x[v[1]], x[v[2]]))).collect()).collect();
            let next = self.posture.plan_of(ps, &p, &lay, sol);
            moved = next.rounds.iter().zip(&plan.rounds).flat_map(|(a, b)| a.feet.iter().zip(&b.feet).map(|(p, q)| (Vector3::from(*p) - Vector3::from(*q)).norm())).fold(0.0, f64::max);
            if solves == 0 {
                moved = f64::INFINITY; // a fixed point is of the regions' last program
            }
            plan = next;
            solves += 1;
        }
        let (_, lay) = self.posture.build(ps)?;
        let x = plan_values(&plan, &lay);
        let residual = self.residual(&lay, &x, &instants, &forces);
        let r0 = self.r0();
        Ok(CoupledPlan {
            forces: instants.iter().zip(&forces).map(|(inst, row)| InstantForces { instant: inst.clone(), forces: row.iter().map(|f| (r0 * f).into()).collect() }).collect(),
            plan,
            projected_residual: residual,
            refinements: solves,
            ..from.clone()
        })
    }

    /// Each instant's reference per contact: its arm and force in `plan` and `forces`, and
    /// its leg's torque map at that posture.
    fn references(&self, robot: &RobotModel, plan: &PosturePlan, forces: &[Vec<Vector3<f64>>], instants: &[Instant], g: f64) -> Vec<Vec<Reference>> {
        let r0t = self.posture.start.body.rotation.inverse();
        instants
            .iter()
            .zip(forces)
            .map(|(inst, row)| {
                let (a, b) = (crate::posture::body_pose(&plan.rounds[inst.round - 1], &plan.start_rotation), crate::posture::body_pose(&plan.rounds[inst.round], &plan.start_rotation));
                let body = nalgebra::Isometry3::from_parts(a.translation.vector.lerp(&b.translation.vector, inst.sigma).into(), a.rotation.slerp(&b.rotation, inst.sigma));
                (0..self.order.len())
                    .map(|i| {
                        let r = &plan.rounds[inst.at[i]];
                        let foot = nalgebra::Point3::from(r.feet[i]);
                        let toward = -plan.region_data[r.regions[i]].normal;
                        let leg = self.posture.start.contacts[i].leg;
                        Reference { arm: r0t * (foot.coords - body.translation.vector), force: row[i], torque: TorqueMap::at(robot, leg, &body, &foot, &toward, g) }
                    })
                    .collect()
            })
            .collect()
    }
}
