//! The generator: deterministic, and every scene it keeps passes its exclusions.

use super::*;
use crate::sim::clearance;
use crate::types::{MAX_OBSTACLES, Obstacle};
use proptest::prelude::*;

#[test]
fn same_seed_and_index_give_the_same_scene_and_others_differ() {
    let d = Distribution::default();
    let a = generate(&d, 7, 3);
    let b = generate(&d, 7, 3);
    assert_eq!(a, b);
    assert_ne!(a.scenario, generate(&d, 7, 4).scenario);
    assert_ne!(a.scenario, generate(&d, 8, 3).scenario);
}

#[test]
fn the_distribution_is_what_it_says_over_many_scenes() {
    let d = Distribution::default();
    let mut joints = std::collections::BTreeSet::new();
    let mut kinds = std::collections::BTreeSet::new();
    let mut counts = std::collections::BTreeSet::new();
    let mut excluded = ExclusionCounts::default();
    for i in 0..200 {
        let g = generate(&d, 1, i);
        assert!(!g.gave_up, "scene {i}");
        excluded.merge(&g.excluded);
        let s = &g.scenario;
        joints.insert(s.arm.lengths_mm.len());
        counts.insert(s.obstacles.len());
        let kind = |m: &Motion| {
            format!("{m:?}")
                .split_whitespace()
                .next()
                .map(str::to_owned)
        };
        kinds.insert(kind(&s.object.motion));
        for o in &s.obstacles {
            assert!((10.0..=40.0).contains(&o.radius_mm));
            kinds.insert(kind(&o.motion));
            let v = o.motion.velocity(1.0).norm();
            assert!(v <= 20.0 + 1e-3, "obstacle speed {v}");
        }
        let v = s.object.motion.velocity(1.0).norm();
        assert!(v <= 25.0 + 1e-3, "object speed {v}");
    }
    assert_eq!(joints.into_iter().collect::<Vec<_>>(), vec![4, 6, 8]);
    assert_eq!(counts.len(), 8, "{counts:?}");
    assert!(kinds.len() >= 4, "{kinds:?}");
    // Every kind of exclusion happens in 200 scenes (else the checks test nothing),
    // except a trapped link 1, about one draw in a thousand
    // (`a_trapped_link_1_is_drawn_again_in_the_default_distribution`).
    for e in Exclusion::ALL {
        if e != Exclusion::BaseLinkTrapped {
            assert!(excluded.of(e) > 0, "{} never excluded", e.name());
        }
    }
}

#[test]
fn a_trapped_link_1_is_drawn_again_in_the_default_distribution() {
    // Scene 177 of seed 3: the first draw let an obstacle drive link 1 into joint
    // 1's limit (it touched with every controller tried); it is drawn again.
    let d = Distribution::default();
    let g = generate(&d, 3, 177);
    assert_eq!(
        g.excluded.of(Exclusion::BaseLinkTrapped),
        1,
        "{:?}",
        g.excluded
    );
    assert!(!base_link_trapped(&g.scenario));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    #[test]
    fn every_kept_scene_passes_its_exclusions_and_reads_back(seed in 0u64..1000, index in 0u64..1000) {
        let d = Distribution::default();
        let g = generate(&d, seed, index);
        prop_assert!(!g.gave_up);
        let s = &g.scenario;
        s.validate().map_err(|e| TestCaseError::fail(e.to_string()))?;
        let back = Scenario::from_toml(&s.to_toml()).map_err(|e| TestCaseError::fail(e.to_string()))?;
        prop_assert_eq!(&back, s);
        let cfg = s.sim_config(0.001).map_err(|e| TestCaseError::fail(e.to_string()))?;
        let frames = cfg.true_arm.frames(&cfg.initial);
        let mut buf = [Obstacle::still(Point::zeros(), 0.0); MAX_OBSTACLES];
        let n = cfg.scene.obstacles_at(0.0, &mut buf);
        prop_assert!(clearance(&frames, &buf[..n]) > 0.0, "an obstacle overlaps the arm at t = 0");
        prop_assert!(!base_link_trapped(s), "link 1 trapped");
        let reach = cfg.true_arm.reach();
        let mut t = 0.0;
        while t <= s.duration_s {
            let x = cfg.scene.object_pose(t);
            let r = x.xy().norm();
            prop_assert!(r >= 0.3 * reach - 1e-6 && r <= 0.85 * reach + 1e-6, "object at {r} mm of reach {reach}");
            let n = cfg.scene.obstacles_at(t, &mut buf);
            for o in &buf[..n] {
                prop_assert!(o.centre.norm() >= o.radius + d.base_margin_mm, "obstacle over the base at {t}");
                prop_assert!((x.xy() - o.centre).norm() >= o.radius, "object through an obstacle at {t}");
            }
            t += 0.05;
        }
    }
}
