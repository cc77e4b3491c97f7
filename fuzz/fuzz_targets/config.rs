//! Fuzzes `uav_run::inputs::config`: any input may be refused, none may panic.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let _ = uav_run::inputs::config(data);
});
