//! A bounded mutation fuzz of everything a file or a caller can hand the library (issue 16):
//! grasp files, wrenches, saved hierarchies (with the CRC recomputed after the mutation, so that
//! the edit reaches every later check). Driven by proptest with a fixed case count, so that it
//! runs in CI in bounded time (a few seconds in release).
//!
//! Assertions, for every case: no panic (proptest reports one as a failure), no hang (each case
//! runs on a watchdog thread with a generous per-case limit — a hang detector, not a timing
//! test), every error one line, and every answer a method reports as solved has finite numbers,
//! verified forces, and a σ inside the certified interval of an independent solve (ray shooting's
//! for the other methods, the SOCP's lower bound for ray shooting).

use std::sync::mpsc;
use std::sync::{Arc, OnceLock};
use std::time::Duration;

use grasp_solvers::hierarchy::{HierarchySettings, build};
use grasp_solvers::{
    CommonSettings, Grasp, Hierarchy, HierarchyPrepared, Magnitude, PreparedGrasp, SolverChoice,
    SolverKind, Wrench, verify,
};
use proptest::prelude::*;

/// A hang detector: far above what any case needs.
const CASE_LIMIT: Duration = Duration::from_secs(60);

fn within_limit<T: Send + 'static>(what: String, f: impl FnOnce() -> T + Send + 'static) -> T {
    let (tx, rx) = mpsc::channel();
    let worker = std::thread::spawn(move || {
        let _ = tx.send(f());
    });
    match rx.recv_timeout(CASE_LIMIT) {
        Ok(v) => v,
        Err(mpsc::RecvTimeoutError::Timeout) => panic!("{what}: no answer within {CASE_LIMIT:?}"),
        Err(mpsc::RecvTimeoutError::Disconnected) => match worker.join() {
            Err(p) => std::panic::resume_unwind(p),
            Ok(()) => unreachable!("the worker sends before it ends"),
        },
    }
}

fn one_line(text: &str) {
    assert!(
        !text.contains('\n') && !text.contains('\r'),
        "not one line: {text}"
    );
}

const GRASP: &str = r#"{"name": "three", "contacts": [
 {"position": [1, 0, 0], "normal": [-1, 0.1, 0], "mu": 0.5, "mu_spin": 0.02},
 {"position": [-0.5, 0.8, 0], "normal": [0.5, -0.8, 0.1], "mu": 0.7, "mu_spin": 0.01},
 {"position": [-0.5, -0.8, 0.1], "normal": [0.5, 0.8, 0], "mu": 0.4},
 {"position": [0, 0, 1], "normal": [0, 0, -1], "tangent": [1, 0, 0], "mu": 0.6, "mu_spin": 0.03}]}"#;

/// Numbers a mutation writes over a number of the file.
const NUMBERS: &[&str] = &[
    "0.3",
    "0.8",
    "2",
    "-0.7",
    "1.5",
    "-2",
    "0.05",
    "0",
    "-0",
    "1",
    "-1",
    "1e-320",
    "1e-200",
    "1e-150",
    "1e150",
    "1e154",
    "1.34e154",
    "1e308",
    "-1e308",
    "1e400",
    "1e3",
    "1.001e3",
    "1e-3",
    "9.99e-4",
    "1e-4",
    "1e6",
    "0.5",
    "2e-300",
    "18446744073709551615",
    "-5e-324",
    "NaN",
    "true",
    "null",
    "\"0.5\"",
    "[]",
];

/// Fragments a mutation inserts anywhere.
const FRAGMENTS: &[&str] = &[
    "\\n",
    "\n",
    "\"",
    ",",
    "{",
    "}",
    "[",
    "]",
    "\"mu\": 1,",
    "\"m\\nu\": 1,",
    "\u{feff}",
    "\u{2028}",
    "{\"position\": [1, 0, 0], \"normal\": [-1, 0.1, 0], \"mu\": 0.5, \"mu_spin\": 0.02},",
];

#[derive(Debug, Clone)]
enum Edit {
    /// Overwrite the k-th number token with one of `NUMBERS`.
    Number(usize, usize),
    /// Insert a fragment at a byte position (snapped to a char boundary).
    Insert(usize, usize),
    /// Delete a byte range.
    Delete(usize, usize),
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        8 => (0usize..64, 0..NUMBERS.len()).prop_map(|(k, v)| Edit::Number(k, v)),
        1 => (0usize..1000, 0..FRAGMENTS.len()).prop_map(|(at, f)| Edit::Insert(at, f)),
        1 => (0usize..1000, 1usize..12).prop_map(|(at, n)| Edit::Delete(at, n)),
    ]
}

fn boundary(text: &str, at: usize) -> usize {
    let mut at = at % (text.len() + 1);
    while !text.is_char_boundary(at) {
        at -= 1;
    }
    at
}

fn apply(text: &str, e: &Edit) -> String {
    match *e {
        Edit::Number(k, v) => {
            // Number tokens: maximal runs of [-+.0-9eE] starting with a digit or a minus.
            let bytes = text.as_bytes();
            let mut spans = Vec::new();
            let mut i = 0;
            while i < bytes.len() {
                if bytes[i].is_ascii_digit() || bytes[i] == b'-' {
                    let start = i;
                    while i < bytes.len()
                        && (bytes[i].is_ascii_digit() || b"-+.eE".contains(&bytes[i]))
                    {
                        i += 1;
                    }
                    spans.push((start, i));
                } else {
                    i += 1;
                }
            }
            if spans.is_empty() {
                return text.to_string();
            }
            let (a, b) = spans[k % spans.len()];
            format!("{}{}{}", &text[..a], NUMBERS[v], &text[b..])
        }
        Edit::Insert(at, f) => {
            let at = boundary(text, at);
            format!("{}{}{}", &text[..at], FRAGMENTS[f], &text[at..])
        }
        Edit::Delete(at, n) => {
            let a = boundary(text, at);
            let b = boundary(text, a + n).max(a);
            format!("{}{}", &text[..a], &text[b..])
        }
    }
}

/// Every registered method on `grasp` under `magnitude` for `wrench`: errors one line, solved
/// answers finite, verified and inside the independent certified interval.
fn check_methods(grasp: &Grasp, magnitude: Magnitude, wrench: &Wrench) {
    let common = CommonSettings::default();
    let mut answers = Vec::new();
    for kind in SolverKind::ALL {
        let mut choice = SolverChoice::new(kind, &common).unwrap();
        if let SolverChoice::Hierarchy(s) = &mut choice {
            // A bounded build: the fuzz checks answers, not build quality.
            s.max_build_seconds = 2.0;
            s.max_facets = 4096;
        }
        let mut p = match choice.prepare(grasp, magnitude) {
            Ok(p) => p,
            Err(e) => {
                one_line(&e.to_string());
                continue;
            }
        };
        match p.solve(wrench) {
            Ok(s) => {
                let v = verify(p.wrench_set(), wrench, &s.contacts);
                answers.push((kind, s, v));
            }
            Err(e) => one_line(&e.to_string()),
        }
    }
    let interval = |k: SolverKind| {
        answers
            .iter()
            .find(|(kind, s, _)| *kind == k && s.status.is_solved())
            .map(|(_, s, _)| (s.lower_bound, s.upper_bound))
    };
    let rs = interval(SolverKind::RayShooting);
    let socp_lower = interval(SolverKind::Socp).and_then(|(lo, _)| lo);
    for (kind, s, v) in &answers {
        for x in [s.sigma, s.lower_bound, s.upper_bound]
            .into_iter()
            .flatten()
        {
            assert!(x.is_finite(), "{}: {s:?}", kind.name());
        }
        if !s.status.is_solved() {
            continue;
        }
        let sigma = s.sigma.expect("a solved answer has σ");
        if *kind != SolverKind::LpOuter {
            assert!(v.passes(1e-6), "{}: {v:?} {s:?}", kind.name());
        }
        let reference = match kind {
            SolverKind::RayShooting => socp_lower.map(|lo| (lo, f64::INFINITY)),
            _ => rs.and_then(|(lo, up)| Some((lo?, up?))),
        };
        if let Some((lo, up)) = reference {
            let slack = 1e-6 * sigma.max(lo);
            match kind {
                SolverKind::LpOuter => {
                    assert!(sigma <= up + slack + 1e-4 * up, "lp-outer σ {sigma} > {up}")
                }
                SolverKind::LpInner => assert!(sigma >= lo - slack, "lp-inner σ {sigma} < {lo}"),
                // The SOCP's own accuracy is 1e-8 relative (a reduced-accuracy answer says so).
                SolverKind::Socp if s.status != grasp_solvers::Status::Solved => {}
                _ => assert!(
                    sigma >= lo - slack - 1e-6 * lo && sigma <= up * (1.0 + 1e-4) + slack,
                    "{} σ {sigma} outside [{lo}, {up}]",
                    kind.name()
                ),
            }
        }
    }
}

fn saved() -> &'static (Grasp, Vec<u8>) {
    static SAVED: OnceLock<(Grasp, Vec<u8>)> = OnceLock::new();
    SAVED.get_or_init(|| {
        let grasp = Grasp::from_json(GRASP).unwrap();
        let h = build(&grasp, Magnitude::NormalSum, &HierarchySettings::default()).unwrap();
        (grasp, h.to_bytes())
    })
}

#[derive(Debug, Clone)]
enum ByteEdit {
    /// XOR one byte.
    Flip(usize, u8),
    /// Overwrite eight bytes with an extreme little-endian u64 or f64.
    Word(usize, usize),
    /// Cut the file short.
    Truncate(usize),
}

const WORDS: &[u64] = &[
    0,
    1,
    u64::MAX,
    u32::MAX as u64,
    1 << 40,
    100_000_000_000,
    1_000_000_000,
    0x7ff0_0000_0000_0000, // +inf
    0x7ff8_0000_0000_0000, // NaN
    0x8000_0000_0000_0000, // -0.0
    0x0000_0000_0000_0001, // smallest subnormal
];

fn byte_edit() -> impl Strategy<Value = ByteEdit> {
    prop_oneof![
        3 => (any::<usize>(), 1u8..=255).prop_map(|(at, x)| ByteEdit::Flip(at, x)),
        3 => (any::<usize>(), 0..WORDS.len()).prop_map(|(at, w)| ByteEdit::Word(at, w)),
        1 => any::<usize>().prop_map(ByteEdit::Truncate),
    ]
}

fn mutate_bytes(
    bytes: &[u8],
    edits: &[ByteEdit],
    settings_json: Option<(String, String)>,
) -> Vec<u8> {
    let mut body = bytes[..bytes.len() - 4].to_vec();
    if let Some((field, value)) = settings_json {
        // Rewrite one stored setting inside the JSON (lengths adjusted), as a hand edit would.
        let at = 28;
        let n = u64::from_le_bytes(body[at..at + 8].try_into().unwrap()) as usize;
        let mut v: serde_json::Value = serde_json::from_slice(&body[at + 8..at + 8 + n]).unwrap();
        v[field.as_str()] = serde_json::from_str(&value).unwrap_or(serde_json::Value::Null);
        let json = v.to_string().into_bytes();
        let mut out = body[..at].to_vec();
        out.extend_from_slice(&(json.len() as u64).to_le_bytes());
        out.extend_from_slice(&json);
        out.extend_from_slice(&body[at + 8 + n..]);
        let payload = (out.len() - 28) as u64;
        out[20..28].copy_from_slice(&payload.to_le_bytes());
        body = out;
    }
    let mut truncate = None;
    for e in edits {
        match *e {
            ByteEdit::Flip(at, x) => {
                let i = at % body.len();
                body[i] ^= x;
            }
            ByteEdit::Word(at, w) => {
                if body.len() >= 8 {
                    let i = at % (body.len() - 7);
                    body[i..i + 8].copy_from_slice(&WORDS[w].to_le_bytes());
                }
            }
            ByteEdit::Truncate(at) => truncate = Some(at % body.len()),
        }
    }
    let crc = crc32fast::hash(&body);
    body.extend_from_slice(&crc.to_le_bytes());
    if let Some(n) = truncate {
        body.truncate(n);
    }
    body
}

fn wrench() -> impl Strategy<Value = Wrench> {
    let component = prop_oneof![
        4 => -1.0f64..1.0,
        1 => Just(0.0),
    ];
    let scale = prop_oneof![
        8 => Just(1.0),
        1 => Just(1e-300),
        1 => Just(1e-200),
        1 => Just(1e-163),
        1 => Just(1e155),
        1 => Just(1e250),
        1 => Just(1e300),
        1 => Just(f64::MAX),
        1 => Just(5e-324),
    ];
    (prop::array::uniform6(component), scale).prop_map(|(c, s)| Wrench::from(c) * s)
}

fn magnitude() -> impl Strategy<Value = Magnitude> {
    prop::sample::select(Magnitude::ALL.to_vec())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 384, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn mutated_grasp_files_and_extreme_wrenches(
        edits in prop::collection::vec(edit(), 0..4),
        m in magnitude(),
        w in wrench(),
    ) {
        let mut text = GRASP.to_string();
        for e in &edits {
            text = apply(&text, e);
        }
        within_limit(format!("{text:?}"), move || match Grasp::from_json(&text) {
            Err(e) => one_line(&e.to_string()),
            Ok(grasp) => check_methods(&grasp, m, &w),
        });
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 384, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn mutated_saved_hierarchies_with_the_crc_recomputed(
        edits in prop::collection::vec(byte_edit(), 0..3),
        setting in prop::option::of((
            prop::sample::select(vec!["seeds", "probes", "max_iterations", "max_facets", "tolerance", "epsilon", "locator", "newton_below"]),
            prop::sample::select(vec!["0", "1", "18446744073709551615", "100000000000", "1000000000", "-1", "1e300", "\"scan\"", "\"descent\"", "0.5", "null"]),
        )),
        w in wrench(),
    ) {
        let (grasp, bytes) = saved();
        let mutated = mutate_bytes(bytes, &edits, setting.map(|(f, v)| (f.to_string(), v.to_string())));
        let grasp = grasp.clone();
        within_limit(format!("{edits:?}"), move || {
            match Hierarchy::from_bytes(&mutated, &grasp, Magnitude::NormalSum) {
                Err(e) => one_line(&e.to_string()),
                Ok(h) => {
                    // Whatever the file says, an answer from it is certified: σ inside ray
                    // shooting's interval.
                    let mut p = HierarchyPrepared::new(Arc::new(h), HierarchySettings::default()).unwrap();
                    let mut rs = SolverChoice::new(SolverKind::RayShooting, &CommonSettings::default())
                        .unwrap()
                        .prepare(&grasp, Magnitude::NormalSum)
                        .unwrap();
                    match (p.solve(&w), rs.solve(&w)) {
                        (Ok(a), Ok(r)) => {
                            if a.status.is_solved() && r.status.is_solved() {
                                let s = a.sigma.unwrap();
                                let (lo, up) = (r.lower_bound.unwrap(), r.upper_bound.unwrap());
                                assert!(s.is_finite() && s >= lo * (1.0 - 1e-9) && s <= up * (1.0 + 1e-5), "{s} vs [{lo}, {up}]");
                            }
                        }
                        (Err(a), Err(r)) => { one_line(&a.to_string()); assert_eq!(a, r); }
                        (a, r) => panic!("hierarchy {a:?} vs ray shooting {r:?}"),
                    }
                }
            }
        });
    }
}
