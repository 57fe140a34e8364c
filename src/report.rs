//! Human and machine renderings of a nominal step for `gaitlab gait`.

use gaitlab::gait::{Gait, NominalStep};
use gaitlab::robot::Capability;
use serde::Serialize;
use std::fmt::Write;

/// The JSON object of `gaitlab gait --json`: exactly these keys.
#[derive(Serialize)]
pub struct GaitJson {
    ballistic_time: f64,
    step_length: f64,
    step_width: f64,
    step_time: f64,
    dcm_offset: [f64; 3],
    takeoff_velocity: [f64; 3],
    omega0: f64,
    mode: &'static str,
}

impl From<&NominalStep> for GaitJson {
    fn from(n: &NominalStep) -> Self {
        Self {
            ballistic_time: n.ballistic_time,
            step_length: n.step.x,
            step_width: n.step.y,
            step_time: n.step_time,
            dcm_offset: n.dcm_offset.into(),
            takeoff_velocity: n.takeoff_velocity.into(),
            omega0: n.omega0,
            mode: n.mode.name(),
        }
    }
}

/// A readable table of the nominal step.
pub fn gait_table(n: &NominalStep) -> String {
    let v3 = |v: &nalgebra::Vector3<f64>| format!("[{:+.6}, {:+.6}, {:+.6}]", v.x, v.y, v.z);
    let mut s = String::new();
    let rows = [
        ("mode", n.mode.name().to_string(), ""),
        ("stance foot", n.stance_foot.name().to_string(), ""),
        ("ω", format!("{:.6}", n.omega), "rad/s"),
        ("ω0 = √(g/z0)", format!("{:.6}", n.omega0), "rad/s"),
        ("stance time Ts", format!("{:.6}", n.stance_time), "s"),
        ("ballistic time Tf", format!("{:.6}", n.ballistic_time), "s"),
        ("flight time", format!("{:.6}", n.flight()), "s"),
        ("step time T", format!("{:.6}", n.step_time), "s"),
        ("step length Δu_x", format!("{:+.6}", n.step.x), "m"),
        ("step width Δu_y", format!("{:+.6}", n.step.y), "m"),
        ("DCM offset b", v3(&n.dcm_offset), "m"),
        ("take-off velocity", v3(&n.takeoff_velocity), "m/s"),
    ];
    for (name, value, unit) in rows {
        let _ = writeln!(s, "{name:<20} {value} {unit}");
    }
    s.trim_end().to_string()
}

/// What the robot's capability model says of `gait`: its peak demands, or the limit it exceeds.
pub fn robot_line(capability: &Capability, gait: &Gait) -> String {
    let limit = capability.torque_limit();
    match capability.judge(gait) {
        Ok(d) => format!(
            "{:<20} can, at {limit:.2} N·m: stance {} {:.2} N·m at {}, swing {} {:.2} N·m, \
             hip to foot {:.3}–{:.3} m",
            "robot",
            d.stance.0,
            d.stance.1,
            d.stance.2,
            d.swing.0,
            d.swing.1,
            d.reach[0],
            d.reach[1]
        ),
        Err(e) => format!("{:<20} cannot, at {limit:.2} N·m: {e}", "robot"),
    }
}

/// The numbers behind the stepper's online bounds: the reach and the swing foot's acceleration.
pub fn step_limits_line(capability: &Capability) -> String {
    let l = capability.step_limits();
    let on = l.bounds;
    let state = |b: bool| if b { "on" } else { "off" };
    format!(
        "{:<20} hip to foot ≤ {:.3} m (reach {}, reach as the widest step {}), swing foot {:.0} \
         m/s² along x, {:.0} along y and {:.0} along z (flight step {}, flight landing {}, swing \
         time {}, landing {}, landing reach {}, take-off {})",
        "robot bounds",
        l.reach,
        state(on.reach),
        state(on.reach_width),
        l.swing_acceleration[0],
        l.swing_acceleration[1],
        l.swing_acceleration[2],
        state(on.flight_step),
        state(on.flight_landing),
        state(on.swing_time),
        state(on.landing),
        state(on.landing_reach),
        state(on.takeoff)
    )
}
