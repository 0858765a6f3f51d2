//! Geometry of sphere sets: convex hulls, contacts, directions.

pub mod grid;
pub mod hull;
pub mod spheres;
