//! Criterion: one control tick at 4 obstacles, ours (`Tracker::tick`) against the
//! naive tick (heap `DMatrix`, SVD pseudo-inverse, dense projector), on the
//! closed-loop scene of `pursuit bench` (`pursuit_client::measurement::tick::TickScene`).
//! Run: `cargo bench -p pursuit-client --bench tick`.

use criterion::{Criterion, criterion_group, criterion_main};
use pursuit_client::measurement::tick::{DT, TickScene};
use std::hint::black_box;

fn ticks(c: &mut Criterion) {
    let mut g = c.benchmark_group("tick_4_obstacles");
    let mut scene = TickScene::new(4);
    let mut ours = TickScene::tracker();
    g.bench_function("ours", |b| {
        b.iter(|| {
            let (q, goal, obstacles, restart) = scene.next_inputs();
            if restart {
                ours.reset();
            }
            let out = ours.tick(black_box(&q), &goal, obstacles, DT);
            scene.apply(black_box(out).command);
        })
    });
    let mut scene = TickScene::new(4);
    let mut naive = TickScene::naive();
    g.bench_function("naive", |b| {
        b.iter(|| {
            let (q, goal, obstacles, restart) = scene.next_inputs();
            if restart {
                naive.reset();
            }
            let command = naive.tick(black_box(&q), &goal, obstacles, DT);
            scene.apply(black_box(command));
        })
    });
    g.finish();
}

criterion_group!(benches, ticks);
criterion_main!(benches);
