//! `backend = "zenoh"`: a [`Hardware`] whose robot publishes its joint states and takes joint
//! commands as ROS 2 `sensor_msgs/msg/JointState` over Zenoh (the topic map is in
//! [`crate::topics`]). Per tick: wait (up to `timeout`) for a state sample newer than the last
//! tick's, then publish one command message per command mode in use. A tick without a new
//! sample delivers nothing fresh, so the ports' `stale` guard sees the robot go quiet.

use std::sync::{Arc, Condvar, Mutex};
use std::time::{Duration, Instant};

use spinal_runtime::CommandMode;
use spinal_runtime::dynamixel::budget::Latency;
use spinal_runtime::hal::{Hardware, HwError, Resource};
use zenoh::Wait;

use crate::cdr::{self, JointState};
use crate::topics::{self, JOINT_STATE, STRING};
use crate::{Joint, Options};

#[derive(Default)]
struct Latest {
    /// Samples accepted so far; a tick's reading is fresh when this moved.
    seq: u64,
    msg: JointState,
    /// When the last accepted sample arrived.
    at: Option<Instant>,
    rejected: u64,
    last_rejection: String,
}

struct Inbox {
    latest: Mutex<Latest>,
    arrived: Condvar,
}

pub struct ZenohRobot {
    opts: Options,
    joints: Vec<Joint>,
    resources: Vec<Resource>,
    session: zenoh::Session,
    _subscriber: zenoh::pubsub::Subscriber<()>,
    commands_out: zenoh::pubsub::Publisher<'static>,
    diagnostics: zenoh::pubsub::Publisher<'static>,
    inbox: Arc<Inbox>,
    state_key: String,
    /// Configured sensors (joint, field) and commands (joint).
    sensors: Vec<(usize, usize)>,
    commands: Vec<usize>,
    seen: u64,
    last: Vec<f64>,
    sequence: i64,
    gid: [u8; 16],
    buf: Vec<u8>,
    pub stats: Stats,
}

#[derive(Clone, Debug, Default)]
pub struct Stats {
    pub states: u64,
    pub timeouts: u64,
    pub commands: u64,
    /// From publishing a tick's commands to the arrival of the next state sample: the round
    /// trip of a robot that answers each command.
    pub round_trip: Latency,
    sent_at: Option<Instant>,
}

fn zerr(what: &str, e: impl std::fmt::Display) -> HwError {
    HwError(format!("zenoh: {what}: {e}"))
}

fn now_ns() -> i64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as i64)
}

impl ZenohRobot {
    /// Opens the session (peer or client mode, TCP endpoints, no multicast scouting), subscribes
    /// to the state topic and declares the command and diagnostics publishers.
    pub fn open(opts: Options, joints: Vec<Joint>) -> Result<ZenohRobot, HwError> {
        crate::check(&opts, &joints).map_err(HwError)?;
        let mut config = zenoh::Config::default();
        let json = |v: &[String]| {
            let quoted: Vec<String> = v.iter().map(|e| format!("\"{e}\"")).collect();
            format!("[{}]", quoted.join(","))
        };
        let set = |c: &mut zenoh::Config, k: &str, v: &str| {
            c.insert_json5(k, v)
                .map_err(|e| zerr(&format!("config `{k}`"), e))
        };
        set(&mut config, "mode", &format!("\"{}\"", opts.mode))?;
        set(&mut config, "connect/endpoints", &json(&opts.connect))?;
        set(&mut config, "listen/endpoints", &json(&opts.listen))?;
        set(&mut config, "scouting/multicast/enabled", "false")?;
        let session = zenoh::open(config)
            .wait()
            .map_err(|e| zerr("cannot open a session", e))?;
        let state_key = topics::key(opts.domain, &opts.namespace, &opts.state_topic, JOINT_STATE);
        let command_key = topics::key(
            opts.domain,
            &opts.namespace,
            &opts.command_topic,
            JOINT_STATE,
        );
        let diag_key = topics::key(
            opts.domain,
            &opts.namespace,
            &opts.diagnostics_topic,
            STRING,
        );
        let inbox = Arc::new(Inbox {
            latest: Mutex::new(Latest::default()),
            arrived: Condvar::new(),
        });
        let sink = Arc::clone(&inbox);
        let subscriber = session
            .declare_subscriber(state_key.clone())
            .callback(move |sample| {
                let bytes = sample.payload().to_bytes();
                let decoded = JointState::decode(&bytes);
                let mut l = sink.latest.lock().unwrap_or_else(|e| e.into_inner());
                match decoded {
                    Ok(m) => {
                        l.msg = m;
                        l.seq += 1;
                        l.at = Some(Instant::now());
                    }
                    Err(e) => {
                        l.rejected += 1;
                        l.last_rejection = e;
                    }
                }
                drop(l);
                sink.arrived.notify_all();
            })
            .wait()
            .map_err(|e| zerr("cannot subscribe to the state topic", e))?;
        let commands_out = session
            .declare_publisher(command_key)
            .wait()
            .map_err(|e| zerr("cannot publish the command topic", e))?;
        let diagnostics = session
            .declare_publisher(diag_key)
            .wait()
            .map_err(|e| zerr("cannot publish the diagnostics topic", e))?;
        let gid = session.zid().to_le_bytes();
        Ok(ZenohRobot {
            resources: crate::resources(&joints),
            joints,
            opts,
            session,
            _subscriber: subscriber,
            commands_out,
            diagnostics,
            inbox,
            state_key,
            sensors: Vec::new(),
            commands: Vec::new(),
            seen: 0,
            last: Vec::new(),
            sequence: 0,
            gid,
            buf: Vec::with_capacity(1024),
            stats: Stats::default(),
        })
    }

    /// Waits until `deadline` for a state sample newer than `seen`.
    fn await_state(&mut self, deadline: Instant) -> Option<JointState> {
        let mut l = self.inbox.latest.lock().unwrap_or_else(|e| e.into_inner());
        loop {
            if l.seq > self.seen {
                self.seen = l.seq;
                if let (Some(sent), Some(at)) = (self.stats.sent_at.take(), l.at)
                    && at >= sent
                {
                    self.stats.round_trip.record(at - sent);
                }
                return Some(l.msg.clone());
            }
            let now = Instant::now();
            if now >= deadline {
                return None;
            }
            l = self
                .inbox
                .arrived
                .wait_timeout(l, deadline - now)
                .unwrap_or_else(|e| e.into_inner())
                .0;
        }
    }

    fn publish_commands(&mut self, commands: &[f64]) -> Result<(), HwError> {
        let (sec, nanosec) = {
            let ns = now_ns();
            ((ns / 1_000_000_000) as i32, (ns % 1_000_000_000) as u32)
        };
        for mode in [
            CommandMode::Position,
            CommandMode::Velocity,
            CommandMode::Effort,
        ] {
            let mut m = JointState {
                sec,
                nanosec,
                ..Default::default()
            };
            for (j, &k) in self.commands.iter().enumerate() {
                if self.joints[k].mode == mode {
                    m.name.push(self.joints[k].name.clone());
                    match mode {
                        CommandMode::Position => m.position.push(commands[j]),
                        CommandMode::Velocity => m.velocity.push(commands[j]),
                        _ => m.effort.push(commands[j]),
                    }
                }
            }
            if m.name.is_empty() {
                continue;
            }
            m.encode(&mut self.buf);
            self.sequence += 1;
            let att = topics::attachment(self.sequence, now_ns(), &self.gid);
            self.commands_out
                .put(self.buf.clone())
                .attachment(att.to_vec())
                .wait()
                .map_err(|e| zerr("cannot publish a command", e))?;
            self.stats.commands += 1;
        }
        self.stats.sent_at = Some(Instant::now());
        Ok(())
    }

    fn publish_text(&mut self, text: &str) {
        cdr::encode_string(text, &mut self.buf);
        self.sequence += 1;
        let att = topics::attachment(self.sequence, now_ns(), &self.gid);
        let _ = self
            .diagnostics
            .put(self.buf.clone())
            .attachment(att.to_vec())
            .wait();
    }
}

impl Hardware for ZenohRobot {
    fn describe(&self) -> &[Resource] {
        &self.resources
    }

    fn configure(&mut self, sensors: &[usize], commands: &[usize]) -> Result<(), HwError> {
        let c = spinal_runtime::joint_resources::configured(&self.resources, sensors, commands)?;
        (self.sensors, self.commands) = (c.sensors, c.commands);
        self.last = vec![0.0; sensors.len()];
        Ok(())
    }

    /// Waits for the robot's first state sample (nothing is published before it), and checks
    /// that it names every joint the binding reads.
    fn activate(&mut self) -> Result<(), HwError> {
        let first = self
            .await_state(Instant::now() + self.opts.wait_for_robot)
            .ok_or_else(|| {
                let l = self.inbox.latest.lock().unwrap_or_else(|e| e.into_inner());
                let why = if l.rejected > 0 {
                    format!(
                        "; {} samples were rejected, the last: {}",
                        l.rejected, l.last_rejection
                    )
                } else {
                    String::new()
                };
                HwError(format!(
                    "no joint state on `{}` within {} s{why}; no command was sent",
                    self.state_key,
                    self.opts.wait_for_robot.as_secs_f64()
                ))
            })?;
        for &(k, _) in &self.sensors {
            let n = &self.joints[k].name;
            if !first.name.contains(n) {
                return Err(HwError(format!(
                    "the robot's joint states have no joint `{n}` (they have: {}); no command was sent",
                    first.name.join(", ")
                )));
            }
        }
        // The first sample is the first tick's reading.
        self.seen -= 1;
        Ok(())
    }

    fn read(&mut self, _t: f64, values: &mut [f64], fresh: &mut [bool]) -> Result<(), HwError> {
        let got = self.await_state(Instant::now() + self.opts.timeout);
        match &got {
            Some(_) => self.stats.states += 1,
            None => self.stats.timeouts += 1,
        }
        for (i, &(k, field)) in self.sensors.iter().enumerate() {
            fresh[i] = false;
            if let Some(m) = &got
                && let Some(at) = m.name.iter().position(|n| *n == self.joints[k].name)
            {
                let arr = match field {
                    0 => &m.position,
                    1 => &m.velocity,
                    _ => &m.effort,
                };
                if let Some(&v) = arr.get(at) {
                    self.last[i] = v;
                    fresh[i] = true;
                }
            }
            values[i] = self.last[i];
        }
        Ok(())
    }

    fn write(&mut self, _t: f64, commands: &[f64]) -> Result<(), HwError> {
        self.publish_commands(commands)
    }

    fn safe_stop(&mut self, commands: &[f64]) {
        let _ = self.publish_commands(commands);
    }

    fn warnings(&self, rate_hz: f64) -> Vec<String> {
        let period = Duration::from_secs_f64(1.0 / rate_hz);
        if self.opts.timeout >= period {
            vec![format!(
                "the state wait (`timeout_us` = {}) is not shorter than the period ({} us at {rate_hz} Hz): each tick without a state sample will also overrun",
                self.opts.timeout.as_micros(),
                period.as_micros()
            )]
        } else {
            Vec::new()
        }
    }

    fn report(&mut self, text: &str) {
        self.publish_text(text);
    }

    fn deactivate(&mut self) {
        let _ = self.session.close().wait();
    }

    fn status(&self) -> String {
        let l = self.inbox.latest.lock().unwrap_or_else(|e| e.into_inner());
        let q = |x| {
            self.stats
                .round_trip
                .quantile_us(x)
                .map_or("-".into(), |v| v.to_string())
        };
        format!(
            "zenoh        {} states, {} ticks without one, {} rejected; {} command messages on `{}`\n\
             round trip   median {} us, p99 {} us (commands published to the next state)",
            self.stats.states,
            self.stats.timeouts,
            l.rejected,
            self.stats.commands,
            topics::key(
                self.opts.domain,
                &self.opts.namespace,
                &self.opts.command_topic,
                JOINT_STATE
            ),
            q(0.5),
            q(0.99)
        )
    }
}
