#![no_main]
//! Fuzz target `instantiate`: see `spinal_compiler::fuzzing::instantiate`.
libfuzzer_sys::fuzz_target!(|data: &[u8]| spinal_compiler::fuzzing::instantiate(data));
