//! Fuzzes `uav_run::inputs::qtable`: any input may be refused, none may panic.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let _ = uav_run::inputs::qtable(data);
});
