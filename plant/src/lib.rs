//! Plant FMU `Planar2RArm`: the rigid two-link planar arm of the thesis, Section 6.2.

pub mod dynamics;
