//! Saved hierarchies edited by hand, with the CRC recomputed after the edit (issue 16): a CRC is
//! no defence against an edit, so every stored setting is checked against the ranges the command
//! line accepts before anything is allocated from it, and every answer from a loaded file is
//! still certified. None of these may panic, abort or hang.

use grasp_solvers::hierarchy::{HierarchySettings, build};
use grasp_solvers::{
    Contact, ForceDistributor, Grasp, Hierarchy, HierarchyPrepared, Magnitude, PreparedGrasp,
    RayShooting, RayShootingSettings, Wrench,
};

const HEADER: usize = 8 + 4 + 8 + 8;

fn pinch() -> Grasp {
    Grasp::new(vec![
        Contact::new(0, [-1.0, 0.0, 0.0], [1.0, 0.0, 0.0], 0.5, 0.02).unwrap(),
        Contact::new(1, [1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], 0.5, 0.02).unwrap(),
    ])
    .unwrap()
}

/// The saved file with its settings JSON replaced by `edit(settings)`, lengths and CRC rewritten.
fn with_settings(bytes: &[u8], edit: impl Fn(&str) -> String) -> Vec<u8> {
    let at = HEADER;
    let n = u64::from_le_bytes(bytes[at..at + 8].try_into().unwrap()) as usize;
    let settings = std::str::from_utf8(&bytes[at + 8..at + 8 + n]).unwrap();
    let edited = edit(settings);
    let rest = &bytes[at + 8 + n..bytes.len() - 4];
    let mut out = bytes[..HEADER].to_vec();
    out.extend_from_slice(&(edited.len() as u64).to_le_bytes());
    out.extend_from_slice(edited.as_bytes());
    out.extend_from_slice(rest);
    let payload = (out.len() - HEADER) as u64;
    out[20..28].copy_from_slice(&payload.to_le_bytes());
    let crc = crc32fast::hash(&out);
    out.extend_from_slice(&crc.to_le_bytes());
    out
}

fn replace_field(json: &str, field: &str, value: &str) -> String {
    let mut v: serde_json::Value = serde_json::from_str(json).unwrap();
    v[field] = serde_json::from_str(value).unwrap();
    v.to_string()
}

#[test]
fn edited_settings_in_a_saved_hierarchy_are_refused_in_one_line() {
    let grasp = pinch();
    let h = build(&grasp, Magnitude::NormalSum, &HierarchySettings::default()).unwrap();
    let bytes = h.to_bytes();
    // The unedited file, rewritten by the same helper, still loads.
    Hierarchy::from_bytes(
        &with_settings(&bytes, |s| s.to_string()),
        &grasp,
        Magnitude::NormalSum,
    )
    .unwrap();
    for (field, value) in [
        ("seeds", "0"),
        ("seeds", "18446744073709551615"),
        ("seeds", "100000000000"),
        ("seeds", "1000000000"),
        ("probes", "18446744073709551615"),
        ("max_iterations", "0"),
        ("max_iterations", "18446744073709551615"),
        ("max_facets", "18446744073709551615"),
        ("tolerance", "-1.0"),
        ("tolerance", "1e300"),
        ("newton_below", "-1.0"),
        ("max_build_seconds", "1e300"),
        ("epsilon", "1e300"),
    ] {
        let edited = with_settings(&bytes, |s| replace_field(s, field, value));
        let e = Hierarchy::from_bytes(&edited, &grasp, Magnitude::NormalSum)
            .err()
            .unwrap_or_else(|| panic!("{field} = {value} accepted"));
        let text = e.to_string();
        assert!(
            !text.contains('\n') && text.contains(field),
            "{field} = {value}: {text}"
        );
        // The command line's own check refuses the same value with the same words.
        let mut settings: HierarchySettings = serde_json::from_str(&replace_field(
            &serde_json::to_string(&HierarchySettings::default()).unwrap(),
            field,
            value,
        ))
        .unwrap();
        settings.trace_build = true;
        assert!(settings.validate().is_err(), "{field} = {value}");
    }
}

#[test]
fn a_key_with_a_newline_in_saved_settings_is_a_one_line_error() {
    let grasp = pinch();
    let h = build(&grasp, Magnitude::NormalSum, &HierarchySettings::default()).unwrap();
    let edited = with_settings(&h.to_bytes(), |s| s.replacen('{', "{\"se\\neds\":1,", 1));
    let text = Hierarchy::from_bytes(&edited, &grasp, Magnitude::NormalSum)
        .unwrap_err()
        .to_string();
    assert!(!text.contains('\n'), "{text}");
}

#[test]
fn a_loaded_file_with_edited_but_valid_settings_still_answers_within_ray_shootings_interval() {
    let grasp = pinch();
    let h = build(&grasp, Magnitude::NormalSum, &HierarchySettings::default()).unwrap();
    let edited = with_settings(&h.to_bytes(), |s| replace_field(s, "seeds", "1"));
    let loaded = Hierarchy::from_bytes(&edited, &grasp, Magnitude::NormalSum).unwrap();
    let mut p =
        HierarchyPrepared::new(std::sync::Arc::new(loaded), HierarchySettings::default()).unwrap();
    let mut rs = RayShooting::new(RayShootingSettings::default())
        .prepare(&grasp, Magnitude::NormalSum)
        .unwrap();
    let w = Wrench::new(0.1, 0.2, 1.0, 0.01, 0.0, 0.005);
    let a = p.solve(&w).unwrap();
    let r = rs.solve(&w).unwrap();
    let (lo, up) = (r.lower_bound.unwrap(), r.upper_bound.unwrap());
    let s = a.sigma.unwrap();
    assert!(
        s >= lo * (1.0 - 1e-9) && s <= up * (1.0 + 1e-5),
        "{s} vs [{lo}, {up}]"
    );
}

#[test]
fn grasp_json_quoting_a_newline_is_a_one_line_error() {
    for text in [
        r#"{"contacts": [{"position": [0,0,0], "normal": [1,0,0], "m\nu": 0.5}]}"#,
        r#"{"contacts": [{"position": [0,0,0], "normal": [1,0,0], "mu": "0.\n5"}]}"#,
        "{\"contacts\": [{\"position\": [0,0,0], \"normal\": [1,0,0], \"mu\": 0.5, \"\u{2028}\r\": 1}]}",
    ] {
        let e = Grasp::from_json(text).unwrap_err().to_string();
        assert!(!e.contains('\n') && !e.contains('\r'), "{e}");
    }
}

/// A hierarchy built under one magnitude, its fingerprint forged to another's (CRC recomputed):
/// its vertices are not points of the other magnitude's set as stated, so its facets certify
/// little, but every answer must still be certified — a refinement that stalls from such a facet
/// falls back to a cold solve, whose answer is ray shooting's.
#[test]
fn a_file_of_another_magnitude_with_a_forged_fingerprint_answers_as_ray_shooting_does() {
    use grasp_solvers::random::wrench_directions;
    use grasp_solvers::{Status, SupportOracle, WrenchSet};
    use rand::SeedableRng;
    let grasp = pinch();
    for (built_for, loaded_as) in [
        (Magnitude::NormalMax, Magnitude::NormalSum),
        (Magnitude::WeightedMax, Magnitude::WeightedSum),
        (Magnitude::NormalSum, Magnitude::NormalMax),
        (Magnitude::WeightedSum, Magnitude::WeightedMax),
    ] {
        let h = build(&grasp, built_for, &HierarchySettings::default()).unwrap();
        let mut bytes = h.to_bytes();
        let forged = WrenchSet::new(&grasp, loaded_as).fingerprint();
        bytes[12..20].copy_from_slice(&forged.to_le_bytes());
        let n = bytes.len();
        let crc = crc32fast::hash(&bytes[..n - 4]);
        bytes[n - 4..].copy_from_slice(&crc.to_le_bytes());
        let Ok(loaded) = Hierarchy::from_bytes(&bytes, &grasp, loaded_as) else {
            continue; // refused outright: also fine
        };
        let mut p =
            HierarchyPrepared::new(std::sync::Arc::new(loaded), HierarchySettings::default())
                .unwrap();
        let mut rs = RayShooting::new(RayShootingSettings::default())
            .prepare(&grasp, loaded_as)
            .unwrap();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(16);
        for w in wrench_directions(&grasp, 40, &mut rng) {
            let a = p.solve(&w).unwrap();
            let r = rs.solve(&w).unwrap();
            assert_eq!(r.status, Status::Solved);
            assert_eq!(
                a.status,
                Status::Solved,
                "{built_for} file loaded as {loaded_as}: {a:?}"
            );
            let (lo, up) = (r.lower_bound.unwrap(), r.upper_bound.unwrap());
            let s = a.sigma.unwrap();
            assert!(
                s >= lo * (1.0 - 1e-9) && s <= up * (1.0 + 1e-5),
                "{s} vs [{lo}, {up}]"
            );
        }
    }
}
