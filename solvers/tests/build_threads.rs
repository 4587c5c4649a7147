//! The build is the same whatever rayon's thread count (its parallel probes and facet checks are
//! collected in facet order): a hierarchy built on one thread and on two has the same leaves,
//! gaps, facets and saved tables, for force-closure grasps and a cone (not force closure), both
//! normal magnitudes; and a saved hierarchy (the descent's normals in `f32`) reloads to the
//! same tables, byte for byte.

use grasp_solvers::hierarchy::{BuildReport, HierarchySettings, build};
use grasp_solvers::random::{GraspSampler, Shape};
use grasp_solvers::{Contact, Grasp, Hierarchy, Magnitude};

/// Four contacts on one face of a box, pushing into it (not force closure, full-dimensional `W`).
fn box_face() -> Grasp {
    Grasp::new(
        (0..4)
            .map(|i| {
                let a = i as f64 * 1.7;
                Contact::new(i, [a.cos(), a.sin(), 1.0], [0.0, 0.0, -1.0], 0.5, 0.02).unwrap()
            })
            .collect(),
    )
    .unwrap()
}

fn on_threads(threads: usize, grasp: &Grasp, magnitude: Magnitude, eps: f64) -> Hierarchy {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let settings = HierarchySettings {
        epsilon: Some(eps),
        ..Default::default()
    };
    pool.install(|| build(grasp, magnitude, &settings).unwrap())
}

/// The report without its wall time (the one field that may differ).
fn untimed(r: &BuildReport) -> BuildReport {
    BuildReport {
        build_ms: 0.0,
        ..r.clone()
    }
}

/// The saved payload (after the 28-byte header, before the checksum) with the report's wall
/// time cut out: the settings, the report without `build_ms`, and the tables.
fn saved(h: &Hierarchy) -> (String, Vec<u8>) {
    let bytes = h.to_bytes();
    let payload = &bytes[28..bytes.len() - 4];
    let len = |at: usize| u64::from_le_bytes(payload[at..at + 8].try_into().unwrap()) as usize;
    let settings_end = 8 + len(0);
    let report_end = settings_end + 8 + len(settings_end);
    let report = String::from_utf8(payload[settings_end + 8..report_end].to_vec()).unwrap();
    let ms = format!("\"build_ms\":{},", h.report().build_ms);
    assert!(report.contains(&ms), "the report records its wall time");
    let mut rest = payload[..settings_end].to_vec();
    rest.extend_from_slice(&payload[report_end..]);
    (report.replace(&ms, ""), rest)
}

#[test]
fn one_thread_and_two_build_the_same_hierarchy_and_a_saved_one_reloads_to_the_same_tables() {
    let sampler = GraspSampler {
        shape: Shape::Sphere { radius: 1.0 },
        contacts: 4,
        ..Default::default()
    };
    let mut grasps: Vec<Grasp> = sampler
        .sample_many(17, 2)
        .unwrap()
        .into_iter()
        .map(|s| s.grasp)
        .collect();
    grasps.push(box_face());
    let mut parallel_sized = 0;
    for grasp in &grasps {
        for (magnitude, eps) in [(Magnitude::NormalSum, 0.05), (Magnitude::NormalMax, 0.3)] {
            let one = on_threads(1, grasp, magnitude, eps);
            let two = on_threads(2, grasp, magnitude, eps);
            assert_eq!(untimed(one.report()), untimed(two.report()), "{magnitude}");
            assert_eq!(one.leaf_normals(), two.leaf_normals(), "{magnitude}");
            assert_eq!(one.leaf_gaps(), two.leaf_gaps(), "{magnitude}");
            let ((report_one, one_saved), (report_two, two_saved)) = (saved(&one), saved(&two));
            assert_eq!(report_one, report_two, "{magnitude}");
            assert!(
                one_saved == two_saved,
                "{magnitude}: different tables saved"
            );
            // Insertions creating more facets than one thread's share (32) ran in parallel.
            let r = one.report();
            if r.facets_created > 64 * (r.insertions + 1) {
                parallel_sized += 1;
            }
            let loaded = Hierarchy::from_bytes(&one.to_bytes(), grasp, magnitude).unwrap();
            assert!(
                loaded.to_bytes() == one.to_bytes(),
                "{magnitude}: a reloaded hierarchy saves other bytes"
            );
            assert_eq!(loaded.leaf_normals(), one.leaf_normals(), "{magnitude}");
        }
    }
    assert!(
        parallel_sized >= 4,
        "{parallel_sized} builds large enough to split"
    );
}
