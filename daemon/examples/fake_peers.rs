//! A stand-in plant (ideal: reaches each command at once, 1 kHz) and scene (noise-free
//! fig12 observations at 50 Hz) for trying `pursuitd` before `sim-plant` exists:
//!
//! ```text
//! cargo run --release -p pursuitd --example fake_peers -- PREFIX SECONDS
//! cargo run --release -p pursuitd -- --prefix PREFIX --duration SECONDS --stats-dir DIR
//! ```
//!
//! It prints the daemon's status once a second.

use std::time::{Duration, Instant};

use iceoryx2::prelude::*;
use pursuit_interface::daemon_to_plant::COMMAND_HOLD;
use pursuit_interface::{
    DaemonStatus, Header, JointCommand, JointState, Observation, Phase, ServiceNames,
    iceoryx2_config, open_node, publisher, subscriber,
};
use pursuit_rt::clock::monotonic_ns;
use pursuitd::scenario::ideal_observation;

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let prefix = args.next().unwrap_or_else(|| "pursuit".into());
    let seconds: f64 = args.next().map_or(Ok(20.0), |s| s.parse())?;
    let names = ServiceNames::new(&prefix)?;
    let config = iceoryx2_config(&names, None)?;
    let node = open_node::<ipc::Service>(&config, "fake-peers")?;
    let state_pub = publisher::<_, JointState>(&node, &names)?;
    let obs_pub = publisher::<_, Observation>(&node, &names)?;
    let cmd_sub = subscriber::<_, JointCommand>(&node, &names)?;
    let status_sub = subscriber::<_, DaemonStatus>(&node, &names)?;
    let scenario = pursuitd::scenario::load_scenario("fig12", &[])?;
    let scene = scenario.scene();
    let mut q = [0.0; 12];
    q[..6].copy_from_slice(&scenario.arm.initial_rad);
    let (mut seq, mut obs_seq, mut echo) = (0u64, 0u64, (0u64, 0u64));
    let start = Instant::now();
    let start_ns = monotonic_ns();
    let mut next_obs = start;
    let mut next_print = start;
    let src = std::process::id();
    while start.elapsed().as_secs_f64() < seconds {
        std::thread::sleep(Duration::from_micros(1000));
        if let Some(r) = cmd_sub.latest()? {
            let c = r.message;
            if c.flags & COMMAND_HOLD == 0 {
                q[..6].copy_from_slice(&c.position_rad[..6]);
            }
            echo = (c.header.sequence, c.header.stamp_ns);
        }
        seq += 1;
        let mut s = JointState {
            header: Header::new(src, seq, monotonic_ns()),
            joint_count: 6,
            last_command_sequence: echo.0,
            last_command_stamp_ns: echo.1,
            position_rad: q,
            ..JointState::default()
        };
        for i in 0..6 {
            s.position_min_rad[i] = -2.9;
            s.position_max_rad[i] = 2.9;
            s.velocity_max_rad_s[i] = 2.0;
        }
        state_pub.send(&s)?;
        if Instant::now() >= next_obs {
            next_obs += Duration::from_millis(20);
            obs_seq += 1;
            let now = monotonic_ns();
            let t = (now - start_ns) as f64 * 1e-9;
            let m = ideal_observation(&scene, t, Header::new(src + 1, obs_seq, now), 0);
            obs_pub.send(&m)?;
        }
        if Instant::now() >= next_print {
            next_print += Duration::from_secs(1);
            if let Some(r) = status_sub.latest()? {
                let st = r.message;
                let tc = st.latency[1];
                println!(
                    "t {:5.1} s  phase {:9}  path C{}  ticks {}  missed {}  tick p99 {:.1} us",
                    start.elapsed().as_secs_f64(),
                    Phase::from_u32(st.phase).map_or("?", |p| p.name()),
                    st.path,
                    st.ticks,
                    st.missed_deadlines,
                    tc.p99_ns as f64 / 1e3
                );
            }
        }
    }
    Ok(())
}
