//! Issue 31: `spinal sim --video`, rendered headless (Mesa's software EGL), in lockstep with the
//! run. A 2 s clip of the quadruped has the expected frame count as a GIF and as an MP4, the
//! robot is in the picture and walks across it in the direction of travel, and the report and
//! record are those of the run without a video.

use crate::support::{cli, root, scratch_dir};
use spinal_sim::render::{CameraSpec, SceneRenderer};

const QUADRUPED: &str = "circuits/robots/kimura_quadruped.circuit";
const ROBOT: &str = "robots/quadruped/robot.toml";

/// The robot file's full path (robot files are read from the working folder).
fn robot() -> String {
    root().join(ROBOT).display().to_string()
}

/// The frames of a GIF as RGB (the palette applied).
fn gif_frames(path: &std::path::Path) -> (u32, u32, Vec<Vec<u8>>) {
    let mut opts = gif::DecodeOptions::new();
    opts.set_color_output(gif::ColorOutput::RGBA);
    let mut d = opts.read_info(std::fs::File::open(path).unwrap()).unwrap();
    let (w, h) = (d.width() as u32, d.height() as u32);
    let mut frames = Vec::new();
    while let Some(f) = d.read_next_frame().unwrap() {
        assert_eq!(
            (f.width as u32, f.height as u32),
            (w, h),
            "every frame is whole"
        );
        assert_eq!(f.delay, 4, "25 fps: 4 hundredths a frame");
        frames.push(
            f.buffer
                .chunks_exact(4)
                .flat_map(|p| [p[0], p[1], p[2]])
                .collect(),
        );
    }
    (w, h, frames)
}

/// Mean column of the pixels that differ clearly from `empty` (above the overlay strip), and
/// how many there are.
fn robot_pixels(frame: &[u8], empty: &[u8], w: u32, h: u32) -> (f64, usize) {
    let rows = h - spinal_sim_strip_rows(h);
    let (mut sum, mut n) = (0.0, 0usize);
    for y in 0..rows {
        for x in 0..w {
            let i = 3 * (y * w + x) as usize;
            let d: i32 = (0..3)
                .map(|k| (frame[i + k] as i32 - empty[i + k] as i32).abs())
                .sum();
            if d > 60 {
                sum += x as f64;
                n += 1;
            }
        }
    }
    (sum / n.max(1) as f64, n)
}

/// The overlay strip's height (9 font pixels of 2 at 360 rows), kept out of the comparison.
fn spinal_sim_strip_rows(h: u32) -> u32 {
    9 * (h / 180).clamp(1, 6)
}

#[test]
fn a_two_second_clip_shows_the_quadruped_walking_as_gif_and_mp4() {
    let dir = scratch_dir("video-clip");
    let gif_path = dir.join("walk.gif");
    let mp4_path = dir.join("walk.mp4");
    for (path, frames) in [(&gif_path, "50"), (&mp4_path, "60")] {
        let p = path.display().to_string();
        let (code, _out, err) = cli(&[
            "sim",
            QUADRUPED,
            "--robot",
            &robot(),
            "--duration",
            "2",
            "--camera",
            "side",
            "--video",
            &p,
        ]);
        assert_eq!(code, 0, "{err}");
        assert!(
            err.contains(&format!("{frames} frames of 480x360")),
            "{err}"
        );
    }
    // The GIF decodes to 2 s x 25 fps whole frames.
    let (w, h, frames) = gif_frames(&gif_path);
    assert_eq!((w, h, frames.len()), (480, 360, 50));
    // The MP4 decodes to 2 s x 30 fps.
    let probe = std::process::Command::new("ffprobe")
        .args(["-v", "error", "-count_frames", "-select_streams", "v:0"])
        .args([
            "-show_entries",
            "stream=nb_read_frames,width,height",
            "-of",
            "csv=p=0",
        ])
        .arg(&mp4_path)
        .output()
        .expect("ffprobe (scripts/setup.sh installs ffmpeg)");
    assert_eq!(String::from_utf8_lossy(&probe.stdout).trim(), "480,360,60");

    // The scene without the robot, from the same camera.
    let robot = spinal_lab::robot_file::read(&root().join(ROBOT)).unwrap();
    let scene = robot.scene("flat", 0).unwrap();
    let mut r = SceneRenderer::new(&scene, "torso", w, h, &CameraSpec::Side).unwrap();
    r.show_robot(false);
    let pose = r.start_pose();
    let empty = r.frame(&pose, 0.0).unwrap().to_vec();
    let (x0, n0) = robot_pixels(&frames[0], &empty, w, h);
    let (x1, n1) = robot_pixels(&frames[49], &empty, w, h);
    // The robot covers a good part of the picture (thousands of pixels) in both frames ...
    assert!(n0 > 2000 && n1 > 2000, "robot pixels {n0}, {n1}");
    // ... and has walked towards +x, which this camera shows to the right, by about 1 m
    // (0.49 m/s): more than 40 pixels.
    assert!(x1 > x0 + 40.0, "robot at column {x0:.0}, then {x1:.0}");
    // The empty scene is the same picture with the robot shown again at its start pose, except
    // where the robot is.
    r.show_robot(true);
    let start = r.frame(&pose, 0.0).unwrap().to_vec();
    let (_, n) = robot_pixels(&start, &empty, w, h);
    assert!(n > 2000, "{n}");
}

#[test]
fn a_run_with_a_video_has_the_report_and_record_of_the_run_without() {
    let dir = scratch_dir("video-lockstep");
    let run = |video: bool| {
        let rec = dir.join(format!("rec-{video}.csv")).display().to_string();
        let clip = dir.join("clip.gif").display().to_string();
        let robot = robot();
        let mut args = vec![
            "sim",
            QUADRUPED,
            "--robot",
            &robot,
            "--duration",
            "1",
            "--json",
            "--record",
            &rec,
        ];
        if video {
            args.extend(["--video", &clip]);
        }
        let (code, out, err) = cli(&args);
        assert_eq!(code, 0, "{err}");
        assert_eq!(
            out.lines().count(),
            1,
            "`--json`: stdout is the JSON line: {out}"
        );
        let mut report: serde_json::Value = serde_json::from_str(&out).unwrap();
        // Wall-clock time is not a result: it is kept apart.
        assert!(report["timing"]["wall_time_s"].as_f64().unwrap() > 0.0);
        report.as_object_mut().unwrap().remove("timing");
        // The human report went to stderr (with `video: FILE` after it for a video).
        let text: Vec<String> = err
            .lines()
            .filter(|l| !l.starts_with("simulated") && !l.starts_with("video:"))
            .map(str::to_string)
            .collect();
        (report, text, std::fs::read(&rec).unwrap())
    };
    let without = run(false);
    let with = run(true);
    assert_eq!(with.0, without.0);
    assert_eq!(with.1, without.1);
    assert!(with.2 == without.2, "the records differ");
}

#[test]
fn bad_video_requests_are_clear_errors_before_the_run() {
    let dir = scratch_dir("video-errors");
    let at = |f: &str| dir.join(f).display().to_string();
    let cases: [(&[&str], &str); 5] = [
        (&["--video", &at("a.avi")], "must end in .mp4 or .gif"),
        (
            &["--video", &at("a.gif"), "--video-size", "5000x200"],
            "16..3840",
        ),
        (&["--video", &at("a.gif"), "--fps", "30"], "must divide 100"),
        (
            &["--video", &at("a.mp4"), "--video-size", "481x360"],
            "both sides must be even",
        ),
        (
            &["--video", &at("a.gif"), "--camera", "nosuch"],
            "no camera `nosuch`",
        ),
    ];
    for (extra, said) in cases {
        let robot = robot();
        let mut args = vec!["sim", QUADRUPED, "--robot", &robot, "--duration", "0.1"];
        args.extend_from_slice(extra);
        let (code, out, err) = cli(&args);
        assert_ne!(code, 0, "{extra:?}: {out}");
        assert!(err.contains(said), "{extra:?}: {err}");
        // Nothing ran: no report.
        assert!(!out.contains("distance"), "{extra:?}: {out}");
    }
}

/// `spinal replay`: a run recorded with `--record-state` drawn again, frame for frame the clip
/// `--video` made of the run itself (the same poses, camera and overlay); the extra columns do
/// not change the rest of the record; mistakes are clear errors.
#[test]
fn a_replayed_record_draws_the_frames_of_the_run() {
    let dir = scratch_dir("replay");
    let (live, again) = (dir.join("live.gif"), dir.join("again.gif"));
    let (rec, plain) = (dir.join("rec.csv"), dir.join("plain.csv"));
    let robot = robot();
    let sim = |extra: &[&str]| {
        let mut args = vec![
            "sim",
            QUADRUPED,
            "--robot",
            robot.as_str(),
            "--duration",
            "1",
        ];
        args.extend_from_slice(extra);
        let (code, _, err) = cli(&args);
        assert_eq!(code, 0, "{err}");
    };
    let live_s = live.display().to_string();
    let rec_s = rec.display().to_string();
    let plain_s = plain.display().to_string();
    sim(&[
        "--record",
        &rec_s,
        "--record-state",
        "--video",
        &live_s,
        "--video-size",
        "240x180",
    ]);
    sim(&["--record", &plain_s]);
    let with = std::fs::read_to_string(&rec).unwrap();
    let without = std::fs::read_to_string(&plain).unwrap();
    let header: Vec<&str> = with.lines().next().unwrap().split(',').collect();
    let nq = header.iter().filter(|h| h.starts_with("qpos[")).count();
    let nv = header.iter().filter(|h| h.starts_with("qvel[")).count();
    assert!(nq >= 7 && nv >= 6, "{nq} qpos, {nv} qvel columns");
    // The columns before the state are the plain record's, byte for byte.
    let keep = header.len() - nq - nv;
    for (a, b) in with.lines().zip(without.lines()) {
        let a: Vec<&str> = a.split(',').take(keep).collect();
        assert_eq!(a.join(","), b);
    }
    let again_s = again.display().to_string();
    let (code, out, err) = cli(&[
        "replay",
        &rec_s,
        "--robot",
        &robot,
        "--video",
        &again_s,
        "--video-size",
        "240x180",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("replayed") && out.contains("25 frames of 240x180"),
        "{out}"
    );
    let (_, _, a) = gif_frames(&live);
    let (_, _, b) = gif_frames(&again);
    assert_eq!(a.len(), 25);
    assert!(a == b, "the replay's frames differ from the run's");
    // Mistakes.
    for (args, says) in [
        (
            vec![
                "replay",
                plain_s.as_str(),
                "--robot",
                robot.as_str(),
                "--video",
                again_s.as_str(),
            ],
            "--record-state",
        ),
        (
            vec!["replay", rec_s.as_str(), "--robot", robot.as_str()],
            "--video",
        ),
    ] {
        let (code, _, err) = cli(&args);
        assert!(code != 0 && err.contains(says), "{args:?}: {err}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
