//! Fuzz target: the lexer and parser never panic, on any bytes.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    if let Ok(src) = std::str::from_utf8(data) {
        let _ = sdfc_syntax::parse(sdfc_syntax::FileId(0), src);
    }
});
