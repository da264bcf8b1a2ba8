"""The simulated robots shipped with Spinal: each a folder with its robot file (`robot.toml`),
its MuJoCo model and terrains, as `spinal sim --robot` and `spinal.simulate` take them.

    >>> import spinal
    >>> spinal.robots.names()
    ['amos', 'crab', 'dacbot', 'quadruped']
    >>> report = spinal.simulate("std/robots/kimura_quadruped", spinal.robots.path("quadruped"))

`path(name)` is the robot file; `path(name, "treadmill.toml")` another file of that robot (DACBOT's
treadmill, AMOS's trap). They are package data (this folder), in a wheel and in a checkout alike:
the checkout's top-level `robots/<name>` are links to these folders.
"""

from __future__ import annotations

from pathlib import Path

_HERE = Path(__file__).resolve().parent


def names() -> list[str]:
    """The robots shipped, by folder name."""
    return sorted(p.name for p in _HERE.iterdir() if (p / "robot.toml").is_file())


def path(name: str, file: str = "robot.toml") -> str:
    """The path of robot `name`'s robot file (or of another file of its folder)."""
    folder = _HERE / name
    if not (folder / "robot.toml").is_file():
        raise KeyError(f"no robot `{name}`; shipped: {', '.join(names())}")
    target = folder / file
    if not target.is_file():
        files = sorted(p.name for p in folder.iterdir() if p.suffix == ".toml")
        raise FileNotFoundError(f"robot `{name}` has no `{file}`; its robot files: {', '.join(files)}")
    return str(target)
