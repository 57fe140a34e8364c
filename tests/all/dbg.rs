fn run(name: &str, gait: gaitlab::gait::GaitParams, limit: Option<f64>, secs: f64) {
    use gaitlab::robot::*; use gaitlab::runner::*; use gaitlab::stepper::*;
    let mut cfg = RunnerConfig::default();
    cfg.gait = gait;
    cfg.sim.torque_limit = limit;
    let mut r = Runner::new(RobotDescription::bolt(), cfg).unwrap();
    let n = (secs / 0.001) as usize;
    let mut peak = [0.0f64; 6];
    let mut touch = vec![];
    let mut flight_ticks = 0; let mut ticks = 0;
    let mut x2 = None; let mut last = None;
    let mut rpy_max = 0.0f64;
    for i in 0..n {
        let f = r.step();
        for d in 0..6 { peak[d] = peak[d].max(f.wbc.torques[d].abs()); }
        if f.stepper.event == Some(StepEvent::Touchdown) { touch.push(f.time); }
        if f.time > secs - 2.0 { if x2.is_none() { x2 = Some((f.time, f.com.com)); } ticks += 1; if f.stepper.phase == Phase::Flight { flight_ticks += 1; } }
        let (ro, pi, _) = f.state.world_T_base.rotation.euler_angles(); rpy_max = rpy_max.max(ro.abs()).max(pi.abs());
        last = Some((f.time, f.com.com));
        if f.fall.is_some() { eprintln!("{name}: FELL at {:.3}: {:?}", f.time, f.fall); return; }
        let _ = i;
    }
    let (t0, c0) = x2.unwrap(); let (t1, c1) = last.unwrap();
    let v = (c1 - c0) / (t1 - t0);
    let dts: Vec<f64> = touch.windows(2).map(|w| w[1]-w[0]).collect();
    let mean_t = dts.iter().rev().take(6).sum::<f64>() / 6.0;
    eprintln!("{name}: ok v=({:+.3},{:+.3}) steps={} meanT(last6)={:.3} flight={:.2} peak={:?} tilt_max={:.2}", v.x, v.y, touch.len(), mean_t, flight_ticks as f64 / ticks as f64, peak.map(|p| (p*100.0).round()/100.0), rpy_max);
}
#[test]
fn dbg_gaits() {
    use gaitlab::gait::*;
    let lipm = GaitParams::bolt_lipm_walking();
    let runp = GaitParams::bolt_running();
    run("walk-in-place", lipm, None, 5.0);
    run("walk-forward 0.3", lipm.with_velocity(0.3, 0.0), None, 5.0);
    run("walk-sideways 0.1", lipm.with_velocity(0.0, 0.1), None, 5.0);
    run("run-in-place", runp, None, 5.0);
    run("run-in-place nolimit", runp, Some(100.0), 5.0);
    run("run-forward 1.0 nolimit", runp.with_velocity(1.0, 0.0), Some(100.0), 5.0);
}
#[test]
fn dbg_force() {
    use gaitlab::robot::*; use gaitlab::runner::*; use gaitlab::gait::*; use gaitlab::stepper::*;
    let mut cfg = RunnerConfig::default();
    cfg.gait = GaitParams::bolt_lipm_walking().with_velocity(0.3, 0.0);
    let mut r = Runner::new(RobotDescription::bolt(), cfg).unwrap();
    for _ in 0..3000 {
        let f = r.step();
        if f.time > 2.0 && f.time < 2.4 && (f.time * 1000.0).round() as i64 % 10 == 0 {
            let cmd = f.wbc.stance_force.unwrap_or_default();
            let meas = match f.stepper.stance_foot { Foot::Left => f.contacts.left, Foot::Right => f.contacts.right }.map(|c| c.force).unwrap_or_default();
            let d = f.com.com - f.stepper.stance_position;
            let vc = d * (1.253877 * f.stepper.nominal.omega.powi(2));
            eprintln!("t={:.3} ph={:.3} cmd=({:+.2},{:+.2},{:+.2}) meas=({:+.2},{:+.2},{:+.2}) vc=({:+.2},{:+.2},{:+.2}) step={:?} b={:?}", f.time, f.stepper.phase_time, cmd.x, cmd.y, cmd.z, meas.x, meas.y, meas.z, vc.x, vc.y, vc.z, f.stepper.event, f.stepper.plan.dcm_offset.as_slice());
        }
    }
}
#[test]
fn dbg_run() {
    use gaitlab::robot::*; use gaitlab::runner::*; use gaitlab::gait::*; use gaitlab::stepper::*;
    let mut cfg = RunnerConfig::default();
    cfg.gait = GaitParams::bolt_running();
    cfg.sim.torque_limit = Some(100.0);
    let mut r = Runner::new(RobotDescription::bolt(), cfg).unwrap();
    for _ in 0..5000 {
        let f = r.step();
        if f.stepper.event.is_some() {
            let (ro, pi, ya) = f.state.world_T_base.rotation.euler_angles();
            eprintln!("t={:.3} {:?} st={} com=({:+.3},{:+.3},{:.3}) v=({:+.2},{:+.2},{:+.2}) rpy=({:+.2},{:+.2},{:+.2}) Ts={:.3} Tf={:.3} next=({:+.3},{:+.3}) L={} R={} fb={:?} rel={:?}",
              f.time, f.stepper.event.unwrap(), f.stepper.stance_foot, f.com.com.x, f.com.com.y, f.com.com.z - f.stepper.stance_position.z, f.com.com_vel.x, f.com.com_vel.y, f.com.com_vel.z, ro, pi, ya, f.stepper.plan.stance_time, f.stepper.plan.flight_time, f.stepper.plan.next_foot.x, f.stepper.plan.next_foot.y, f.contacts.left.is_some(), f.contacts.right.is_some(), f.stepper.fallback.as_ref().map(|x| x.reason.to_string()), f.stepper.bounds.relaxed);
        }
        if f.fall.is_some() { eprintln!("FALL {:?} at {}", f.fall, f.time); break; }
    }
}
