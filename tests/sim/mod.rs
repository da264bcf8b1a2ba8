//! Simulated robots: the MuJoCo backend (`backend`) and `spinal sim` with the seed robots and
//! their closed-loop claims (`quadruped`, `dacbot`).

mod backend;
mod dacbot;
mod quadruped;
