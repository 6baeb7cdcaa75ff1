//! Obstacle-free closed loops (section 2.3 and section 4.3 of the paper) that check
//! the control laws on the kinematic arm: Fig. 11 (straight line at 36, 63, 90
//! mm/s, Table 5), Simulation 1 (back-and-forth curve, Table 1) and Simulation 2
//! (Jacobian with length errors).
//!
//! Per tick: `e = X_obj - X` (attitude wrapped), `dX = step(e) + dX_obj` (eq. 2/4,
//! `dX_obj` the object's displacement over the tick), `dTheta = J* dX` (DLS,
//! default parameters), joint speed clamped per joint at 2 rad/s, `Theta += dTheta`
//! (eq. 6). Run with `--nocapture` to see the tables.
#![allow(clippy::unwrap_used)]

use super::{CommonParams, ControlLaw, TaskController, VirtualController, VirtualParams};
use crate::arm::{ArmModel, JointLimits, joints_from};
use crate::dls::{Dls, DlsParams};
use crate::types::*;

const DT: f64 = 0.001;
const JOINT_SPEED: f64 = 2.0;

#[derive(Debug, Clone, Copy)]
struct Outcome {
    /// First time after which the position error stays below 1 mm, s.
    t_1mm: Option<f64>,
    /// First time after which the attitude error stays below 0.01 rad, s.
    t_att: Option<f64>,
    final_pos: f64,
    final_att: f64,
    /// Largest position error over the last second, mm.
    late_max_pos: f64,
    clamped_ticks: usize,
    /// Virtual controller only: sum over the run of the position norm of the
    /// proportional, integral and adaptive terms, mm.
    terms: [f64; 3],
}

fn pose_error(obj: &Pose, x: &Pose) -> Pose {
    let mut e = obj - x;
    e.z = wrap_angle(e.z);
    e
}

fn run(
    law: ControlLaw,
    model: &ArmModel,
    truth: &ArmModel,
    q0: &Joints,
    object: &dyn Fn(f64) -> Pose,
    dt: f64,
    duration: f64,
) -> Outcome {
    let limits = JointLimits::uniform(truth.joints(), -100.0, 100.0, JOINT_SPEED).unwrap();
    let mut ctrl = TaskController::new(law);
    let mut virt = match law {
        ControlLaw::Virtual(p) => Some(VirtualController::new(p)),
        ControlLaw::Common(_) => None,
    };
    let mut terms = [0.0; 3];
    let mut q = *q0;
    let n = (duration / dt).round() as usize;
    let (mut last_pos_above, mut last_att_above) = (Some(0.0), Some(0.0));
    let mut late_max_pos: f64 = 0.0;
    let mut clamped_ticks = 0;
    for k in 0..=n {
        let t = k as f64 * dt;
        let x = truth.pose(&q);
        let obj = object(t);
        let e = pose_error(&obj, &x);
        let pos = e.xy().norm();
        if pos >= 1.0 {
            last_pos_above = Some(t);
        }
        if e.z.abs() >= 0.01 {
            last_att_above = Some(t);
        }
        if t >= duration - 1.0 {
            late_max_pos = late_max_pos.max(pos);
        }
        if k == n {
            return Outcome {
                t_1mm: (pos < 1.0).then(|| last_pos_above.unwrap() + dt),
                t_att: (e.z.abs() < 0.01).then(|| last_att_above.unwrap() + dt),
                final_pos: pos,
                final_att: e.z.abs(),
                late_max_pos,
                clamped_ticks,
                terms,
            };
        }
        let next = object(t + dt);
        let dx_obj = pose_error(&next, &obj);
        let v_obj = dx_obj.xy().norm() / dt;
        let step = match virt.as_mut() {
            Some(vc) => {
                let t = vc.step_terms(&e, v_obj, dt);
                terms[0] += t.proportional.xy().norm();
                terms[1] += t.integral.xy().norm();
                terms[2] += t.adaptive.xy().norm();
                t.total()
            }
            None => ctrl.step(&e, v_obj, dt),
        };
        let dx = step + dx_obj;
        let j = model.jacobian(&model.frames(&q));
        let dq = Dls::new(&j, &DlsParams::default()).solve(&dx);
        let (qn, clamped) = limits.clamp_step(&q, &dq, dt);
        clamped_ticks += usize::from(clamped);
        q = qn;
    }
    unreachable!("the loop returns at k == n")
}

fn fig11_q0() -> Joints {
    joints_from(&[0.9, 0.2, 0.8, 0.5, 0.5, 0.5]).unwrap()
}

fn table2_q0() -> Joints {
    joints_from(&[0.3, 0.3, 0.6, 0.5, 0.5, 0.8]).unwrap()
}

/// Fig. 11 variants: start offset from the initial end-effector (mm) and heading of
/// the straight line. The first is the reference case (150 mm away, along +x).
const FIG11_LINES: [([f64; 2], [f64; 2]); 3] = [
    ([120.0, -90.0], [1.0, 0.0]),
    ([0.0, 100.0], [1.0, -1.0]),
    ([-120.0, -160.0], [1.0, 0.5]),
];

/// Fig. 11: a straight line at `speed` mm/s from `X0 + offset` along `heading`,
/// attitude constant 0.3 rad below the initial one.
fn fig11_object(speed: f64, offset: [f64; 2], heading: [f64; 2]) -> impl Fn(f64) -> Pose {
    let x0 = ArmModel::paper().pose(&fig11_q0());
    let h = Point::from(heading).normalize() * speed;
    move |t| {
        Pose::new(
            x0.x + offset[0] + h.x * t,
            x0.y + offset[1] + h.y * t,
            x0.z - 0.3,
        )
    }
}

/// Simulation 1: back and forth along an arc of radius 480 mm about the base,
/// polar angle `1.55 + 0.2 sin(2 (t + 0.95))` (period pi s, at most 192 mm/s),
/// attitude `0.7 sin(2 (t + 0.95)) + 2.07`. Starts 169 mm from the end-effector.
fn sim1_object(t: f64) -> Pose {
    let s = (2.0 * (t + 0.95)).sin();
    let a = 1.55 + 0.2 * s;
    Pose::new(480.0 * a.cos(), 480.0 * a.sin(), 0.7 * s + 2.07)
}

fn fmt_t(t: Option<f64>) -> String {
    t.map_or("never".into(), |t| format!("{t:.3}"))
}

fn print(label: &str, o: &Outcome) {
    println!(
        "{label:<34} t_1mm {:>6} s  t_0.01rad {:>6} s  final pos {:.4} mm  final att {:.2e} rad  \
         late max pos {:.4} mm  clamped ticks {}  sum|P,I,S| {:.1} {:.2e} {:.1} mm",
        fmt_t(o.t_1mm),
        fmt_t(o.t_att),
        o.final_pos,
        o.final_att,
        o.late_max_pos,
        o.clamped_ticks,
        o.terms[0],
        o.terms[1],
        o.terms[2]
    );
}

/// Section 4.3 / Fig. 11: virtual controller (Table 5) against the common method.
/// Reading A: the common method with `mu = k_p eta_0 mu_v = 0.015` (the Table 5
/// analogue of Simulation 1's 0.048 = k_p eta_0 mu_v, proportional parts equal).
/// Reading B: the common method with Simulation 1's `mu = 0.048`.
#[test]
fn fig11_virtual_controller_converges_sooner() {
    let arm = ArmModel::paper();
    let vp = VirtualParams::table5();
    let common_a = CommonParams {
        mu: vp.equivalent_common_mu(),
        ..CommonParams::default()
    };
    let common_b = CommonParams::default();
    println!("Fig. 11, start X0 = {:?}", arm.pose(&fig11_q0()).as_slice());
    for (offset, heading) in FIG11_LINES {
        let d0 = Point::from(offset).norm();
        println!("line from X0 + {offset:?} ({d0:.0} mm) heading {heading:?}");
        let mut previous_virtual: Option<f64> = None;
        for speed in [36.0, 63.0, 90.0] {
            let obj = fig11_object(speed, offset, heading);
            let duration = 5.0;
            let q0 = fig11_q0();
            let run_law = |law| run(law, &arm, &arm, &q0, &obj, DT, duration);
            let v = run_law(ControlLaw::Virtual(vp));
            let a = run_law(ControlLaw::Common(common_a));
            let b = run_law(ControlLaw::Common(common_b));
            let g =
                (vp.k_p * vp.eta(speed) + 0.5 * vp.k_s * vp.alpha(speed) * vp.eta(speed)) * vp.mu;
            print(&format!("{speed} mm/s virtual (Table 5)"), &v);
            print(&format!("{speed} mm/s common mu 0.015"), &a);
            print(&format!("{speed} mm/s common mu 0.048"), &b);
            let (tv, ta, tb) = (v.t_1mm.unwrap(), a.t_1mm.unwrap(), b.t_1mm.unwrap());
            println!(
                "  virtual / common(0.015) = {:.3}, virtual small-error gain {g:.4} per iteration",
                tv / ta
            );
            // The common loop is the linear first-order system e0 exp(-mu t / Delta T):
            // d0 falls to 1 mm after ln(d0) / (mu / Delta T) s whatever the speed.
            let t_linear = d0.ln() / (common_a.mu / common_a.iteration_period_s);
            assert!(
                (ta - t_linear).abs() < 0.02 * t_linear,
                "{ta} s vs {t_linear} s"
            );
            // Reading A: at least 30 % sooner at every speed.
            assert!(
                tv <= 0.7 * ta,
                "{speed} mm/s: virtual {tv} s vs common {ta} s"
            );
            // Faster objects are caught sooner (eta and alpha grow with speed).
            if let Some(prev) = previous_virtual {
                assert!(tv < prev, "{speed} mm/s: {tv} s not sooner than {prev} s");
            }
            previous_virtual = Some(tv);
            // Reading B does not show the claim: Table 5's small-error gain,
            // (k_p eta + k_s alpha eta / 2) mu = 0.028 .. 0.037 per iteration, is
            // below 0.048.
            assert!(
                tb < tv,
                "{speed} mm/s: common(0.048) {tb} s, virtual {tv} s"
            );
            assert!(v.final_att < 1e-3 && a.final_att < 1e-3);
            // The integral term is negligible (k_I = 1e-7).
            assert!(v.terms[1] < 0.02 * v.terms[0]);
        }
    }
}

/// Simulation 1 (Tables 1, 2): common `mu = 0.048` against the virtual controller
/// (`mu = 0.01`), back-and-forth curve.
#[test]
fn simulation1_virtual_controller_converges_sooner() {
    let arm = ArmModel::paper();
    let duration = 2.0 * std::f64::consts::PI;
    let run_law = |law| run(law, &arm, &arm, &table2_q0(), &sim1_object, DT, duration);
    let v = run_law(ControlLaw::Virtual(VirtualParams::table1()));
    let c = run_law(ControlLaw::Common(CommonParams::default()));
    println!(
        "Simulation 1, start X0 = {:?}, X_obj(0) = {:?}",
        arm.pose(&table2_q0()).as_slice(),
        sim1_object(0.0).as_slice()
    );
    print("sim1 virtual (Table 1)", &v);
    print("sim1 common mu 0.048", &c);
    let (tv, tc) = (v.t_1mm.unwrap(), c.t_1mm.unwrap());
    assert!(tv <= 0.7 * tc, "virtual {tv} s vs common {tc} s");
    assert!(v.t_att.unwrap() <= 0.7 * c.t_att.unwrap());
    // "the error with the virtual controller is smaller"
    assert!(v.late_max_pos <= c.late_max_pos);
}

/// Simulation 2: the controller's Jacobian from the perturbed lengths, the motion
/// from the true arm. Tracking still converges; the error stays small.
#[test]
fn simulation2_tracking_converges_with_jacobian_errors() {
    let truth = ArmModel::paper();
    let model = ArmModel::paper_perturbed();
    let duration = 2.0 * std::f64::consts::PI;
    for (label, law) in [
        ("virtual", ControlLaw::Virtual(VirtualParams::table1())),
        ("common 0.048", ControlLaw::Common(CommonParams::default())),
    ] {
        let exact = run(
            law,
            &truth,
            &truth,
            &table2_q0(),
            &sim1_object,
            DT,
            duration,
        );
        let hat = run(
            law,
            &model,
            &truth,
            &table2_q0(),
            &sim1_object,
            DT,
            duration,
        );
        print(&format!("sim2 {label} J"), &exact);
        print(&format!("sim2 {label} J-hat"), &hat);
        assert!(hat.late_max_pos < 5.0, "{label}: {hat:?}");
        assert!(hat.final_att < 0.01, "{label}: {hat:?}");
        assert!(hat.late_max_pos >= exact.late_max_pos * 0.999);
    }
}

/// The closed loop in seconds barely depends on the tick: 1 ms against 10 ms (the
/// paper's own iteration).
#[test]
fn closed_loop_barely_depends_on_the_tick() {
    let arm = ArmModel::paper();
    let obj = fig11_object(63.0, FIG11_LINES[0].0, FIG11_LINES[0].1);
    for law in [
        ControlLaw::Virtual(VirtualParams::table5()),
        ControlLaw::Common(CommonParams {
            mu: 0.015,
            ..CommonParams::default()
        }),
    ] {
        let fine = run(law, &arm, &arm, &fig11_q0(), &obj, 0.001, 5.0);
        let coarse = run(law, &arm, &arm, &fig11_q0(), &obj, 0.01, 5.0);
        print("tick 1 ms", &fine);
        print("tick 10 ms", &coarse);
        let (tf, tc) = (fine.t_1mm.unwrap(), coarse.t_1mm.unwrap());
        assert!((tf - tc).abs() < 0.05 * tf, "{law:?}: {tf} s vs {tc} s");
    }
    // Table 1's gains are high (about 0.34 per iteration near zero error), so the
    // discrete paper iteration differs more from the 1 ms loop; it still converges.
    let vp = ControlLaw::Virtual(VirtualParams::table1());
    let duration = 2.0 * std::f64::consts::PI;
    let fine = run(vp, &arm, &arm, &table2_q0(), &sim1_object, 0.001, duration);
    let coarse = run(vp, &arm, &arm, &table2_q0(), &sim1_object, 0.01, duration);
    print("sim1 virtual tick 1 ms", &fine);
    print("sim1 virtual tick 10 ms", &coarse);
    let (tf, tc) = (fine.t_1mm.unwrap(), coarse.t_1mm.unwrap());
    assert!((tf - tc).abs() < 0.15 * tf, "{tf} s vs {tc} s");
}

/// `TaskController` gives the same steps as the laws it wraps (the loops above call
/// `VirtualController` directly to see its terms).
#[test]
fn task_controller_dispatches_to_its_law() {
    let e = Pose::new(30.0, -20.0, 0.2);
    let vp = VirtualParams::table5();
    let mut tc = TaskController::new(ControlLaw::Virtual(vp));
    let mut vc = VirtualController::new(vp);
    for k in 0..5 {
        let ek = e * (1.0 - 0.1 * k as f64);
        assert_eq!(tc.step(&ek, 63.0, DT), vc.step(&ek, 63.0, DT));
    }
    tc.reset();
    vc.reset();
    assert_eq!(tc.step(&e, 63.0, DT), vc.step(&e, 63.0, DT));
    let cp = CommonParams::default();
    let mut tc = TaskController::new(ControlLaw::Common(cp));
    assert_eq!(tc.step(&e, 63.0, DT), cp.step(&e, DT));
}
