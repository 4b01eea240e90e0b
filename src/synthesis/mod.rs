//! Control-law synthesis (thesis chapter 3): one module per law.

pub mod h2;
pub mod hinf;
pub mod hybrid;
pub mod impedance;
pub mod problem;
pub mod robust;
