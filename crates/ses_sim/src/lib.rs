//! Simulation in the loop for the Sensory Ego-Sphere: Rapier world, URDF robots, sources, synthetic SPMs and scenario files.
mod gaze;
pub mod par;
pub mod results;
pub mod robot;
pub mod robustness;
pub mod runner;
pub mod scenario;
pub mod sim;
pub mod sweep;
pub mod world;
