//! What the robot's computer runs: the compliance model, and later the posture and
//! force planners and the controllers. Planners see the robot only through `robots`
//! and the world only through `worlds`; they never depend on the simulator.

pub mod compliance;
