//! `spinal replay RECORD --robot ROBOT.toml --video FILE`: a recorded run drawn again. The
//! record (`spinal sim --record R.csv --record-state`) has MuJoCo's `qpos[k]` every tick and the
//! feet's contacts; each frame is rendered from the recorded pose, as `spinal sim --video`
//! renders the live one (the same renderer, camera and overlay), with no physics run.

use std::io::Write;

use spinal_sim::body::BodySample;

use crate::args::ReplayArgs;
use crate::usage;

pub fn replay_cmd(a: ReplayArgs, stdout: &mut dyn Write, stderr: &mut dyn Write) -> i32 {
    let spec = match crate::cmd::sim::video_spec(&a.video) {
        Ok(Some(s)) => s,
        Ok(None) => {
            return usage(
                stderr,
                "`spinal replay` draws into a video: give `--video FILE.mp4` (or `.gif`)",
            );
        }
        Err(e) => return usage(stderr, &e),
    };
    let robot = match crate::robot_file::read(&a.robot) {
        Ok(r) => r,
        Err(e) => {
            let _ = writeln!(stderr, "error: {e}");
            return 1;
        }
    };
    let text = match std::fs::read_to_string(&a.record) {
        Ok(t) => t,
        Err(e) => {
            let _ = writeln!(stderr, "error: cannot read `{}`: {e}", a.record.display());
            return 1;
        }
    };
    let shown = a.record.display().to_string();
    let table = match spinal_runtime::csv::parse(&text, &shown) {
        Ok(t) => t,
        Err(e) => {
            let _ = writeln!(stderr, "error: {e}");
            return 1;
        }
    };
    if table.rows.is_empty() {
        let _ = writeln!(
            stderr,
            "error: {shown} has a header but no rows: the run recorded no tick"
        );
        return 1;
    }
    let column = |name: &str| table.header.iter().position(|h| h == name);
    let Some(t_col) = column("t") else {
        let _ = writeln!(
            stderr,
            "error: {shown} has no `t` column: it is not a `spinal sim --record` file"
        );
        return 1;
    };
    let qpos: Vec<usize> = (0..).map_while(|k| column(&format!("qpos[{k}]"))).collect();
    if qpos.is_empty() {
        let _ = writeln!(
            stderr,
            "error: {shown} has no `qpos[k]` columns: record the run with `spinal sim ... --record {shown} --record-state`"
        );
        return 1;
    }
    let contacts: Vec<Option<usize>> = robot
        .feet
        .iter()
        .map(|f| column(&format!("contact_{f}")))
        .collect();
    // As `spinal sim --video`: the clip ends with the run (frames due before its end).
    let end_s = table.rows.last().map_or(0.0, |r| r[t_col]);
    let mut spec = spec;
    spec.to_s = Some(spec.to_s.map_or(end_s, |t| t.min(end_s)));
    if spec.from_s >= end_s {
        return usage(
            stderr,
            &format!(
                "`--video-from {}`: the recorded run ends at {end_s:.3} s",
                spec.from_s
            ),
        );
    }
    let terrain = a.terrain.clone().unwrap_or_else(|| robot.terrain.clone());
    let xml = match robot.scene(&terrain, a.seed) {
        Ok(x) => x,
        Err(e) => {
            let _ = writeln!(stderr, "error: {}: {e}", a.robot.display());
            return 1;
        }
    };
    let mut film =
        match spinal_sim::video::VideoRecorder::start(&xml, &robot.torso, &robot.feet, &spec) {
            Ok(f) => f,
            Err(e) => {
                let _ = writeln!(stderr, "error: the video: {e}");
                return 1;
            }
        };
    let mut body = BodySample::default();
    for (row, line) in table.rows.iter().zip(&table.lines) {
        body.t = row[t_col];
        body.qpos.clear();
        body.qpos.extend(qpos.iter().map(|&k| row[k]));
        if let Some(bad) = body.qpos.iter().position(|x| !x.is_finite()) {
            let _ = writeln!(
                stderr,
                "error: {shown}:{line}: `qpos[{bad}]` is not a number"
            );
            return 1;
        }
        body.contact = contacts
            .iter()
            .map(|c| c.is_some_and(|k| row[k] != 0.0))
            .collect();
        film.observe(&body);
    }
    match film.finish() {
        Ok(summary) => {
            let _ = writeln!(
                stdout,
                "replayed     {shown}: {} ticks, {:.3} s\nvideo        {summary}",
                table.rows.len(),
                body.t
            );
            0
        }
        Err(e) => {
            let _ = writeln!(stderr, "error: the video: {e}");
            1
        }
    }
}
