//! Pictures. Meteor units (km, km/s, magnitudes, µm) appear only here.

pub mod aggregate;
pub mod charts;
pub mod entry;
pub mod flow;
pub mod maps;
pub mod raster;
