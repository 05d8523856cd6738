//! What an fmi2Component points to: the core's instance, and what FMI 2.0 adds around it (the
//! instance name, the GUID, the importer's logger and which categories reach it).

use std::ffi::CString;
use std::os::raw::c_char;

use super::calls::{Call, State};
use super::types::*;
use crate::fmu::log::{Category, LogFilter};
use crate::fmu::tagged::{tag, Tagged};
use crate::fmu::{Core, Fail, Model, Phase};

/// The importer's logger callback and its environment pointer.
pub(crate) struct Logger {
    callback: Fmi2CallbackLogger,
    env: Fmi2ComponentEnvironment,
}

// The importer gave us these pointers for the lifetime of the instance, and FMI 2.0 lets an
// instance move between threads as long as calls are not concurrent.
unsafe impl Send for Logger {}

impl Logger {
    pub(crate) fn new(functions: &Fmi2CallbackFunctions) -> Self {
        Logger { callback: functions.logger, env: functions.component_environment }
    }

    /// Sends one fully formatted message. `%` is doubled because the standard makes the
    /// message a printf format, and importers that honour that must not read our text as one.
    pub(crate) fn send(&self, instance_name: *const c_char, status: Fmi2Status, category: &str, message: &str) {
        let Some(cb) = self.callback else { return };
        let text = message.replace('%', "%%").replace('\0', " ");
        let (Ok(text), Ok(cat)) = (CString::new(text), CString::new(category)) else { return };
        // SAFETY: the callback and env come from the importer at fmi2Instantiate; the strings
        // live until the call returns.
        unsafe { cb(self.env, instance_name, status, cat.as_ptr(), text.as_ptr()) };
    }
}

pub struct Instance<M: Model> {
    pub(crate) name: CString,
    pub(crate) guid: String,
    logger: Logger,
    pub(crate) log: LogFilter,
    pub(crate) fmu: crate::fmu::Instance<M>,
}

/// An FMU state as handed to the importer.
pub(crate) type Snapshot<M> = Tagged<Core<M>>;

pub(crate) fn instance_tag<M: Model>() -> u64 {
    tag::<M>(b"UUVFMI2I")
}

pub(crate) fn snapshot_tag<M: Model>() -> u64 {
    tag::<M>(b"UUVFMI2S")
}

/// The header of a serialised FMI 2.0 state.
pub(crate) const SERIAL_HEADER: &[u8; 8] = b"UUVFMI2S";

impl<M: Model> Instance<M> {
    pub(crate) fn new(name: CString, guid: String, functions: &Fmi2CallbackFunctions) -> Self {
        Instance { name, guid, logger: Logger::new(functions), log: LogFilter::default(), fmu: Default::default() }
    }

    /// The instance behind a component pointer, if it is one of ours and of this model.
    ///
    /// # Safety
    /// `c` must be null or point to at least eight readable bytes (see [`Tagged::from_ptr`]).
    pub(crate) unsafe fn from_ptr<'a>(c: Fmi2Component) -> Option<&'a mut Tagged<Instance<M>>> {
        Tagged::from_ptr(c, instance_tag::<M>())
    }

    pub(crate) fn state(&self) -> State {
        State::of(self.fmu.phase())
    }

    pub(crate) fn log(&self, status: Fmi2Status, category: Category, message: &str) {
        if self.log.enabled(category) {
            self.logger.send(self.name.as_ptr(), status, category.name(), message);
        }
    }

    /// Logs an error for `call` and returns fmi2Error.
    pub(crate) fn error(&self, call: &Call, message: &str) -> Fmi2Status {
        self.log(FMI2_ERROR, Category::Error, &format!("{}: {}", call.name, message));
        FMI2_ERROR
    }

    pub(crate) fn discard(&self, call: &Call, message: &str) -> Fmi2Status {
        self.log(FMI2_DISCARD, Category::Discard, &format!("{}: {}", call.name, message));
        FMI2_DISCARD
    }

    pub(crate) fn fatal(&mut self, call: &Call, message: &str) -> Fmi2Status {
        self.fmu.core.phase = Phase::Fatal;
        self.log(FMI2_FATAL, Category::Fatal, &format!("{}: {}", call.name, message));
        FMI2_FATAL
    }

    /// The status of a core result, its message logged.
    #[inline]
    pub(crate) fn report(&self, call: &Call, result: Result<(), Fail>) -> Fmi2Status {
        match result {
            Ok(()) => FMI2_OK,
            Err(fail) => self.report_failure(call, fail),
        }
    }

    #[cold]
    fn report_failure(&self, call: &Call, fail: Fail) -> Fmi2Status {
        match fail {
            Fail::Discard(m) => self.discard(call, &m),
            Fail::Refused(m) | Fail::Error(m) => self.error(call, &m),
        }
    }

    pub(crate) fn debug(&self, message: &str) {
        self.log(FMI2_OK, Category::Calls, message);
    }
}
