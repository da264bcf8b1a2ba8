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
