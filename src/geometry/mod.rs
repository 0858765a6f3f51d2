//! Geometry of sphere sets: convex hulls, contacts, directions.

pub mod hull;
pub mod spheres;
