//! Why a plan or a controller failed: the crate's one error enum (DESIGN.md). Each
//! variant says what was asked and where it failed; callers add the file and field.

use crate::control::gait::PhaseKind;
use crate::force::ConstraintFamily;

#[derive(Debug, thiserror::Error)]
pub enum PlannerError {
    /// The robot: a foot target out of its leg's reach or joint limits.
    #[error(transparent)]
    Robot(#[from] robots::RobotError),
    /// The limb model (eq 4.7) has no stiffness in some direction.
    #[error("leg {leg}: singular posture, the limb has no stiffness in some direction")]
    Singular { leg: String },
    /// A leg of fewer than three joints in contact: it yields in fewer directions than a
    /// force has, so the limb model (eq 4.7) has no stiffness to invert.
    #[error("leg {leg}: its {joints} joint(s) cannot yield in every direction of its foot's force, and the compliance model (eq 4.7, K = (J k⁻¹ Jᵀ)⁻¹) needs a leg that does: the force planner and the compliance model take legs of three joints or more in contact")]
    TooFewJoints { leg: String, joints: usize },
    #[error("no contact surface of the world holds the point {point:?} (within {tolerance} m)")]
    NoSurface { point: [f64; 3], tolerance: f64 },

    /// The force planner (section 5.1.4): no forces meet the constraints.
    #[error("force plan infeasible ({family:?}): {message}")]
    Infeasible { family: ConstraintFamily, message: String },
    #[error("the solver stopped with status {0}")]
    Solver(String),

    /// Branch-and-bound (`mip`).
    #[error("the program is infeasible")]
    ProgramInfeasible,
    #[error("no integer solution found within {nodes} nodes ({time:.3} s)")]
    NodeLimit { nodes: usize, time: f64 },
    #[error("the relaxation solver stopped with status {0}")]
    Relaxation(String),

    /// The posture planner (section 5.1.3).
    #[error("leg {leg}: no contact region faces it within reach")]
    NoRegion { leg: usize },
    #[error("the start foot of leg {leg} at {point:?} is in none of its regions")]
    StartOutside { leg: usize, point: [f64; 3] },
    /// A learned integer strategy that does not fit the problem it is given.
    #[error("integer strategy: {0}")]
    Strategy(String),
    /// Its program had no solution (a branch-and-bound error inside).
    #[error("posture plan: {0}")]
    PosturePlan(Box<PlannerError>),
    /// A segment of a climb planned in segments ([`crate::horizon`]) failed.
    #[error("rounds {first}-{last} (one segment of the plan): {source}")]
    Segment { first: usize, last: usize, source: Box<PlannerError> },

    /// The transition planner (section 5.3): a problem it cannot plan, or no plan.
    #[error("transition plan: {0}")]
    Transition(String),

    /// The coupled planner (section 5.2): a problem or envelope it cannot plan with.
    #[error("coupled plan: {0}")]
    Coupled(String),
    /// The coupled planner: a foot whose only region is too slick to stand on.
    #[error("round {round}: leg {leg}'s only region within its steps, {region}, has μ {mu}: too slick to hold the {tracking} N kept for force tracking at any normal force the envelope allows")]
    NoFoothold { round: usize, leg: usize, region: String, mu: f64, tracking: f64 },
    /// P2 could not project P1's solution (section 5.2.2, condition 3 of the theorem).
    #[error("coupled plan, P1 → P2: {0}")]
    Projection(String),

    /// The gait schedule.
    #[error("round {round}, instant `{label}`: {source}")]
    Instant { round: usize, label: String, source: Box<PlannerError> },
    #[error("round {round}: {message}")]
    Round { round: usize, message: String },
    #[error("round {round}, {kind:?} of leg {moving}: leg {leg} cannot reach its target: {message}")]
    Unreachable { round: usize, kind: PhaseKind, moving: String, leg: String, message: String },

    /// A controller's bus exchange.
    #[error("bus: {0}")]
    Bus(String),
}

impl PlannerError {
    /// Whether a posture plan failed because its program has no solution (in any
    /// segment of a plan made in segments).
    pub fn is_posture_infeasible(&self) -> bool {
        match self {
            PlannerError::PosturePlan(inner) => matches!(inner.as_ref(), PlannerError::ProgramInfeasible),
            PlannerError::Segment { source, .. } => source.is_posture_infeasible(),
            _ => false,
        }
    }

    /// The limb a gait schedule's error names, if its kinematics are at fault (a target
    /// beyond its reach or its joint limits).
    pub fn unreachable_limb(&self) -> Option<String> {
        let limb = |e: &robots::RobotError| match e {
            robots::RobotError::OutOfReach { leg, .. } | robots::RobotError::JointLimit { leg, .. } => Some(leg.clone()),
            robots::RobotError::Unreachable { limb, .. } => Some(limb.clone()),
            _ => None,
        };
        match self {
            PlannerError::Unreachable { leg, .. } => Some(leg.clone()),
            PlannerError::Instant { source, .. } => match source.as_ref() {
                PlannerError::Robot(e) => limb(e),
                _ => None,
            },
            _ => None,
        }
    }

    /// Whether a gait schedule failed because an instant has no force plan (the
    /// friction cones and torque limits cannot carry the load), not for its kinematics.
    pub fn is_force_infeasible(&self) -> bool {
        match self {
            PlannerError::Instant { source, .. } => matches!(source.as_ref(), PlannerError::Infeasible { .. }),
            _ => false,
        }
    }

    /// Whether the posture itself is at fault (kinematics, the limb model, the surface)
    /// rather than the forces: a sweep counts these as kinematically infeasible.
    pub fn is_kinematic(&self) -> bool {
        matches!(self, PlannerError::Robot(_) | PlannerError::Singular { .. } | PlannerError::TooFewJoints { .. } | PlannerError::NoSurface { .. })
    }
}
