//! dustball: atmospheric entry of cometary dustball meteoroids, after
//! Hulfeld, Küchlin & Jenny (2021, A&A), "Three dimensional atmospheric entry
//! simulation of a high altitude cometary dustball meteoroid".
//!
//! SI units everywhere inside; each config key and Parquet column carries its
//! unit in its name. The folders mirror the physics of the paper; `stage`
//! holds what each executable does (files, progress, pictures), `io` the
//! artifacts' records and schemas, `plot` the pictures. Layers: config, io,
//! geometry → physics → plot → stage (no module imports one to its right).

// Units stay in identifiers (heat_of_ablation_J_kg, temperature_K), as in the artifacts.
#![allow(non_snake_case)]

pub mod ablation;
pub mod aggregate;
pub mod atmosphere;
pub mod cli;
pub mod config;
pub mod constants;
pub mod dem;
pub mod entry;
pub mod error;
pub mod fit;
pub mod flow;
pub mod geometry;
pub mod io;
pub mod plot;
pub mod products;
pub mod radiation;
pub mod stage;
pub mod thermal;
pub mod time;
pub mod trajectory;

pub use config::Config;
pub use error::{Error, Result};
