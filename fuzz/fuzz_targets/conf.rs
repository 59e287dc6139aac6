//! Fuzzes the `.conf` scene reader.  Beyond "no panic": an accepted scene
//! must satisfy the reader's own promises (N >= 1, one speed per atom, a
//! non-empty finite box, finite numbers, atoms inside the widened box), and
//! the writer's dump of it must read back to the same bits, and write again
//! to the same text.  A rejected input must render its error message.
#![no_main]

use atoms_bench::scene::conf::{parse_conf, to_conf_string};
use atoms_bench::scene::{Scene, ATOM_RADIUS, MAX_ATOMS};
use libfuzzer_sys::fuzz_target;

const SEED: u64 = 7;

fn bits(v: &[[f64; 3]]) -> Vec<[u64; 3]> {
    v.iter().map(|p| p.map(f64::to_bits)).collect()
}

fn check_invariants(s: &Scene) {
    let n = s.pos.len();
    assert!((1..=MAX_ATOMS).contains(&n), "accepted N = {n}");
    assert_eq!(s.speed.len(), n, "one speed per atom");
    for c in 0..3 {
        assert!(s.box_min[c].is_finite() && s.box_max[c].is_finite());
        assert!(
            s.box_min[c] < s.box_max[c],
            "empty range accepted on axis {c}"
        );
        assert_eq!(
            s.min_ext[c].to_bits(),
            (s.box_min[c] - ATOM_RADIUS).to_bits()
        );
        assert_eq!(
            s.max_ext[c].to_bits(),
            (s.box_max[c] + ATOM_RADIUS).to_bits()
        );
    }
    for (i, (p, v)) in s.pos.iter().zip(&s.speed).enumerate() {
        for c in 0..3 {
            assert!(
                (s.min_ext[c]..=s.max_ext[c]).contains(&p[c]),
                "atom {i} outside the box on axis {c}: {}",
                p[c]
            );
            assert!(v[c].is_finite(), "atom {i} has a non-finite speed");
        }
    }
}

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let scene = match parse_conf(text, "fuzz.conf", SEED) {
        Ok(s) => s,
        Err(e) => {
            let msg = e.to_string();
            assert!(msg.contains("fuzz.conf"), "error without the path: {msg}");
            return;
        }
    };
    check_invariants(&scene);

    let dump = to_conf_string(&scene);
    let back = parse_conf(&dump, "fuzz.conf", SEED + 1)
        .unwrap_or_else(|e| panic!("the dump does not parse: {e}\n{dump}"));
    assert!(back.speeds_given, "the dump is written with S = 1");
    assert_eq!(back.pos.len(), scene.pos.len());
    assert_eq!(bits(&back.pos), bits(&scene.pos), "positions changed");
    assert_eq!(bits(&back.speed), bits(&scene.speed), "speeds changed");
    assert_eq!(
        bits(&[back.box_min, back.box_max]),
        bits(&[scene.box_min, scene.box_max])
    );
    assert_eq!(
        bits(&[back.min_ext, back.max_ext]),
        bits(&[scene.min_ext, scene.max_ext])
    );
    assert_eq!(to_conf_string(&back), dump, "the writer is not idempotent");
});
