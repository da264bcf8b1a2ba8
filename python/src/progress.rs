//! Progress callbacks from Python (`progress=` of `sweep`, `trials`, `simulate`): the engine
//! reports progress on the calling thread while Python is detached, and each report takes the
//! GIL back briefly to call `progress(done, total)`. The first exception the callback raises is
//! kept, no further calls are made, and the call raises it when the run is over.

use pyo3::prelude::*;

pub(crate) struct Progress {
    callback: Option<Py<PyAny>>,
    total: f64,
    failed: Option<PyErr>,
}

impl Progress {
    pub(crate) fn new(callback: Option<Py<PyAny>>, total: f64) -> Progress {
        Progress {
            callback,
            total,
            failed: None,
        }
    }

    /// Calls `progress(done, total)` (with the GIL), unless an earlier call failed.
    pub(crate) fn report(&mut self, done: f64) {
        let (Some(cb), None) = (&self.callback, &self.failed) else {
            return;
        };
        let total = self.total;
        if let Err(e) = Python::attach(|py| cb.call1(py, (done, total)).map(|_| ())) {
            self.failed = Some(e);
        }
    }

    /// Whether the callback has raised (the run should stop).
    pub(crate) fn failed(&self) -> bool {
        self.failed.is_some()
    }

    /// The callback's first exception, if it raised one.
    pub(crate) fn finish(self) -> PyResult<()> {
        match self.failed {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }
}
