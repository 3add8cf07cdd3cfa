//! Sweeps: `k=v1,v2` and `k=a:b:step` parse to the values a person means (inclusive end,
//! no binary-rounding junk), several sweeps give their cartesian product with the last
//! varying fastest, and bad flags are errors that name the flag.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic

use catchbench_study::{Shard, StudyError, Sweep, parse_sweep, sweep_points};

fn values(flag: &str) -> Vec<String> {
    parse_sweep(flag).unwrap().values
}

#[test]
fn lists_keep_their_literals() {
    let s = parse_sweep("camera_a.fps = 87, 215").unwrap();
    assert_eq!(s.key, "camera_a.fps");
    assert_eq!(s.values, ["87", "215"]);
    assert_eq!(values("device.kind=\"a\",\"b\""), ["\"a\"", "\"b\""]);
    assert_eq!(values("x=true"), ["true"]);
}

#[test]
fn ranges_are_inclusive_and_rounded() {
    assert_eq!(values("k=1:5:2"), ["1", "3", "5"]);
    assert_eq!(values("k=0:0.3:0.1"), ["0.0", "0.1", "0.2", "0.3"]);
    assert_eq!(values("k=0.1:0.7:0.2"), ["0.1", "0.3", "0.5", "0.7"]);
    assert_eq!(values("k=1:2:0.25"), ["1.0", "1.25", "1.5", "1.75", "2.0"]);
    // The end need not be on the grid.
    assert_eq!(values("k=0:1:0.4"), ["0.0", "0.4", "0.8"]);
    // Downwards.
    assert_eq!(values("k=3:1:-1"), ["3", "2", "1"]);
    assert_eq!(values("k=-0.2:0.2:0.2"), ["-0.2", "0.0", "0.2"]);
    // Exponent notation: no rounding, but still a float literal.
    assert_eq!(values("k=1e-3:3e-3:1e-3"), ["0.001", "0.002", "0.003"]);
    // 1000 steps of 0.001 accumulate rounding; the end is still included.
    let v = values("k=0:1:0.001");
    assert_eq!(v.len(), 1001);
    assert_eq!(v[1000], "1.0");
    assert_eq!(v[3], "0.003");
}

#[test]
fn cartesian_product_last_sweep_fastest() {
    let a = parse_sweep("a=1,2").unwrap();
    let b = parse_sweep("b=x,y,z").unwrap();
    let pts = sweep_points(&[a, b]).unwrap();
    let got: Vec<(u32, String)> = pts
        .iter()
        .map(|p| {
            (
                p.index,
                p.overrides
                    .iter()
                    .map(|(k, v)| format!("{k}={v}"))
                    .collect::<Vec<_>>()
                    .join(" "),
            )
        })
        .collect();
    let want = [
        "a=1 b=x", "a=1 b=y", "a=1 b=z", "a=2 b=x", "a=2 b=y", "a=2 b=z",
    ];
    assert_eq!(got.len(), 6);
    for (i, (idx, s)) in got.iter().enumerate() {
        assert_eq!(*idx as usize, i);
        assert_eq!(s, want[i]);
    }
    let none = sweep_points(&[]).unwrap();
    assert_eq!(none.len(), 1);
    assert!(none[0].overrides.is_empty());
}

#[test]
fn bad_flags_name_the_flag() {
    for flag in [
        "noequals",
        "=1,2",
        "k=",
        "k=1,,2",
        "k=0:1",
        "k=0:1:0",
        "k=0:1:-0.1",
        "k=a:1:0.1",
        "k=0:1:1e-9",
        "bad key=1",
        "k..x=1",
    ] {
        match parse_sweep(flag) {
            Err(StudyError::BadSweep { flag: f, message }) => {
                assert_eq!(f, flag);
                let text = StudyError::BadSweep {
                    flag: f,
                    message: message.clone(),
                }
                .to_string();
                assert!(text.contains("--sweep") && text.contains(flag), "{text}");
            }
            other => panic!("{flag}: expected BadSweep, got {other:?}"),
        }
    }
    let twice = [
        Sweep {
            key: "a".into(),
            values: vec!["1".into()],
        },
        Sweep {
            key: "a".into(),
            values: vec!["2".into()],
        },
    ];
    let err = sweep_points(&twice).unwrap_err();
    assert!(err.to_string().contains("swept twice"), "{err}");
}

#[test]
fn shards_parse_and_reject_nonsense() {
    assert_eq!(Shard::parse("3/4").unwrap(), Shard { index: 3, count: 4 });
    for bad in ["4/4", "1", "a/2", "0/0", "-1/3"] {
        let err = Shard::parse(bad).unwrap_err();
        assert!(err.to_string().contains(bad), "{err}");
    }
}
