//! [`JitCircuit`]: a running instance of JIT-compiled code over its own buffers; a specialised
//! instance compiles again when a parameter changes.

use std::sync::Arc;

use spinal_runtime::{Circuit as CircuitTrait, PortInfo, RunStop, StepError, Steps};

use super::aligned::AlignedBuf;
use super::{
    JitCode, LayoutFingerprint, LayoutMismatch, Specialization, check_layout, compile_for,
};
use crate::check::Checked;
use crate::layout::Layout;

/// A running instance of JIT-compiled code.
pub struct JitCircuit {
    code: Arc<JitCode>,
    checked: Arc<Checked>,
    layout: Arc<Layout>,
    /// Parameters, then the hoisted values `prepare` computes. The buffers the code runs over
    /// start on cache lines ([`AlignedBuf`]), so the vector loops' loads are placed the same
    /// way in every process.
    params: AlignedBuf,
    pinned: Vec<Option<f64>>,
    state: AlignedBuf,
    inputs: AlignedBuf,
    outputs: AlignedBuf,
    scratch: Vec<f64>,
    /// The state at the start of the block [`CircuitTrait::run`] is in: the way back to find
    /// the exact step of a non-finite value.
    snapshot: Vec<f64>,
}

/// Steps per call of the compiled `run`. Its snapshot costs one copy of the state per block.
const RUN_BLOCK: usize = 1024;

impl JitCircuit {
    /// An instance of `code` over `checked` and `layout`, which must be the ones the code was
    /// compiled for (the same or an equal checked circuit, the same [`LayoutFingerprint`]);
    /// the buffers get exactly the compiled-for sizes.
    pub fn new(
        code: Arc<JitCode>,
        checked: Arc<Checked>,
        layout: Arc<Layout>,
    ) -> Result<JitCircuit, LayoutMismatch> {
        let given = LayoutFingerprint::of(&checked, &layout, code.n_hoisted, code.n_scratch);
        if given != code.fingerprint || check_layout(&checked, &layout).is_err() {
            return Err(LayoutMismatch {
                compiled_for: code.fingerprint,
                given,
                other_circuit: None,
            });
        }
        // Equal checked IR (what the compile cache compares) is the same circuit.
        if !Arc::ptr_eq(&code.checked, &checked) && *code.checked != *checked {
            return Err(LayoutMismatch {
                compiled_for: code.fingerprint,
                given,
                other_circuit: Some(Box::new((
                    code.checked.ir().name.clone(),
                    checked.ir().name.clone(),
                ))),
            });
        }
        let n_params = checked.ir().params.len();
        let fp = code.fingerprint;
        let mut c = JitCircuit {
            params: AlignedBuf::zeroed(fp.params),
            pinned: vec![None; n_params],
            state: AlignedBuf::zeroed(fp.state),
            inputs: AlignedBuf::from_slice(
                &layout.inputs.iter().map(|i| i.default).collect::<Vec<_>>(),
            ),
            outputs: AlignedBuf::zeroed(fp.outputs),
            scratch: Vec::new(),
            snapshot: vec![0.0; fp.state],
            code,
            checked,
            layout,
        };
        c.reset();
        Ok(c)
    }

    pub fn code(&self) -> &Arc<JitCode> {
        &self.code
    }

    pub fn state(&self) -> &[f64] {
        &self.state[..self.layout.n_state]
    }

    /// One step on the instance's own input and output buffers (no copies), for runners and
    /// benchmarks that keep their data in the instance: set inputs with [`Self::inputs_mut`],
    /// read results with [`Self::outputs_buf`].
    #[inline]
    pub fn step_in_place(&mut self) {
        // SAFETY: every buffer has the length the code was compiled for: `state` has
        // `layout.n_state` slots plus the loop scratch, `inputs` one per input, `outputs` one per
        // output and probe, `params` the parameters plus the hoisted slots. The code only
        // indexes within these (delay positions are clamped to the buffer) and keeps no pointer.
        unsafe {
            (self.code.step)(
                self.state.as_mut_ptr(),
                self.inputs.as_ptr(),
                self.outputs.as_mut_ptr(),
                self.params.as_ptr(),
            );
        }
    }

    /// Specialised code folds the parameter values in: when they changed, compile again for
    /// the new ones (same plan, same buffers: the fingerprint cannot change).
    fn respecialize(&mut self) {
        let n = self.pinned.len();
        let Some(was) = &self.code.specialized_for else {
            return;
        };
        // Free parameters are loads: only a folded one that changed needs new code.
        let same = was
            .values
            .iter()
            .zip(&was.free)
            .zip(&self.params[..n])
            .all(|((a, free), b)| *free || a.to_bits() == b.to_bits());
        if same {
            return;
        }
        let spec = Specialization {
            values: self.params[..n].to_vec(),
            free: was.free.clone(),
        };
        match compile_for(&self.checked, &self.layout, &self.code.opts, Some(spec)) {
            Ok(code) if code.fingerprint == self.code.fingerprint => self.code = Arc::new(code),
            // Checked IR always compiles, and the plan does not depend on values.
            Ok(_) => unreachable!("a respecialised compilation changed the buffer layout"),
            Err(e) => unreachable!("respecialising compiled code failed: {e}"),
        }
    }

    pub fn inputs_mut(&mut self) -> &mut [f64] {
        &mut self.inputs
    }

    pub fn outputs_buf(&self) -> &[f64] {
        &self.outputs
    }

    fn recompute_params(&mut self) {
        let n = self.pinned.len();
        crate::params::compute(
            &self.checked,
            &self.pinned,
            &mut self.params[..n],
            &mut self.scratch,
        );
        self.respecialize();
        // SAFETY: `prepare` reads `params[..n_params]` and writes `params[n_params..]`; the buffer
        // has exactly `n_params + n_hoisted` elements, the layout `prepare` was compiled for.
        unsafe { (self.code.prepare)(self.params.as_mut_ptr()) };
    }
}

impl CircuitTrait for JitCircuit {
    fn inputs(&self) -> &[PortInfo] {
        &self.layout.inputs
    }
    fn outputs(&self) -> &[PortInfo] {
        &self.layout.outputs
    }
    fn params(&self) -> &[PortInfo] {
        &self.layout.params
    }
    fn param_values(&self) -> &[f64] {
        &self.params[..self.pinned.len()]
    }
    fn set_param(&mut self, index: usize, value: f64) {
        if let Some(p) = self.pinned.get_mut(index) {
            *p = Some(value);
        }
        self.recompute_params();
    }
    fn reset(&mut self) {
        self.recompute_params();
        let ir = self.checked.ir();
        let n = self.pinned.len();
        self.state.iter_mut().for_each(|s| *s = 0.0);
        for (s, st) in ir.states.iter() {
            self.state[self.layout.state_slot[s] as usize] =
                crate::params::eval_static(ir, st.init, &self.params[..n], &mut self.scratch);
        }
        for (d, dl) in ir.delays.iter() {
            let v = crate::params::eval_static(ir, dl.init, &self.params[..n], &mut self.scratch);
            let h = self.layout.delay_head[d] as usize;
            self.state[h] = 0.0;
            self.state[h + 1..h + 1 + dl.len as usize]
                .iter_mut()
                .for_each(|x| *x = v);
        }
    }
    fn step(&mut self, inputs: &[f64], outputs: &mut [f64]) {
        if inputs.len() == self.inputs.len() && outputs.len() == self.outputs.len() {
            // SAFETY: the caller's buffers have exactly the compiled-for lengths (checked just
            // above); `state` and `params` are the instance's own, sized as in `new`.
            unsafe {
                (self.code.step)(
                    self.state.as_mut_ptr(),
                    inputs.as_ptr(),
                    outputs.as_mut_ptr(),
                    self.params.as_ptr(),
                );
            }
            return;
        }
        let n_in = self.inputs.len().min(inputs.len());
        self.inputs[..n_in].copy_from_slice(&inputs[..n_in]);
        self.step_in_place();
        let n_out = outputs.len().min(self.outputs.len());
        outputs[..n_out].copy_from_slice(&self.outputs[..n_out]);
    }
    fn run(&mut self, s: Steps<'_>) -> Result<(), RunStop> {
        let (n_in, n_out) = (self.inputs.len(), self.outputs.len());
        spinal_runtime::check_steps(&s, n_in, n_out)?;
        let Steps {
            steps,
            inputs,
            in_stride,
            trace,
        } = s;
        let mut t = 0;
        while t < steps {
            let n = (steps - t).min(RUN_BLOCK);
            let inputs = &inputs[t * in_stride..];
            let trace = &mut trace[t * n_out..];
            self.snapshot.copy_from_slice(&self.state);
            // SAFETY: `state` and `params` are the instance's own, sized as compiled for;
            // `check_steps` showed that `inputs` holds `(n - 1) * in_stride + n_in` values from
            // here and `trace` `n * n_out` (the remaining steps are at least `n`), which is
            // what `n` steps read and write; the code keeps no pointer.
            let bad = unsafe {
                (self.code.run)(
                    self.state.as_mut_ptr(),
                    inputs.as_ptr(),
                    in_stride,
                    trace.as_mut_ptr(),
                    self.params.as_ptr(),
                    n,
                )
            };
            if bad != 0 {
                // Some step of the block held a non-finite value: again from the block's start,
                // one step at a time, to name the step and the slot.
                self.state.copy_from_slice(&self.snapshot);
                let block = Steps {
                    steps: n,
                    inputs,
                    in_stride,
                    trace,
                };
                spinal_runtime::run_step_by_step(self, block).map_err(|e| match e {
                    RunStop::NonFinite { step, error } => RunStop::NonFinite {
                        step: t + step,
                        error,
                    },
                    other => other,
                })?;
            }
            t += n;
        }
        Ok(())
    }
    fn state_names(&self) -> &spinal_runtime::SlotNames {
        &self.layout.slot_names
    }
    fn state_values(&self) -> &[f64] {
        &self.state[..self.layout.n_state]
    }
    fn set_state_value(&mut self, slot: usize, value: f64) {
        if slot < self.layout.n_state {
            self.state[slot] = value;
        }
    }
    fn check_finite(&self) -> Result<(), StepError> {
        // Only the layout's slots: the loop scratch after them mirrors committed states.
        let n = self.layout.n_state;
        match self.state[..n].iter().position(|v| !v.is_finite()) {
            None => Ok(()),
            Some(i) => Err(StepError {
                variable: self.layout.slot_names.name(i),
                value: self.state[i],
            }),
        }
    }
}
