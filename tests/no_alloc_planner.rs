//! The planner thread's update (`ScenePlanner::observe` + `ScenePlanner::plan`)
//! never calls the allocator after construction, whichever predictor the
//! registry holds: prediction with radii, the uncertain eq. 22 and the path
//! choice all run in preallocated buffers. The control case shows the counter
//! counts (so the test can fail).

use std::hint::black_box;

use pursuit_client::measurement::planner::{OBSERVATION_HZ, observation};
use pursuit_core::arm::{ArmModel, joints_from};
use pursuit_core::pipeline::{PipelineParams, ScenePlanner};
use pursuit_core::predict::{PredictMode, PredictParams};
use pursuit_rt::alloc_count::{CountingAlloc, count_a_vec_push, count_allocs};

#[global_allocator]
static A: CountingAlloc = CountingAlloc;

#[test]
fn control_the_counter_sees_a_vec_push() {
    let n = count_a_vec_push();
    assert!(n >= 1, "a Vec push must count, got {n}");
}

#[test]
fn planner_update_allocates_nothing_in_any_mode() {
    let arm = ArmModel::paper();
    let q0 = joints_from(&[0.3, 0.3, 0.6, 0.5, 0.5, 0.8]).expect("six joints fit");
    let frames = arm.frames(&q0);
    for mode in PredictMode::ALL {
        let params = PipelineParams {
            predict: PredictParams {
                mode,
                ..PredictParams::default()
            },
            ..PipelineParams::default()
        };
        let mut planner = ScenePlanner::new(params).expect("valid parameters");
        let fill = (params.observe_s * OBSERVATION_HZ).round() as usize;
        for k in 0..fill {
            planner.observe(&observation(k as f64 / OBSERVATION_HZ, 16));
        }
        // Warm-up: the first plan fills the path buffers to their capacity.
        assert!(planner.plan(&frames, arm.reach()).is_some(), "{mode}");
        let obs: Vec<_> = (fill..fill + 200)
            .map(|k| observation(k as f64 / OBSERVATION_HZ, 16))
            .collect();
        let n = count_allocs(|| {
            for o in &obs {
                planner.observe(o);
                black_box(planner.plan(&frames, arm.reach()));
            }
        });
        assert_eq!(n, 0, "{mode}: {n} allocations in 200 updates");
    }
}
