//! Dynamixel servos over Protocol 2.0 (issue 32): the wire format ([`packet`]), the control
//! tables of the models a binding may name ([`table`]), the serial line ([`serial`]), the
//! `backend = "dynamixel"` master ([`master`]) with its wire-time arithmetic ([`budget`]), and
//! an emulated bus of servos ([`emulator`]) served on a pseudo-terminal ([`fake`]).

pub mod budget;
pub mod emulator;
pub mod fake;
pub mod master;
pub mod packet;
pub mod serial;
pub mod table;
