//! Fuzzes the `.toml` physics sidecar reader.  Beyond "no panic": an
//! accepted physics must pass `Physics::check`, and `Physics::to_toml` must
//! read back to an equal value with the same bits (compared through the
//! shortest round-trip `Debug` form, which tells -0.0 from 0.0), and write
//! again to the same text.  A rejected input must render its error message.
#![no_main]

use atoms_bench::scene::{parse_physics_toml, Physics};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let physics: Physics = match parse_physics_toml(text, "fuzz.toml") {
        Ok(p) => p,
        Err(e) => {
            let msg = e.to_string();
            assert!(msg.contains("fuzz.toml"), "error without the path: {msg}");
            return;
        }
    };
    physics
        .check()
        .expect("the reader accepted a physics that check rejects");

    let toml = physics.to_toml();
    let back = parse_physics_toml(&toml, "fuzz.toml")
        .unwrap_or_else(|e| panic!("to_toml output does not parse: {e}\n{toml}"));
    assert_eq!(back, physics, "{toml}");
    assert_eq!(
        format!("{back:?}"),
        format!("{physics:?}"),
        "bits changed\n{toml}"
    );
    assert_eq!(back.to_toml(), toml, "the writer is not idempotent");
});
