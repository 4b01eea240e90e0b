//! Control-law synthesis (thesis chapter 3): one module per law.

pub mod h2;
pub mod hinf;
pub mod problem;
pub mod robust;
