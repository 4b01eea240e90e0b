//! Logging through the environment's `fmi2CallbackLogger`, filtered by the log categories
//! declared in the model description and switched by `fmi2SetDebugLogging`.
//!
//! Messages with status fmi2Warning and above always reach the environment (they explain a
//! status the caller receives); fmi2OK messages only when debug logging is on and their
//! category is enabled.

use crate::sys;
use std::ffi::CString;

/// Status of a log message (the fmi2Status it is sent with).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum LogStatus {
    Ok,
    Warning,
    Discard,
    Error,
    Fatal,
}

impl LogStatus {
    pub fn to_fmi(self) -> sys::fmi2Status {
        match self {
            LogStatus::Ok => sys::fmi2Status_fmi2OK,
            LogStatus::Warning => sys::fmi2Status_fmi2Warning,
            LogStatus::Discard => sys::fmi2Status_fmi2Discard,
            LogStatus::Error => sys::fmi2Status_fmi2Error,
            LogStatus::Fatal => sys::fmi2Status_fmi2Fatal,
        }
    }

    fn category(self) -> &'static str {
        match self {
            LogStatus::Ok => "logEvents",
            LogStatus::Warning => "logStatusWarning",
            LogStatus::Discard => "logStatusDiscard",
            LogStatus::Error => "logStatusError",
            LogStatus::Fatal => "logStatusFatal",
        }
    }
}

/// The logger of one instance.
pub struct Logger {
    callback: sys::fmi2CallbackLogger,
    environment: sys::fmi2ComponentEnvironment,
    instance_name: CString,
    categories: Vec<&'static str>,
    enabled: Vec<bool>,
    debug_on: bool,
}

impl Logger {
    /// With `debug_on` (fmi2Instantiate's loggingOn) every category is enabled but the
    /// `verbose` ones (per-sample messages, data dumps), which a master turns on with
    /// fmi2SetDebugLogging (by name, with `logAll`, or with no names at all): a master that instantiates with logging on gets the lifecycle
    /// and the phase changes, not megabytes per second of simulated time.
    pub fn new(
        callback: sys::fmi2CallbackLogger,
        environment: sys::fmi2ComponentEnvironment,
        instance_name: &str,
        categories: Vec<&'static str>,
        verbose: &[&str],
        debug_on: bool,
    ) -> Self {
        let enabled = categories.iter().map(|c| debug_on && !verbose.contains(c)).collect();
        Logger { callback, environment, instance_name: c_string(instance_name), categories, enabled, debug_on }
    }

    pub fn instance_name(&self) -> &str {
        self.instance_name.to_str().unwrap_or("?")
    }

    /// fmi2SetDebugLogging: with no categories, switch debug logging on or off as a whole
    /// (on: every category); otherwise switch the named ones, where `logAll` stands for every
    /// category. Returns the first unknown category name, if any (nothing is changed then).
    pub fn set_debug_logging(&mut self, on: bool, names: &[String]) -> Result<(), String> {
        if names.is_empty() {
            self.debug_on = on;
            self.enabled.iter_mut().for_each(|e| *e = on);
            return Ok(());
        }
        let mut idx = Vec::with_capacity(names.len());
        for n in names {
            match self.categories.iter().position(|c| c == n) {
                Some(i) => idx.push(i),
                None => return Err(n.clone()),
            }
        }
        if on && !self.debug_on {
            // Turning on a subset from off: exactly these categories are logged.
            self.enabled.iter_mut().for_each(|e| *e = false);
            self.debug_on = true;
        }
        for i in idx {
            if self.categories[i] == "logAll" {
                self.enabled.iter_mut().for_each(|e| *e = on);
            } else {
                self.enabled[i] = on;
            }
        }
        Ok(())
    }

    /// Whether an fmi2OK message of this category would be sent.
    pub fn is_enabled(&self, category: &str) -> bool {
        self.debug_on && self.categories.iter().zip(&self.enabled).any(|(c, e)| *e && *c == category)
    }

    /// Send a message with a status; OK messages are filtered by category.
    pub fn log(&self, status: LogStatus, category: &str, message: &str) {
        let category = if status == LogStatus::Ok { category } else { status.category() };
        if status == LogStatus::Ok && !self.is_enabled(category) {
            return;
        }
        let Some(callback) = self.callback else { return };
        let category = c_string(category);
        // '#' starts a value-reference escape in FMI log messages: write it as "##".
        let message = c_string(&message.replace('#', "##"));
        // SAFETY: the callback was supplied by the environment at instantiation and stays valid
        // for the instance's lifetime (FMI 2.0, 2.1.5); the format string "%s" consumes exactly
        // the one NUL-terminated argument passed.
        unsafe {
            callback(
                self.environment,
                self.instance_name.as_ptr(),
                status.to_fmi(),
                category.as_ptr(),
                c"%s".as_ptr(),
                message.as_ptr(),
            );
        }
    }
}

fn c_string(s: &str) -> CString {
    CString::new(s.replace('\0', "\\0")).expect("interior NULs were replaced")
}
