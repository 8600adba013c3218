//! The force planner of dissertation section 5.1.4: how hard each foot pushes, as a
//! second-order cone program solved with Clarabel.
//!
//! ```text
//! minimize    S_τ_inv − w Σ nᵢᵀfᵢ
//! subject to  A δCM − Σ [Kᵢ; PᵢKᵢ] δᵢ = [F_tot; M_tot] + Σ [fᵢ⁰; Pᵢfᵢ⁰]      (eq 4.17)
//!             fᵢ = fᵢ⁰ + Kᵢ(δᵢ − [I Pᵢᵀ] δCM)                                  (eq 4.14)
//!             τᵢ = Jᵢᵀ fᵢ + τ_g,ᵢ                                               (eq 4.3)
//!             0 ≤ S_τ_inv ≤ 1,  |τᵢ| ≤ S_τ_inv τ_max
//!             nᵢᵀfᵢ ≥ f_min,  ‖fᵢ − (nᵢᵀfᵢ)nᵢ‖ ≤ (μᵢ/S_μ) nᵢᵀfᵢ    (f_min = 0 in the text)
//! ```
//!
//! A gripper's contact (eq 3.2) splits its force into the reaction `f_r = f − f_g`, in
//! the cone above, and the gripping force `f_g`: shear `‖f_g,t‖ ≤ adhesion / S_μ`
//! (adhesion the cautious bound of its GP), and, for a gripper that pinches its hold, a
//! pull `−nᵀf_g` of at most its `pull_off / S_μ` (0 for the dissertation's shear-only
//! spines): the friction margin S_μ is kept on the grasp's capacities too, since the
//! simulated forces follow the plan only to a few percent and a grasp pulled by its
//! upper limbs has no friction to spare.
//!
//! Decision variables δCM (6), fᵢ, δᵢ = δᵢ_wall, τᵢ (3 each per contact), S_τ_inv.
//! `τ_g,ᵢ` is the torque of leg i's own weight (zero for the dissertation's massless
//! legs): with it, planned and simulated peak joint torques agree within 1 %.
//!
//! Solved form. Eq 4.14 only defines δᵢ (`δᵢ = Kᵢ⁻¹(fᵢ − fᵢ⁰) + [I Pᵢᵀ]δCM`), and with it
//! substituted eq 4.17 is the static equilibrium `Σfᵢ + F = 0, ΣPᵢfᵢ + M = 0`
//! (eq 4.15-4.16). So the optimum depends on the forces only, and is the same for every
//! body deflection δCM: the program is degenerate in δCM. We take δCM = 0 — the feet are
//! commanded so that the body stays where the posture puts it — which leaves the 3N + 1
//! variables `[f; S_τ_inv]` (19 for six feet, not 61) with τ substituted into the torque
//! limits, and recover δᵢ and τᵢ from the forces.
//!
//! With the body held where the posture puts it, the joint angles, Jacobians, equilibrium
//! and torques are those of the posture exactly, so the program is exact and solved once.
//! Only the map from planned forces to foot commands is linear in the dissertation
//! (eq 4.14 with the limb stiffness, fᵢ⁰ = the legs' own weight): a push of centimetres
//! puts that 2-3 % off the forces the simulator then gets, so we take further Newton
//! steps on the commands with the exact leg forces (`relinearizations`, default 2:
//! 0.2 % off). `relinearizations = 0` is the dissertation's linear map.

use crate::contact::{Posture, PostureModel};
use crate::PlannerError;
use crate::compliance::cross_matrix;
use crate::friction::tangents;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use nalgebra::{Isometry3, Point3, Vector3};
use robots::RobotModel;

/// Settings of the force planner.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForceSettings {
    /// Friction safety factor: cones shrunk to μ/S_μ (dissertation: 1.8).
    pub s_mu: f64,
    /// Weight `w` of the total normal force in the objective, 1/N.
    pub weight: f64,
    /// Newton steps on the foot commands after the first, linear one (eq 4.14 with the
    /// limb stiffness), each about the exact leg forces at the previous commands. 0 is the
    /// dissertation's linear model.
    pub relinearizations: usize,
    /// Gravity, m/s².
    pub gravity: f64,
    /// Least normal force of each foot, N (`nᵢᵀfᵢ ≥ f_min`; the dissertation's is 0).
    pub min_normal: f64,
    /// Shear kept back for the controller's force tracking, N: each cone is
    /// `‖f_t‖ + tracking ≤ (μ/S_μ) nᵀf` (0, the default, is the dissertation's cone). The
    /// simulated shear strays from the plan by a few newtons whatever the load (measured:
    /// a foot on a μ = 0.15 patch planned at 15 N with 0.4 N of shear got 18 N with 2.7 N,
    /// its whole friction, and slid); the margin makes such a foot press harder.
    pub tracking: f64,
}

impl Default for ForceSettings {
    fn default() -> Self {
        ForceSettings { s_mu: 1.8, weight: 1e-3, relinearizations: 2, gravity: 9.81, min_normal: 0.0, tracking: 0.0 }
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

/// A force plan for one posture.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ForcePlan {
    /// Legs in contact, in the posture's order.
    pub legs: Vec<usize>,
    /// The wall's force on each foot, N (world frame).
    pub forces: Vec<Vector3<f64>>,
    /// Joint torques `τᵢ = Jᵢᵀfᵢ + τ_g,ᵢ`, N·m (the servos deliver minus these).
    pub torques: Vec<nalgebra::DVector<f64>>,
    /// Commanded contact points in the body frame: what the stance controller sends
    /// (through inverse kinematics) so that compliance produces `forces`.
    pub commanded: Vec<Point3<f64>>,
    /// Commanded deflection of each foot into its wall, world frame, m: the commanded
    /// point (with the body at the posture's pose) minus the contact point.
    pub deflections: Vec<Vector3<f64>>,
    /// The gripping force `f_g` of each contact (eq 3.2: the gripper's shear, and a
    /// pinching gripper's pull along −n, world frame, N; zero where a foot only pushes):
    /// the surface's reaction is `f − f_g`.
    pub grips: Vec<Vector3<f64>>,
    /// Safety factors the solution achieves: `min τ_max/|τ|` and `min μ nᵀf_r / |f_r,t|`
    /// over the reactions `f_r = f − f_g`.
    pub s_tau: f64,
    pub s_mu: f64,
    /// Clarabel's interior-point iterations, and its solve time, s (wall clock: not
    /// serialized, so that results are deterministic).
    pub solver_iterations: u32,
    #[serde(skip)]
    pub solve_time: f64,
}

/// Which constraint families a solve includes.
#[derive(Debug, Clone, Copy)]
struct Families {
    torque: bool,
    friction: bool,
}

/// The SOCP about one linearization point, in Clarabel's form `A z + s = b, s ∈ K`.
struct Program {
    p: CscMatrix<f64>,
    q: Vec<f64>,
    a: CscMatrix<f64>,
    b: Vec<f64>,
    cones: Vec<SupportedConeT<f64>>,
}

fn v_force(c: usize, k: usize) -> usize {
    3 * c + k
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

/// The variable of gripping force `f_g` of adhesive contact `a` (of `grips`): tangent
/// component `k` (0, 1) or the normal one (2), after the forces and `S_τ_inv`.
fn v_grip(n: usize, a: usize, k: usize) -> usize {
    3 * n + 1 + 3 * a + k
}

/// Whether a contact grips (shear adhesion or a pull).
fn grips_at(c: &crate::contact::Contact) -> bool {
    c.adhesion > 0.0 || c.pull_off > 0.0
}

fn build(posture: &Posture, model: &PostureModel, settings: &ForceSettings, fam: Families) -> Program {
    let n = posture.contacts.len();
    let s = 3 * n; // S_τ_inv
    // The contacts where a gripper adds shear (eq 3.2).
    let grips: Vec<usize> = (0..n).filter(|&c| grips_at(&posture.contacts[c])).collect();
    let nv = s + 1 + 3 * grips.len();
    let mut rows = Rows { i: vec![], j: vec![], v: vec![], b: vec![] };
    let mut cones = Vec::new();
    // Eq 4.17 with eq 4.14 substituted = eq 4.15-4.16: Σ f = −F, Σ P f = −M.
    for r in 0..3 {
        let e: Vec<_> = (0..n).map(|c| (v_force(c, r), 1.0)).collect();
        rows.row(&e, -model.load[r]);
    }
    let ps: Vec<_> = model.feet.iter().map(|f| cross_matrix(&f.position)).collect();
    for r in 0..3 {
        let e: Vec<_> = (0..n).flat_map(|c| (0..3).map(move |k| (c, k))).map(|(c, k)| (v_force(c, k), ps[c][(r, k)])).collect();
        rows.row(&e, -model.load[3 + r]);
    }
    cones.push(SupportedConeT::ZeroConeT(6));

    let nonneg_start = rows.b.len();
    rows.row(&[(s, -1.0)], 0.0); // S_τ_inv ≥ 0
    if fam.torque {
        rows.row(&[(s, 1.0)], 1.0); // S_τ_inv ≤ 1
        // Eq 4.3 with the leg's weight, τ = Jᵀf + τ_g, in |τ| ≤ τ_max S_τ_inv.
        for c in 0..n {
            let jt = model.jacobians[c].transpose();
            let tg = &model.gravity_torques[c];
            for k in 0..jt.nrows() {
                let tmax = model.torque_max[c][k];
                for sign in [1.0, -1.0] {
                    let mut e: Vec<(usize, f64)> = (0..3).map(|col| (v_force(c, col), sign * jt[(k, col)])).collect();
                    e.push((s, -tmax));
                    rows.row(&e, -sign * tg[k]);
                }
            }
        }
    }
    for (c, contact) in posture.contacts.iter().enumerate() {
        let nrm = contact.normal;
        // nᵀ(f − f_g) ≥ f_min: the reaction pushes (f_g's normal part is the grasp's pull).
        let mut e: Vec<(usize, f64)> = (0..3).map(|k| (v_force(c, k), -nrm[k])).collect();
        if let Some(a) = grips.iter().position(|&g| g == c) {
            e.push((v_grip(n, a, 2), 1.0));
        }
        rows.row(&e, -settings.min_normal);
    }
    // The grasp's pull: −pull_off/S_μ ≤ nᵀf_g ≤ 0.
    for (a, &c) in grips.iter().enumerate() {
        rows.row(&[(v_grip(n, a, 2), 1.0)], 0.0);
        rows.row(&[(v_grip(n, a, 2), -1.0)], posture.contacts[c].pull_off / settings.s_mu);
    }
    cones.push(SupportedConeT::NonnegativeConeT(rows.b.len() - nonneg_start));

    if fam.friction {
        for (c, contact) in posture.contacts.iter().enumerate() {
            let nrm = contact.normal;
            let (t1, t2) = tangents(&nrm);
            let scale = contact.mu / settings.s_mu;
            // Eq 3.2: the surface's force is the reaction f_r, in the friction cone, plus
            // the gripper's shear f_g (none for a foot): ‖t·(f − f_g)‖ ≤ μ/S_μ nᵀf.
            let grip = grips.iter().position(|&g| g == c);
            let mut e: Vec<(usize, f64)> = (0..3).map(|k| (v_force(c, k), -scale * nrm[k])).collect();
            if let Some(a) = grip {
                e.push((v_grip(n, a, 2), scale));
            }
            rows.row(&e, -settings.tracking);
            for (i, t) in [t1, t2].iter().enumerate() {
                let mut e: Vec<(usize, f64)> = (0..3).map(|k| (v_force(c, k), -t[k])).collect();
                if let Some(a) = grip {
                    e.push((v_grip(n, a, i), 1.0));
                }
                rows.row(&e, 0.0);
            }
            cones.push(SupportedConeT::SecondOrderConeT(3));
        }
    }
    // Each gripper's shear within what it may count on, shrunk by S_μ as the cone is:
    // ‖f_g,t‖ ≤ adhesion / S_μ.
    for (a, &c) in grips.iter().enumerate() {
        rows.row(&[], posture.contacts[c].adhesion / settings.s_mu);
        rows.row(&[(v_grip(n, a, 0), -1.0)], 0.0);
        rows.row(&[(v_grip(n, a, 1), -1.0)], 0.0);
        cones.push(SupportedConeT::SecondOrderConeT(3));
    }

    let mut q = vec![0.0; nv];
    q[s] = 1.0;
    for (c, contact) in posture.contacts.iter().enumerate() {
        for k in 0..3 {
            q[v_force(c, k)] = -settings.weight * contact.normal[k];
        }
    }
    let m = rows.b.len();
    Program { p: CscMatrix::zeros((nv, nv)), q, a: CscMatrix::new_from_triplets(m, nv, rows.i, rows.j, rows.v), b: rows.b, cones }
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
pub fn plan_forces(robot: &RobotModel, posture: &Posture, settings: &ForceSettings) -> Result<ForcePlan, PlannerError> {
    let g = settings.gravity;
    let body = posture.body;
    let inv = body.inverse();
    // The model depends on the body pose and contact points only, which the plan keeps.
    let model = posture.model(robot, g)?;
    // First linearization point: feet commanded at their contact points.
    let mut commanded: Vec<Point3<f64>> = posture.contacts.iter().map(|c| inv * c.point).collect();
    let all = Families { torque: true, friction: true };
    let sol = match solve(&build(posture, &model, settings, all)) {
        Ok(s) => s,
        Err(status) if infeasible(status) => return Err(diagnose(posture, &model, settings)),
        Err(status) => return Err(PlannerError::Solver(format!("{status:?}"))),
    };
    let n = posture.contacts.len();
    let forces: Vec<Vector3<f64>> = (0..n).map(|c| Vector3::new(sol.x[v_force(c, 0)], sol.x[v_force(c, 1)], sol.x[v_force(c, 2)])).collect();
    // The commands that produce these forces: eq 4.14 with δCM = 0 gives δᵢ = Kᵢ⁻¹(fᵢ − fᵢ⁰),
    // a change of command by −δᵢ; repeated with fᵢ⁰ the exact leg forces at the commands.
    let mut k_inv = Vec::with_capacity(n);
    for (c, foot) in model.feet.iter().enumerate() {
        k_inv.push(foot.stiffness.try_inverse().ok_or_else(|| PlannerError::Singular { leg: robot.legs[posture.contacts[c].leg].name.clone() })?);
    }
    for _ in 0..=settings.relinearizations {
        let f0 = posture.foot_forces(robot, &model, &commanded, g)?;
        for (c, cmd) in commanded.iter_mut().enumerate() {
            *cmd -= body.rotation.inverse() * (k_inv[c] * (forces[c] - f0[c]));
        }
    }
    let torques: Vec<nalgebra::DVector<f64>> = forces.iter().enumerate().map(|(c, f)| model.jacobians[c].transpose() * f + &model.gravity_torques[c]).collect();
    let s_tau = torques
        .iter()
        .zip(&model.torque_max)
        .flat_map(|(t, m)| (0..t.len()).map(move |k| m[k] / t[k].abs()))
        .fold(f64::INFINITY, f64::min);
    let mut grips = vec![Vector3::zeros(); n];
    for (a, c) in (0..n).filter(|&c| grips_at(&posture.contacts[c])).enumerate() {
        let nrm = posture.contacts[c].normal;
        let (t1, t2) = tangents(&nrm);
        grips[c] = t1 * sol.x[v_grip(n, a, 0)] + t2 * sol.x[v_grip(n, a, 1)] + nrm * sol.x[v_grip(n, a, 2)];
    }
    let s_mu = posture.contacts.iter().zip(forces.iter().zip(&grips)).map(|(c, (f, fg))| friction_safety(&(f - fg), &c.normal, c.mu)).fold(f64::INFINITY, f64::min);
    let deflections = posture.contacts.iter().zip(&commanded).map(|(c, cmd)| body * cmd - c.point).collect();
    Ok(ForcePlan {
        legs: posture.contacts.iter().map(|c| c.leg).collect(),
        forces,
        grips,
        torques,
        commanded,
        deflections,
        s_tau,
        s_mu,
        solver_iterations: sol.iterations,
        solve_time: sol.time,
    })
}

/// The friction safety factor of one contact force `f` on a surface of normal `n` and
/// friction μ: `μ nᵀf / |f_t|`, how many times the tangential force fits in the friction
/// cone (1: on the cone; S_μ of section 5.1.4 is its least value over the feet).
pub fn friction_safety(f: &Vector3<f64>, n: &Vector3<f64>, mu: f64) -> f64 {
    let f_n = f.dot(n);
    mu * f_n / (f - n * f_n).norm().max(1e-12)
}

/// Which family an infeasible program fails on: re-solve without the friction cones,
/// then without the torque limits.
fn diagnose(posture: &Posture, model: &PostureModel, settings: &ForceSettings) -> PlannerError {
    // Unbounded (dual infeasible) means feasible: without torque limits, pushing harder is free.
    let feasible = |fam| match solve(&build(posture, model, settings, fam)) {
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
    PlannerError::Infeasible { family, message }
}

/// One of the critical instants of section 5.1.4 between two postures.
#[derive(Debug, Clone, PartialEq)]
pub struct CriticalInstant {
    /// E.g. "lift LF" or "push 3/6".
    pub label: String,
    pub posture: Posture,
}

/// The critical instants of a one-leg-at-a-time gait from `from` to `to` (section 5.1.4):
/// for each leg of `order` in turn, the instant after it lifts (the others hold; the body
/// where the previous push left it) and the instant after the body is pushed its share
/// of the way to `to` (the leg now on its new foothold). Both postures must hold every
/// leg of `order`. 6 legs give 12 instants.
pub fn critical_instants(robot: &RobotModel, from: &Posture, to: &Posture, order: &[usize]) -> Result<Vec<CriticalInstant>, String> {
    let contact = |p: &Posture, leg: usize| p.contacts.iter().find(|c| c.leg == leg).cloned();
    for &leg in order {
        if contact(from, leg).is_none() || contact(to, leg).is_none() {
            return Err(format!("leg {} must be in contact in both postures", robot.legs.get(leg).map_or("?", |l| l.name.as_str())));
        }
    }
    let n = order.len();
    let body_at = |s: f64| {
        let t = from.body.translation.vector.lerp(&to.body.translation.vector, s);
        Isometry3::from_parts(t.into(), from.body.rotation.slerp(&to.body.rotation, s))
    };
    // Contacts once the first `moved` legs of `order` have moved, without `lifted`.
    let feet = |moved: usize, lifted: Option<usize>| -> Vec<crate::contact::Contact> {
        from.contacts
            .iter()
            .filter(|c| Some(c.leg) != lifted)
            .map(|c| match order.iter().position(|&l| l == c.leg) {
                Some(k) if k < moved => contact(to, c.leg).expect("checked"),
                _ => c.clone(),
            })
            .collect()
    };
    let mut instants = Vec::with_capacity(2 * n);
    for (k, &leg) in order.iter().enumerate() {
        instants.push(CriticalInstant {
            label: format!("lift {}", robot.legs[leg].name),
            posture: Posture { body: body_at(k as f64 / n as f64), contacts: feet(k, Some(leg)) },
        });
        instants.push(CriticalInstant {
            label: format!("push {}/{n}", k + 1),
            posture: Posture { body: body_at((k + 1) as f64 / n as f64), contacts: feet(k + 1, None) },
        });
    }
    Ok(instants)
}

/// Plans every instant; each result says whether that instant is feasible.
pub fn plan_instants(robot: &RobotModel, instants: &[CriticalInstant], settings: &ForceSettings) -> Vec<Result<ForcePlan, PlannerError>> {
    instants.iter().map(|i| plan_forces(robot, &i.posture, settings)).collect()
}
