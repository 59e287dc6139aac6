//! Faults injected on purpose, so that tests can show a check catches a wrong kernel and a
//! sweep survives a lost device. Read from `ATOMS_BENCH_FAULT`, which nothing sets in normal
//! use; every injected fault is announced on stderr, so a result made with one is never
//! mistaken for a real one.
//!
//! * `lj-epsilon` — the GPU's LJ kernels get epsilon 0.1% too large (the twin keeps the right
//!   one): a deliberately wrong force kernel, which `run --check` must fail.
//! * `lose-device-after=K` — a sweep destroys its device after K points, as a driver reset
//!   would.
//! * `slow-collision-v3` — a sweep's timed span runs collision-v3 twice (the same detection
//!   again, so its results do not change): a kernel made about two times slower, which
//!   `atoms-bench ab` must find slower, and no other kernel.

pub const ENV: &str = "ATOMS_BENCH_FAULT";

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Fault {
    LjEpsilon,
    LoseDeviceAfter(usize),
    SlowCollisionV3,
}

/// The fault named by a value of `ATOMS_BENCH_FAULT`, or why the value names none.
pub fn parse(v: &str) -> Result<Fault, String> {
    match v.split_once('=') {
        None if v == "lj-epsilon" => Ok(Fault::LjEpsilon),
        None if v == "slow-collision-v3" => Ok(Fault::SlowCollisionV3),
        Some(("lose-device-after", k)) => k.parse().map(Fault::LoseDeviceAfter).map_err(|_| {
            format!("{ENV}={v}: lose-device-after takes a point count, e.g. lose-device-after=2")
        }),
        _ => Err(format!(
            "{ENV}={v} is not a known fault (lj-epsilon, lose-device-after=K, slow-collision-v3); unset it for a normal run"
        )),
    }
}

/// Refuses a value of `ATOMS_BENCH_FAULT` that names no fault, before any work starts (a typo
/// must not pass for a run with the fault injected).
pub fn check_env() -> Result<(), String> {
    match std::env::var(ENV) {
        Ok(v) => parse(&v).map(|_| ()),
        Err(_) => Ok(()),
    }
}

/// The injected fault, if any (announced once per process; `check_env` has refused unknown
/// values).
pub fn active() -> Option<Fault> {
    use std::sync::OnceLock;
    static FAULT: OnceLock<Option<Fault>> = OnceLock::new();
    *FAULT.get_or_init(|| {
        let v = std::env::var(ENV).ok()?;
        let fault = parse(&v).ok()?;
        eprintln!("note: {ENV}={v}: injecting the fault {fault:?} on purpose");
        Some(fault)
    })
}

/// The factor the GPU's LJ epsilon is multiplied by.
pub fn lj_epsilon_factor() -> f32 {
    if active() == Some(Fault::LjEpsilon) {
        1.001
    } else {
        1.0
    }
}

/// How many times a sweep's timed span runs the kernel named `kernel`: twice for collision-v3
/// under `slow-collision-v3`, once otherwise.
pub fn timed_repeats(kernel: &str) -> usize {
    if kernel == "collision-v3" && active() == Some(Fault::SlowCollisionV3) {
        2
    } else {
        1
    }
}
