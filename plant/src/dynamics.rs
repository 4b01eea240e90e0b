//! Rigid-body dynamics of the planar 2R arm.
