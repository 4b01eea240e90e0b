//! Kinematics framework (thesis 3.1-3.22).
