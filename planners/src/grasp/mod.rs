//! The spine gripper (section 3.4): its shear adhesion as a Gaussian process over the
//! grasp state (eq 3.3-3.6), the datasets it is fitted to, and the synthetic one chimney
//! ships for want of measurements.

pub mod dataset;
pub mod gp;
pub mod state;
pub mod synthetic;

pub use dataset::DatasetError;
pub use gp::{GpError, Hyperparameters, ShearGp, ShearSample};
