//! chimney's regression tests, one binary: each file a module (`cargo test --release
//! --features rerun --test suite brace::` runs one file's). One binary links once where
//! twenty did (most of a warm CI run was linking), and its tests share both cores.

mod common;
mod stands;

mod any_robot;
mod batch;
mod brace;
mod cli;
mod climb;
mod compliance;
mod coupled;
mod envelope_learning;
mod executable_plans;
mod faults;
mod force_plan;
mod fuzz_corpus;
mod grasp;
mod grasp_gp;
mod hold_climb;
mod posture_plan;
mod rerun_recording;
mod scaler;
mod sdk_pty;
mod shared_world;
mod single_leg;
mod strategies;
mod payload;
mod weak_hold;
mod structure;
mod transition;
mod two_mode;
mod two_process;
mod walk;
mod world_features;
