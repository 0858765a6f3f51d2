//! Physical constants (SI, CODATA 2018 exact values where defined).

/// Stefan–Boltzmann constant σ (W m⁻² K⁻⁴).
pub const STEFAN_BOLTZMANN: f64 = 5.670_374_419e-8;
/// Boltzmann constant k_B (J K⁻¹).
pub const BOLTZMANN: f64 = 1.380_649e-23;
/// Atomic mass unit (kg).
pub const ATOMIC_MASS_UNIT: f64 = 1.660_539_066_60e-27;
/// Standard atmosphere P_a (Pa), the pressure at which T_B is given (Eq. 18).
pub const SEA_LEVEL_PRESSURE: f64 = 101_325.0;
