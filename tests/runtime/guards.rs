//! Guards that are total: transforms, safe values, shared actuators, wrong-count frames, the
//! limp default, and a tick that never allocates.

#[allow(unused_imports)]
use super::*;

/// A one-joint backend that never allocates after construction: a fixed sensor value (NaN from
/// a given read on, not fresh before a given read), counters and last values instead of history.
pub(super) struct Quiet {
    pub(super) resources: Vec<Resource>,
    pub(super) value: f64,
    pub(super) nan_from: Option<u64>,
    pub(super) fresh_from: u64,
    pub(super) reads: u64,
    pub(super) writes: u64,
    /// The read count when the first command was written.
    pub(super) first_write_after_reads: Option<u64>,
    pub(super) last_written: f64,
    pub(super) safe_stops: u64,
    pub(super) last_safe: f64,
}

impl Quiet {
    pub(super) fn new(max_effort: f64) -> Quiet {
        Quiet {
            resources: vec![
                Resource {
                    name: "j0/position".into(),
                    kind: ResourceKind::Sensor,
                    unit: Some("rad".into()),
                    limit: None,
                },
                Resource {
                    name: "j0/effort".into(),
                    kind: ResourceKind::Command(CommandMode::Effort),
                    unit: Some("N*m".into()),
                    limit: Some((-max_effort, max_effort)),
                },
            ],
            value: 0.1,
            nan_from: None,
            fresh_from: 0,
            reads: 0,
            writes: 0,
            first_write_after_reads: None,
            last_written: f64::NAN,
            safe_stops: 0,
            last_safe: f64::NAN,
        }
    }
}

impl Hardware for Quiet {
    fn describe(&self) -> &[Resource] {
        &self.resources
    }
    fn configure(&mut self, _sensors: &[usize], _commands: &[usize]) -> Result<(), HwError> {
        Ok(())
    }
    fn read(&mut self, _t: f64, values: &mut [f64], fresh: &mut [bool]) -> Result<(), HwError> {
        let nan = self.nan_from.is_some_and(|n| self.reads >= n);
        let is_fresh = self.reads >= self.fresh_from;
        self.reads += 1;
        for (v, f) in values.iter_mut().zip(fresh.iter_mut()) {
            *v = if nan { f64::NAN } else { self.value };
            *f = is_fresh;
        }
        Ok(())
    }
    fn write(&mut self, _t: f64, commands: &[f64]) -> Result<(), HwError> {
        self.first_write_after_reads.get_or_insert(self.reads);
        self.writes += 1;
        self.last_written = commands[0];
        Ok(())
    }
    fn safe_stop(&mut self, commands: &[f64]) {
        self.safe_stops += 1;
        self.last_safe = commands[0];
    }
}

/// Counts heap allocations made on the current thread inside [`counting::count`] (the test
/// binary is shared: other threads are not counted).
pub(super) mod counting {
    use std::alloc::{GlobalAlloc, Layout, System};
    use std::cell::Cell;

    thread_local! {
        static ARMED: Cell<bool> = const { Cell::new(false) };
        static ALLOCS: Cell<u64> = const { Cell::new(0) };
        static FREES: Cell<u64> = const { Cell::new(0) };
    }

    fn note(which: &'static std::thread::LocalKey<Cell<u64>>) {
        // `try_with`: no panic while thread-locals are being torn down.
        if ARMED.try_with(Cell::get).unwrap_or(false) {
            let _ = which.try_with(|c| c.set(c.get() + 1));
        }
    }

    pub struct Counting;

    // SAFETY: every method forwards its arguments unchanged to the system allocator, which
    // upholds the `GlobalAlloc` contract; the counting touches only const-initialised
    // thread-locals without destructors, which never allocate.
    unsafe impl GlobalAlloc for Counting {
        unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
            note(&ALLOCS);
            // SAFETY: the caller's contract for `alloc` is passed on unchanged.
            unsafe { System.alloc(layout) }
        }
        unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
            note(&ALLOCS);
            // SAFETY: as for `alloc`.
            unsafe { System.alloc_zeroed(layout) }
        }
        unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
            note(&ALLOCS);
            // SAFETY: `ptr` and `layout` come from this allocator, i.e. from `System`.
            unsafe { System.realloc(ptr, layout, new_size) }
        }
        unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
            note(&FREES);
            // SAFETY: `ptr` and `layout` come from this allocator, i.e. from `System`.
            unsafe { System.dealloc(ptr, layout) }
        }
    }

    #[global_allocator]
    static GLOBAL: Counting = Counting;

    /// (allocations, deallocations) made by `f` on this thread, and its result.
    pub fn count<R>(f: impl FnOnce() -> R) -> (u64, u64, R) {
        ALLOCS.with(|c| c.set(0));
        FREES.with(|c| c.set(0));
        ARMED.with(|a| a.set(true));
        let r = f();
        ARMED.with(|a| a.set(false));
        (ALLOCS.with(Cell::get), FREES.with(Cell::get), r)
    }
}

#[test]
pub(super) fn nothing_allocates_in_tick_clean_faulting_or_latched() {
    // The counter itself works (a test that could not fail would prove nothing).
    let (allocs, _, v) = counting::count(|| vec![1u8; 64]);
    assert!(allocs >= 1 && v.len() == 64);
    // Waiting for the first fresh sample (reads 0..3), clean ticks, the faulting tick (input
    // NaN from read 100 on), 100 latched ticks.
    let mut c = circuit(HIP);
    let mut hw = Quiet::new(5.0);
    hw.fresh_from = 3;
    hw.nan_from = Some(100);
    let binding = bind(c.inputs(), c.outputs(), hw.describe(), &entries()).unwrap();
    let mut r = Runner::new(c.as_mut(), &mut hw, binding, lockstep(1000)).unwrap();
    let mut results = [true; 201];
    let (allocs, frees, ()) = counting::count(|| {
        for (k, ok) in results.iter_mut().enumerate() {
            *ok = r.tick(k as f64 * 0.001).is_ok();
        }
    });
    assert!(results[..100].iter().all(|&ok| ok) && !results[100..].iter().any(|&ok| ok));
    assert!(r.fault().is_some());
    drop(r);
    assert_eq!((allocs, frees), (0, 0), "heap traffic inside Runner::tick");
    assert_eq!((hw.writes, hw.safe_stops), (97, 101));
    // An output that becomes NaN (a fault found after the step), then latched ticks.
    let src = "circuit Bad { state n = 0  n(t+1) = n + 1  input theta = 0
                 output torque = if n >= 50 then log(-1) else 1 { limit -4..4, mode effort, safe 0 } }";
    let mut c = circuit(src);
    let mut hw = Quiet::new(5.0);
    let binding = bind(c.inputs(), c.outputs(), hw.describe(), &entries()).unwrap();
    let mut r = Runner::new(c.as_mut(), &mut hw, binding, lockstep(1000)).unwrap();
    let (allocs, frees, errs) = counting::count(|| {
        let mut errs = 0;
        for k in 0..150 {
            errs += usize::from(r.tick(k as f64 * 0.001).is_err());
        }
        errs
    });
    drop(r);
    assert_eq!((allocs, frees), (0, 0), "heap traffic inside Runner::tick");
    // Outputs see the updated `n`: NaN from tick 49 on (as in the test above).
    assert_eq!(errs, 101);
}

#[test]
pub(super) fn a_non_finite_transform_is_a_binding_error_naming_port_and_field() {
    let c = circuit(HIP);
    let hw = MockRobot::new(1, 5.0);
    let mut bad = entries();
    bad[1].scale = f64::NAN;
    bad[0].offset = f64::INFINITY;
    let text = match bind(c.inputs(), c.outputs(), hw.describe(), &bad) {
        Ok(_) => panic!("a NaN scale and an infinite offset were accepted"),
        Err(e) => e.join("\n"),
    };
    assert!(
        text.contains("output `torque`: `scale` is NaN") && text.contains("finite and non-zero"),
        "{text}"
    );
    assert!(text.contains("input `theta`: `offset` is inf"), "{text}");
    let mut zero = entries();
    zero[1].scale = 0.0;
    let text = bind(c.inputs(), c.outputs(), hw.describe(), &zero)
        .map(|_| String::new())
        .unwrap_or_else(|e| e.join("\n"));
    assert!(text.contains("output `torque`: `scale` is 0"), "{text}");
    // The CLI refuses such a manifest before anything moves.
    let dir = crate::support::scratch_dir("nanscale");
    let manifest = dir.join("nan.toml");
    std::fs::write(&manifest, "backend = \"mock\"\n[mock]\njoints = 1\n[[bind]]\nport = \"theta\"\nresource = \"j0/position\"\n[[bind]]\nport = \"torque\"\nresource = \"j0/effort\"\nscale = nan\n").unwrap();
    let (code, out, err) = crate::support::cli(&[
        "drive",
        "examples/hip.circuit",
        "--binding",
        manifest.to_str().unwrap(),
        "--lockstep",
        "--duration",
        "0.01",
    ]);
    let _ = std::fs::remove_dir_all(&dir);
    assert_eq!(code, 1, "{out}\n{err}");
    assert!(
        err.contains("nothing was started") && err.contains("output `torque`: `scale` is NaN"),
        "{err}"
    );
}

#[test]
pub(super) fn a_command_that_overflows_its_transform_faults_and_is_never_written() {
    // 1e300 passes the output guard (finite, no limit); scale 1e10 makes the raw command inf.
    let src = "circuit Huge { input theta = 0 { unit \"rad\" }
                 output torque = 1e300 { unit \"N*m\", mode effort, safe 0 } }";
    let mut c = circuit(src);
    let mut hw = MockRobot::new(1, 5.0);
    hw.keep_history = true;
    let mut e = entries();
    e[1].scale = 1e10;
    let binding = bind(c.inputs(), c.outputs(), hw.describe(), &e).expect("binding");
    let report = Runner::new(c.as_mut(), &mut hw, binding, lockstep(10))
        .expect("runner")
        .run(&|| false, &mut |_, _, _, _| {});
    assert!(
        hw.written.iter().flatten().all(|v| v.is_finite()),
        "a non-finite command was written: {:?}",
        hw.written
    );
    assert!(hw.safe_stops.iter().flatten().all(|v| v.is_finite()));
    let fault = report.fault.map(|f| f.to_string()).unwrap_or_default();
    assert!(
        fault.contains("`torque`") && fault.contains("inf") && fault.contains("tick 0"),
        "{fault:?}"
    );
}

#[test]
pub(super) fn a_safe_value_outside_the_limit_does_not_compile() {
    for (src, what) in [
        (
            "circuit S { input a = 0  output o = a { limit -2..2, mode effort, safe 10 } }",
            "`safe 10` is outside the port's limit -2..2",
        ),
        (
            "circuit S { input a = 0  output o = a { safe -3, limit -2..2 } }",
            "`safe -3` is outside the port's limit -2..2",
        ),
        (
            "circuit S { input a = 0  output o = a { mode effort, limit 1..2, safe limp } }",
            "`safe limp` sends 0, outside the port's limit 1..2",
        ),
        (
            "circuit S { input a = 0  output o = a { limit 1..2 } }",
            "the default `safe limp` sends 0, outside the port's limit 1..2",
        ),
    ] {
        match crate::support::compile_src(src) {
            Ok(_) => panic!("compiled: {src}"),
            Err(text) => {
                assert!(text.contains("error[E0315]"), "{text}");
                assert!(text.contains(what), "{text}");
            }
        }
    }
    // Inside the limit, and position ports whose limp holds the last good position: fine.
    for src in [
        "circuit S { input a = 0  output o = a { limit -2..2, mode effort, safe 2 } }",
        "circuit S { input a = 0  output o = a { limit 1..2, mode position } }",
    ] {
        crate::support::compile_src(src).unwrap_or_else(|e| panic!("{src}\n{e}"));
    }
}

/// A circuit written by hand (the runtime must not trust the compiler's checks).
pub(super) struct Passthrough {
    inputs: Vec<spinal_runtime::PortInfo>,
    outputs: Vec<spinal_runtime::PortInfo>,
}

impl Passthrough {
    pub(super) fn new(limit: Option<(f64, f64)>, safe: SafePolicy) -> Passthrough {
        let port = |name: &str, meta| spinal_runtime::PortInfo {
            name: name.into(),
            kind: spinal_runtime::PortKind::Num,
            default: 0.0,
            meta,
        };
        Passthrough {
            inputs: vec![port(
                "theta",
                spinal_runtime::PortMeta {
                    unit: Some("rad".into()),
                    ..Default::default()
                },
            )],
            outputs: vec![port(
                "torque",
                spinal_runtime::PortMeta {
                    unit: Some("N*m".into()),
                    mode: CommandMode::Effort,
                    limit,
                    safe,
                    ..Default::default()
                },
            )],
        }
    }
}

impl Circuit for Passthrough {
    fn inputs(&self) -> &[spinal_runtime::PortInfo] {
        &self.inputs
    }
    fn outputs(&self) -> &[spinal_runtime::PortInfo] {
        &self.outputs
    }
    fn params(&self) -> &[spinal_runtime::PortInfo] {
        &[]
    }
    fn param_values(&self) -> &[f64] {
        &[]
    }
    fn set_param(&mut self, _: usize, _: f64) {}
    fn reset(&mut self) {}
    fn step(&mut self, inputs: &[f64], outputs: &mut [f64]) {
        outputs[0] = inputs[0];
    }
    fn check_finite(&self) -> Result<(), spinal_runtime::StepError> {
        Ok(())
    }
}

#[test]
pub(super) fn a_safe_value_the_port_or_actuator_cannot_take_is_a_binding_error() {
    let hw = MockRobot::new(1, 5.0);
    // `safe 10` with `limit -2..2` (the review's repro, built by hand past the compiler).
    let c = Passthrough::new(Some((-2.0, 2.0)), SafePolicy::Value(10.0));
    let text = bind(c.inputs(), c.outputs(), hw.describe(), &entries())
        .map(|_| String::new())
        .unwrap_or_else(|e| e.join("\n"));
    assert!(
        text.contains("output `torque`: its safe value 10 is outside its limit -2..2"),
        "{text:?}"
    );
    // No port limit, but the ±5 actuator cannot take 10 (nor 3 scaled by 2).
    let c = Passthrough::new(None, SafePolicy::Value(10.0));
    let text = bind(c.inputs(), c.outputs(), hw.describe(), &entries())
        .map(|_| String::new())
        .unwrap_or_else(|e| e.join("\n"));
    assert!(
        text.contains("its safe value 10 maps to 10, outside `j0/effort`'s limit -5..5"),
        "{text:?}"
    );
    let c = Passthrough::new(None, SafePolicy::Value(3.0));
    let mut e = entries();
    e[1].scale = 2.0;
    let text = bind(c.inputs(), c.outputs(), hw.describe(), &e)
        .map(|_| String::new())
        .unwrap_or_else(|e| e.join("\n"));
    assert!(
        text.contains("its safe value 3 maps to 6, outside `j0/effort`'s limit -5..5"),
        "{text:?}"
    );
    // What a safe stop sends is inside both.
    let mut c = Passthrough::new(Some((-2.0, 2.0)), SafePolicy::Value(1.5));
    let mut hw = MockRobot::new(1, 5.0);
    let binding = bind(c.inputs(), c.outputs(), hw.describe(), &entries()).unwrap();
    Runner::new(&mut c, &mut hw, binding, lockstep(5))
        .unwrap()
        .run(&|| false, &mut |_, _, _, _| {});
    assert_eq!(hw.safe_stops, vec![vec![1.5]]);
}

#[test]
pub(super) fn two_outputs_on_one_actuator_is_a_binding_error() {
    let c = circuit(
        "circuit Two { input theta = 0 { unit \"rad\" }  param k = 1 { unit \"N*m/rad\" }
           output a = k * theta { unit \"N*m\", mode effort }
           output b = -k * theta { unit \"N*m\", mode effort } }",
    );
    let hw = MockRobot::new(2, 5.0);
    let shared = vec![
        BindEntry::new("theta", "j0/position"),
        BindEntry::new("a", "j0/effort"),
        BindEntry::new("b", "j0/effort"),
    ];
    let text = bind(c.inputs(), c.outputs(), hw.describe(), &shared)
        .map(|_| String::new())
        .unwrap_or_else(|e| e.join("\n"));
    assert!(
        text.contains("outputs `a` and `b` are both bound to `j0/effort`"),
        "{text:?}"
    );
    // One sensor may feed several inputs; separate actuators are fine.
    let ok = vec![
        BindEntry::new("theta", "j0/position"),
        BindEntry::new("a", "j0/effort"),
        BindEntry::new("b", "j1/effort"),
    ];
    bind(c.inputs(), c.outputs(), hw.describe(), &ok).expect("separate actuators");
}

#[test]
pub(super) fn a_state_frame_with_the_wrong_count_is_never_fresh() {
    let c = circuit(HIP);
    let schema = spinal_runtime::schema_hash(c.inputs(), c.outputs());
    // decode: a state frame with n = 0 where one value is expected is a length error.
    let mut frame = Vec::new();
    udp::encode(&mut frame, schema, 7, 0, &[]);
    let mut out = [0.0; 4];
    assert_eq!(
        udp::decode(&frame, schema, Some(1), &mut out),
        Err(udp::Reject::Length)
    );
    // A robot that answers polls properly but every command with an empty state frame: the
    // input goes stale (`stale 0.005`), every such frame is counted as rejected.
    let fake = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
    fake.set_read_timeout(Some(std::time::Duration::from_millis(200)))
        .unwrap();
    let addr = fake.local_addr().unwrap();
    let robot = std::thread::spawn(move || {
        let (mut buf, mut tx, mut cmd) = ([0u8; 1024], Vec::new(), [0.0; 8]);
        let mut answered = 0u32;
        while let Ok((len, from)) = fake.recv_from(&mut buf) {
            let Ok(h) = udp::decode(&buf[..len], schema, None, &mut cmd) else {
                continue;
            };
            let values: &[f64] = if h.n == 0 { &[0.1] } else { &[] };
            udp::encode(&mut tx, schema, h.seq, 0, values);
            let _ = fake.send_to(&tx, from);
            answered += 1;
        }
        answered
    });
    let mut c = circuit(HIP);
    let mock = MockRobot::new(1, 5.0);
    let binding = bind(c.inputs(), c.outputs(), mock.describe(), &entries()).unwrap();
    let mut hw = UdpRobot::new(
        mock.describe().to_vec(),
        "127.0.0.1:0",
        &addr.to_string(),
        schema,
        std::time::Duration::from_millis(50),
    )
    .unwrap();
    let report = Runner::new(c.as_mut(), &mut hw, binding, lockstep(100))
        .unwrap()
        .run(&|| false, &mut |_, _, _, _| {});
    let stats = hw.stats;
    drop(hw);
    assert!(robot.join().unwrap() > 0);
    match &report.fault {
        Some(Fault::Stale { port, tick, .. }) => {
            assert_eq!(&**port, "theta");
            // Fresh only at tick 0 (the poll's answer); stale once older than 5 ms.
            assert_eq!(*tick, 6, "{report}");
        }
        other => panic!("expected a stale fault, got {other:?}\n{report}"),
    }
    assert_eq!(stats.received, 1, "only the poll's answer: {stats:?}");
    assert!(stats.rejected_length >= 6, "{stats:?}");
}

#[test]
pub(super) fn outputs_default_to_safe_limp_unless_they_command_a_position() {
    let c = circuit(
        "circuit D { input a = 0
           output e = a { mode effort }
           output v = a { mode velocity }
           output p = a { mode position }
           output raw = a
           output h = a { mode effort, safe hold } }",
    );
    let safe: Vec<(String, SafePolicy)> = c
        .outputs()
        .iter()
        .map(|p| (p.name.clone(), p.meta.safe))
        .collect();
    assert_eq!(
        safe,
        vec![
            ("e".to_string(), SafePolicy::Limp),
            ("v".to_string(), SafePolicy::Limp),
            ("p".to_string(), SafePolicy::Hold),
            ("raw".to_string(), SafePolicy::Limp),
            ("h".to_string(), SafePolicy::Hold),
        ]
    );
    // An effort output without `safe`: a fault sends zero effort, not the last torque.
    let src = "circuit Bad { state n = 0  n(t+1) = n + 1  input theta = 0
                 output torque = if n >= 3 then log(-1) else 1.5 { limit -4..4, mode effort } }";
    let mut c = circuit(src);
    let mut hw = MockRobot::new(1, 5.0);
    let report = run(c.as_mut(), &mut hw, lockstep(10));
    assert!(report.fault.is_some());
    assert_eq!(hw.safe_stops, vec![vec![0.0]]);
}

#[test]
pub(super) fn the_actuators_limit_holds_where_the_port_states_none() {
    // No `limit` on the port; the mock joint takes at most 5 N m.
    let src = "circuit Big { input theta = 0 { unit \"rad\" }
                 output torque = 100 { unit \"N*m\", mode effort, safe 0 } }";
    let mut c = circuit(src);
    let mut hw = MockRobot::new(1, 5.0);
    hw.keep_history = true;
    let binding = bind(c.inputs(), c.outputs(), hw.describe(), &entries()).expect("binding");
    let mut sent = Vec::new();
    let report = Runner::new(c.as_mut(), &mut hw, binding, lockstep(10))
        .expect("runner")
        .run(&|| false, &mut |_, _, _, s| sent.extend(s.map(|s| s[0])));
    assert!(report.fault.is_none(), "{report}");
    assert!(!hw.written.is_empty());
    assert!(
        hw.written.iter().flatten().all(|&v| v == 5.0),
        "{:?}",
        hw.written
    );
    assert!(
        sent.iter().take(10).all(|&v| v == 5.0),
        "the record shows what was sent: {sent:?}"
    );
}
