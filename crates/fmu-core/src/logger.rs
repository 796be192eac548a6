//! Messages to the importer, only through its logger callback. The text is always passed as the
//! argument of a "%s" format, so a '%' in it is never taken as a directive; the category is
//! never NULL; the importer's componentEnvironment is handed back unchanged.

use crate::status::Status;
use std::ffi::{CString, c_char, c_int, c_void};

/// `fmi2CallbackLogger`: variadic, printf-like.
pub type LoggerFn = unsafe extern "C" fn(
    env: *mut c_void,
    instance_name: *const c_char,
    status: c_int,
    category: *const c_char,
    message: *const c_char,
    ...
);

/// The log categories declared in the modelDescription, with the status each one carries.
pub const CATEGORIES: &[(&str, &str)] = &[
    ("logEvents", "Initialization, termination, reset and other changes of the instance's state"),
    ("logStatusWarning", "Messages with status fmi2Warning"),
    ("logStatusDiscard", "Messages with status fmi2Discard: a step that could not be completed"),
    ("logStatusError", "Messages with status fmi2Error: illegal calls, bad arguments, invalid parameters"),
    ("logStatusFatal", "Messages with status fmi2Fatal"),
];

const C_CATEGORIES: [&std::ffi::CStr; 5] =
    [c"logEvents", c"logStatusWarning", c"logStatusDiscard", c"logStatusError", c"logStatusFatal"];

/// `fmi3LogMessageCallback`: a fixed signature, the instance name is not passed.
pub type LogMessageFn = unsafe extern "C" fn(env: *mut c_void, status: c_int, category: *const c_char, message: *const c_char);

/// The importer's callback, of either FMI version.
#[derive(Clone, Copy)]
pub enum Callback {
    Fmi2(LoggerFn),
    Fmi3(LogMessageFn),
}

pub struct Logger {
    callback: Option<Callback>,
    environment: *mut c_void,
    instance_name: CString,
    enabled: [bool; CATEGORIES.len()],
}

// The environment pointer is the importer's and only ever handed back to it.
unsafe impl Send for Logger {}

impl Logger {
    pub fn new(callback: Option<Callback>, environment: *mut c_void, instance_name: &str, logging_on: bool) -> Self {
        let mut l = Logger {
            callback,
            environment,
            instance_name: to_cstring(instance_name),
            enabled: [true; CATEGORIES.len()],
        };
        l.set_all(logging_on);
        l
    }

    /// `loggingOn` of fmi2Instantiate / fmi3Instantiate* and of fmi2SetDebugLogging /
    /// fmi3SetDebugLogging without categories: debug messages follow the flag; messages about
    /// failures stay on unless a category names them off.
    pub fn set_all(&mut self, on: bool) {
        self.enabled = [true; CATEGORIES.len()];
        self.enabled[0] = on;
    }

    /// Enable or disable one category by name; `false` if there is no such category.
    pub fn set_category(&mut self, name: &str, on: bool) -> bool {
        match CATEGORIES.iter().position(|(n, _)| *n == name) {
            Some(i) => {
                self.enabled[i] = on;
                true
            }
            None => false,
        }
    }

    pub fn instance_name(&self) -> &str {
        self.instance_name.to_str().unwrap_or("")
    }

    fn category_of(status: Status) -> usize {
        match status {
            Status::Ok | Status::Pending => 0,
            Status::Warning => 1,
            Status::Discard => 2,
            Status::Error => 3,
            Status::Fatal => 4,
        }
    }

    pub fn log(&self, status: Status, message: &str) {
        let cat = Self::category_of(status);
        let Some(cb) = self.callback else { return };
        if !self.enabled[cat] {
            return;
        }
        let text = to_cstring(message);
        let category = C_CATEGORIES[cat].as_ptr();
        // SAFETY: the importer provided this callback for exactly this signature.
        unsafe {
            match cb {
                Callback::Fmi2(f) => f(self.environment, self.instance_name.as_ptr(), status as c_int, category, c"%s".as_ptr(), text.as_ptr()),
                Callback::Fmi3(f) => f(self.environment, status as c_int, category, text.as_ptr()),
            }
        }
    }
}

/// A C string from any text: interior NULs become spaces rather than losing the message.
fn to_cstring(s: &str) -> CString {
    CString::new(s.replace('\0', " ")).unwrap_or_default()
}
