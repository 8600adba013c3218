//! The force planner of dissertation section 5.1.4: how hard each foot pushes, as a
//! second-order cone program solved with Clarabel.
//!
//! ```text
//! minimize    S_τ_inv − w Σ nᵢᵀfᵢ
//! subject to  A δCM − Σ [Kᵢ; PᵢKᵢ] δᵢ = [F_tot; M_tot] + Σ [fᵢ⁰; Pᵢfᵢ⁰]      (eq 4.17)
//!             fᵢ = fᵢ⁰ + Kᵢ(δᵢ − [I Pᵢᵀ] δCM)                                  (eq 4.14)
//!             τᵢ = Jᵢᵀ fᵢ + τ_g,ᵢ                                               (eq 4.3)
//!             0 ≤ S_τ_inv ≤ 1,  |τᵢ| ≤ S_τ_inv τ_max
//!             nᵢᵀfᵢ ≥ 0,  ‖fᵢ − (nᵢᵀfᵢ)nᵢ‖ ≤ (μᵢ/S_μ) nᵢᵀfᵢ
//! ```
//!
//! Decision variables δCM (6), fᵢ, δᵢ = δᵢ_wall, τᵢ (3 each per contact), S_τ_inv.
//! `τ_g,ᵢ` is the torque of leg i's own weight (zero for the dissertation's massless
//! legs): with it, planned and simulated peak joint torques agree within 1 %.
//! The dissertation linearizes once at the commanded posture (fᵢ⁰ = the legs' own
//! weight, δᵢ the whole wall deflection). A braced SiLVIA's body rises 2.5 cm under its
//! push, which moves the legs enough to put that plan 8-15 % off the forces it gets, so
//! we re-linearize: each further solve is the same program about the body pose and foot
//! commands the previous one predicted (fᵢ⁰ the exact leg forces there, δᵢ a change of
//! command), a sequential convex program. `relinearizations = 0` is the dissertation's.

use crate::contact::{deflect, Posture, PostureError, PostureModel};
use crate::compliance::{cross_matrix, whole_body_stiffness};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use nalgebra::{Isometry3, Point3, Vector3, Vector6};
use robots::RobotModel;

/// Settings of the force planner.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForceSettings {
    /// Friction safety factor: cones shrunk to μ/S_μ (dissertation: 1.8).
    pub s_mu: f64,
    /// Weight `w` of the total normal force in the objective, 1/N.
    pub weight: f64,
    /// Further solves about the predicted deflected posture (0 = one solve).
    pub relinearizations: usize,
    /// Gravity, m/s².
    pub gravity: f64,
}

impl Default for ForceSettings {
    fn default() -> Self {
        ForceSettings { s_mu: 1.8, weight: 1e-3, relinearizations: 2, gravity: 9.81 }
    }
}

/// Which constraint family makes a posture infeasible.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ConstraintFamily {
    /// No push holds the robot within the joints' torque limits.
    Torque,
    /// The friction cones (shrunk by S_μ) cannot carry the load.
    Friction,
    /// Each alone could be met, not both.
    TorqueAndFriction,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ForcePlanError {
    #[error("force plan infeasible ({family:?}): {message}")]
    Infeasible { family: ConstraintFamily, message: String },
    #[error(transparent)]
    Posture(#[from] PostureError),
    #[error("the solver stopped with status {0}")]
    Solver(String),
}

/// A force plan for one posture.
#[derive(Debug, Clone, PartialEq)]
pub struct ForcePlan {
    /// Legs in contact, in the posture's order.
    pub legs: Vec<usize>,
    /// The wall's force on each foot, N (world frame).
    pub forces: Vec<Vector3<f64>>,
    /// Joint torques `τᵢ = Jᵢᵀfᵢ + τ_g,ᵢ`, N·m (the servos deliver minus these).
    pub torques: Vec<Vector3<f64>>,
    /// Commanded contact points in the body frame: what the stance controller sends
    /// (through inverse kinematics) so that compliance produces `forces`.
    pub commanded: Vec<Point3<f64>>,
    /// Commanded deflection of each foot into its wall, world frame, m: the commanded
    /// point (with the body at the posture's pose) minus the contact point.
    pub deflections: Vec<Vector3<f64>>,
    /// Where the body settles, and its deflection from the posture's pose `[δd, δθ]`.
    pub body: Isometry3<f64>,
    pub body_deflection: Vector6<f64>,
    /// Safety factors the solution achieves: `min τ_max/|τ|` and `min μ nᵀf / |f_t|`.
    pub s_tau: f64,
    pub s_mu: f64,
    /// Clarabel solves, their total interior-point iterations, and total solve time, s.
    pub solves: usize,
    pub solver_iterations: u32,
    pub solve_time: f64,
}

/// Which constraint families a solve includes.
#[derive(Debug, Clone, Copy)]
struct Families {
    torque: bool,
    friction: bool,
}

/// The SOCP about one linearization point.
struct Program {
    n: usize,
    p: CscMatrix<f64>,
    q: Vec<f64>,
    a: CscMatrix<f64>,
    b: Vec<f64>,
    cones: Vec<SupportedConeT<f64>>,
}

// Variable layout.
fn v_delta(i: usize) -> usize {
    i
}
fn v_force(c: usize, k: usize) -> usize {
    6 + 3 * c + k
}
fn v_wall(n: usize, c: usize, k: usize) -> usize {
    6 + 3 * n + 3 * c + k
}
fn v_torque(n: usize, c: usize, k: usize) -> usize {
    6 + 6 * n + 3 * c + k
}
fn v_s(n: usize) -> usize {
    6 + 9 * n
}

struct Rows {
    i: Vec<usize>,
    j: Vec<usize>,
    v: Vec<f64>,
    b: Vec<f64>,
}

impl Rows {
    fn row(&mut self, entries: &[(usize, f64)], rhs: f64) {
        let r = self.b.len();
        for &(j, v) in entries {
            if v != 0.0 {
                self.i.push(r);
                self.j.push(j);
                self.v.push(v);
            }
        }
        self.b.push(rhs);
    }
}

fn build(posture: &Posture, model: &PostureModel, f0: &[Vector3<f64>], settings: &ForceSettings, fam: Families) -> Program {
    let n = posture.contacts.len();
    let nv = v_s(n) + 1;
    let mut rows = Rows { i: vec![], j: vec![], v: vec![], b: vec![] };
    let mut cones = Vec::new();
    let a_body = whole_body_stiffness(&model.feet);
    let ps: Vec<_> = model.feet.iter().map(|f| cross_matrix(&f.position)).collect();

    // Eq 4.17: A δCM − Σ [K; PK] δ = load + Σ [f⁰; P f⁰].
    let mut rhs = model.load;
    for (c, f) in f0.iter().enumerate() {
        let pf = ps[c] * f;
        rhs += Vector6::new(f.x, f.y, f.z, pf.x, pf.y, pf.z);
    }
    for r in 0..6 {
        let mut e: Vec<(usize, f64)> = (0..6).map(|k| (v_delta(k), a_body[(r, k)])).collect();
        for c in 0..n {
            let k = model.feet[c].stiffness;
            let blk = if r < 3 { k } else { ps[c] * k };
            for col in 0..3 {
                e.push((v_wall(n, c, col), -blk[(r % 3, col)]));
            }
        }
        rows.row(&e, rhs[r]);
    }
    // Eq 4.14: f − K δ + K [I Pᵀ] δCM = f⁰.
    for c in 0..n {
        let foot = &model.feet[c];
        let kr = foot.stiffness * foot.rigid_map();
        for r in 0..3 {
            let mut e = vec![(v_force(c, r), 1.0)];
            for col in 0..3 {
                e.push((v_wall(n, c, col), -foot.stiffness[(r, col)]));
            }
            for k in 0..6 {
                e.push((v_delta(k), kr[(r, k)]));
            }
            rows.row(&e, f0[c][r]);
        }
    }
    // Eq 4.3 with the leg's weight: τ − Jᵀ f = τ_g.
    for c in 0..n {
        let jt = model.jacobians[c].transpose();
        for r in 0..3 {
            let mut e = vec![(v_torque(n, c, r), 1.0)];
            for col in 0..3 {
                e.push((v_force(c, col), -jt[(r, col)]));
            }
            rows.row(&e, model.gravity_torques[c][r]);
        }
    }
    cones.push(SupportedConeT::ZeroConeT(rows.b.len()));

    let nonneg_start = rows.b.len();
    let s = v_s(n);
    rows.row(&[(s, -1.0)], 0.0); // S_τ_inv ≥ 0
    if fam.torque {
        rows.row(&[(s, 1.0)], 1.0); // S_τ_inv ≤ 1
        for c in 0..n {
            for k in 0..3 {
                let tmax = model.torque_max[c][k];
                rows.row(&[(v_torque(n, c, k), 1.0), (s, -tmax)], 0.0);
                rows.row(&[(v_torque(n, c, k), -1.0), (s, -tmax)], 0.0);
            }
        }
    }
    for (c, contact) in posture.contacts.iter().enumerate() {
        let nrm = contact.normal;
        rows.row(&(0..3).map(|k| (v_force(c, k), -nrm[k])).collect::<Vec<_>>(), 0.0); // nᵀf ≥ 0
    }
    cones.push(SupportedConeT::NonnegativeConeT(rows.b.len() - nonneg_start));

    if fam.friction {
        for (c, contact) in posture.contacts.iter().enumerate() {
            let nrm = contact.normal;
            let t1 = nrm.cross(&if nrm.x.abs() < 0.9 { Vector3::x() } else { Vector3::y() }).normalize();
            let t2 = nrm.cross(&t1);
            let scale = contact.mu / settings.s_mu;
            rows.row(&(0..3).map(|k| (v_force(c, k), -scale * nrm[k])).collect::<Vec<_>>(), 0.0);
            rows.row(&(0..3).map(|k| (v_force(c, k), -t1[k])).collect::<Vec<_>>(), 0.0);
            rows.row(&(0..3).map(|k| (v_force(c, k), -t2[k])).collect::<Vec<_>>(), 0.0);
            cones.push(SupportedConeT::SecondOrderConeT(3));
        }
    }

    let mut q = vec![0.0; nv];
    q[s] = 1.0;
    for (c, contact) in posture.contacts.iter().enumerate() {
        for k in 0..3 {
            q[v_force(c, k)] = -settings.weight * contact.normal[k];
        }
    }
    let m = rows.b.len();
    Program {
        n,
        p: CscMatrix::zeros((nv, nv)),
        q,
        a: CscMatrix::new_from_triplets(m, nv, rows.i, rows.j, rows.v),
        b: rows.b,
        cones,
    }
}

struct Solved {
    x: Vec<f64>,
    iterations: u32,
    time: f64,
}

fn solve(prog: &Program) -> Result<Solved, SolverStatus> {
    let settings = DefaultSettings { verbose: false, ..DefaultSettings::default() };
    let mut solver = DefaultSolver::new(&prog.p, &prog.q, &prog.a, &prog.b, &prog.cones, settings)
        .map_err(|_| SolverStatus::NumericalError)?;
    solver.solve();
    match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {
            Ok(Solved { x: solver.solution.x.clone(), iterations: solver.solution.iterations, time: solver.solution.solve_time })
        }
        other => Err(other),
    }
}

fn infeasible(status: SolverStatus) -> bool {
    matches!(status, SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible)
}

/// Plans the contact forces of `posture` (all its contacts hold).
pub fn plan_forces(robot: &RobotModel, posture: &Posture, settings: &ForceSettings) -> Result<ForcePlan, ForcePlanError> {
    let g = settings.gravity;
    let nominal = posture.body;
    let inv = nominal.inverse();
    // Linearization point: feet commanded at their contact points, body at its pose.
    let mut commanded: Vec<Point3<f64>> = posture.contacts.iter().map(|c| inv * c.point).collect();
    let mut current = posture.clone();
    let (mut solves, mut iterations, mut time) = (0, 0, 0.0);
    let all = Families { torque: true, friction: true };
    for round in 0..=settings.relinearizations {
        let model = current.model(robot, g)?;
        let f0 = current.foot_forces(robot, &model, &commanded, g)?;
        let prog = build(&current, &model, &f0, settings, all);
        let sol = match solve(&prog) {
            Ok(s) => s,
            Err(status) if infeasible(status) => return Err(diagnose(&current, &model, &f0, settings)),
            Err(status) => return Err(ForcePlanError::Solver(format!("{status:?}"))),
        };
        solves += 1;
        iterations += sol.iterations;
        time += sol.time;
        let n = prog.n;
        let x = &sol.x;
        let delta = Vector6::from_fn(|i, _| x[v_delta(i)]);
        let rot = current.body.rotation;
        // A change of wall deflection δ is the command moved by −δ (world), in the body frame.
        for (c, cmd) in commanded.iter_mut().enumerate() {
            let dw = Vector3::new(x[v_wall(n, c, 0)], x[v_wall(n, c, 1)], x[v_wall(n, c, 2)]);
            *cmd -= rot.inverse() * dw;
        }
        let body = deflect(&current.body, &delta);
        let done = round == settings.relinearizations;
        if done {
            let forces: Vec<Vector3<f64>> = (0..n).map(|c| Vector3::new(x[v_force(c, 0)], x[v_force(c, 1)], x[v_force(c, 2)])).collect();
            let torques: Vec<Vector3<f64>> = (0..n).map(|c| Vector3::new(x[v_torque(n, c, 0)], x[v_torque(n, c, 1)], x[v_torque(n, c, 2)])).collect();
            let s_tau = torques
                .iter()
                .zip(&model.torque_max)
                .flat_map(|(t, m)| (0..3).map(move |k| m[k] / t[k].abs()))
                .fold(f64::INFINITY, f64::min);
            let s_mu = posture
                .contacts
                .iter()
                .zip(&forces)
                .map(|(c, f)| {
                    let fn_ = f.dot(&c.normal);
                    let ft = (f - c.normal * fn_).norm();
                    c.mu * fn_ / ft
                })
                .fold(f64::INFINITY, f64::min);
            let deflections = posture.contacts.iter().zip(&commanded).map(|(c, cmd)| nominal * cmd - c.point).collect();
            let d = body.translation.vector - nominal.translation.vector;
            let w = (body.rotation * nominal.rotation.inverse()).scaled_axis();
            return Ok(ForcePlan {
                legs: posture.contacts.iter().map(|c| c.leg).collect(),
                forces,
                torques,
                commanded,
                deflections,
                body,
                body_deflection: Vector6::new(d.x, d.y, d.z, w.x, w.y, w.z),
                s_tau,
                s_mu,
                solves,
                solver_iterations: iterations,
                solve_time: time,
            });
        }
        current = current.with_body(body);
    }
    unreachable!("the loop returns on its last round")
}

/// Which family an infeasible program fails on: re-solve without the friction cones,
/// then without the torque limits.
fn diagnose(posture: &Posture, model: &PostureModel, f0: &[Vector3<f64>], settings: &ForceSettings) -> ForcePlanError {
    // Unbounded (dual infeasible) means feasible: without torque limits, pushing harder is free.
    let feasible = |fam| match solve(&build(posture, model, f0, settings, fam)) {
        Ok(_) => true,
        Err(status) => matches!(status, SolverStatus::DualInfeasible | SolverStatus::AlmostDualInfeasible),
    };
    let weight = model.load.fixed_rows::<3>(0).norm();
    let (family, message) = if feasible(Families { torque: true, friction: false }) {
        let mu_min = posture.contacts.iter().map(|c| c.mu).fold(f64::INFINITY, f64::min);
        (
            ConstraintFamily::Friction,
            format!("the friction cones (μ down to {mu_min}, shrunk by S_μ = {}) cannot carry {weight:.1} N within the torque limits", settings.s_mu),
        )
    } else if feasible(Families { torque: false, friction: true }) {
        (ConstraintFamily::Torque, format!("no push carries {weight:.1} N within the joints' torque limits"))
    } else {
        (ConstraintFamily::TorqueAndFriction, "neither the torque limits nor the friction cones alone can be met".into())
    };
    ForcePlanError::Infeasible { family, message }
}
