#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| glovetwin::fuzz::truth_csv(data));
