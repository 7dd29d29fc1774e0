#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| glovetwin::fuzz::serial(data));
