//! Discrete element method (Sects. 2.1, 3.2). So far: the contact kernels the
//! aggregate builder needs (DMT adhesion, Hertz repulsion, equilibrium overlap).

pub mod checks;
pub mod clump;
pub mod collide;
pub mod contact;
pub mod rigid;
pub mod system;
