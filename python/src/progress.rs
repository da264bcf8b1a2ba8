//! Progress callbacks from Python (`progress=` of `sweep`, `trials`, `simulate`): the engine
//! reports progress on the calling thread while Python is detached, and each report takes the
//! GIL back briefly to call `progress(done, total)`. The first exception the callback raises is
//! kept (as is a `KeyboardInterrupt` from Ctrl-C, checked at every report), no further calls are
//! made, the run stops (a sweep's or a campaign's workers take no
//! further item; a simulation ends at its next report), and the call raises it.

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

    /// Calls `progress(done, total)` (with the GIL), unless an earlier call failed, then
    /// checks for a signal (Ctrl-C: `KeyboardInterrupt`); `Break` once either has raised.
    pub(crate) fn report(&mut self, done: f64) -> std::ops::ControlFlow<()> {
        if self.failed.is_none() {
            let total = self.total;
            let callback = &self.callback;
            let outcome = Python::attach(|py| {
                if let Some(cb) = callback {
                    cb.call1(py, (done, total))?;
                }
                py.check_signals()
            });
            if let Err(e) = outcome {
                self.failed = Some(e);
            }
        }
        if self.failed() {
            std::ops::ControlFlow::Break(())
        } else {
            std::ops::ControlFlow::Continue(())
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
