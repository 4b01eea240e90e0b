pub use fmi_sys::fmi2 as sys;
