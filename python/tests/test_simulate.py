"""spinal.simulate: the report of `spinal sim --json`, and a robot file's [params]."""

import spinal

AMOS = "circuits/robots/amos.circuit"
TRAP = "robots/amos/trap.toml"


def test_a_robot_files_params_apply_and_set_overrides_them():
    # trap.toml sets reach = 1 (the mappings assume its encoding of the CTr and FTi commands).
    by_file = spinal.simulate(AMOS, TRAP, duration=5.0, set={"force_p": 9})
    explicit = spinal.simulate(AMOS, TRAP, duration=5.0, set={"force_p": 9, "reach": 1})
    overridden = spinal.simulate(AMOS, TRAP, duration=5.0, set={"force_p": 9, "reach": 0})
    assert by_file["distance_m"] == explicit["distance_m"]
    assert by_file["distance_m"] != overridden["distance_m"]
    assert by_file["robot"] == TRAP and by_file["terrain"] == "trap"
    assert not by_file["fell"]


def test_a_mujoco_error_is_a_fault_and_the_interpreter_lives_on(tmp_path):
    # Issue 27, item 8: an arena too small for the model makes MuJoCo fail inside its step.
    # The run ends as a fault carrying MuJoCo's message; Python goes on (and can run again).
    import shutil

    robot = tmp_path / "q"
    shutil.copytree("robots/quadruped", robot)
    xml = robot / "quadruped.xml"
    text = xml.read_text()
    assert '<size memory="4M"/>' in text
    xml.write_text(text.replace('<size memory="4M"/>', '<size memory="8K"/>'))
    circuit = "circuits/robots/kimura_quadruped.circuit"
    for _ in range(2):
        report = spinal.simulate(circuit, str(robot / "robot.toml"), duration=1.0)
        assert "MuJoCo stopped the simulation: mj_stackAlloc" in report["fault"]
        assert report["sim_time_s"] < 0.1
    ok = spinal.simulate(circuit, "robots/quadruped/robot.toml", duration=0.5)
    assert ok["fault"] is None


def test_simulate_films_the_run_and_reports_the_same(tmp_path):
    # Issue 31: video= as `spinal sim --video`; the report is the run's without it.
    circuit = "circuits/robots/kimura_quadruped.circuit"
    robot = "robots/quadruped/robot.toml"
    clip = tmp_path / "walk.gif"
    filmed = spinal.simulate(circuit, robot, duration=1.0, video=str(clip), video_size=(160, 120))
    plain = spinal.simulate(circuit, robot, duration=1.0)
    video = filmed.pop("video")
    assert video["frames"] == 25 and video["bytes"] == clip.stat().st_size > 0
    assert filmed.pop("timing")["wall_time_s"] > 0
    plain.pop("timing")
    assert filmed == plain
    r = spinal.Renderer(robot, width=64, height=48)
    frame = r.frame(r.start_pose())
    assert frame.shape == (48, 64, 3)
