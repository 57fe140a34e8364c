//! The simulation's own thread, as MuJoCo's `simulate` runs it: the thread steps the [`Session`]
//! to the wall clock at the chosen speed, whatever the frame rate, and each frame locks it
//! briefly to read the latest tick and to hand over commands. A slow rasteriser then costs
//! frames, not simulated time.

use super::panels::Sample;
use super::session::{Command, Session};
use nalgebra::Vector3;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// Most wall time the simulation lags behind the clock before the rest is dropped rather than
/// caught up [s]: a stall (a debugger, a suspended laptop, a CPU that cannot keep up) does not
/// replay in a burst.
const MAX_LAG: f64 = 0.1;
/// The window over which the thread measures its real-time factor [s].
const RATE_WINDOW: f64 = 0.5;
/// Stiffness of the Ctrl+drag spring [N/m] and the most it stretches [m].
const SPRING: (f64, f64) = (60.0, 0.15);
/// The plots sample at 100 Hz: 10 samples per 0.1 s stance, and light enough to draw on a
/// software rasteriser (at 200 Hz the plots halved its frame rate).
const SAMPLE_EVERY: u64 = 10;
/// Most plot samples kept for the window between two of its frames.
const MAX_SAMPLES: usize = 2000;

/// How the window wants the simulation to run.
#[derive(Debug, Clone, Copy)]
pub struct Pace {
    /// Paused: no ticks but single steps.
    pub paused: bool,
    /// Simulated seconds per wall second.
    pub speed: f64,
    /// One tick asked for (the `.` key); taken by the thread.
    pub single_step: bool,
}

/// A Ctrl+drag in progress: the link, the grabbed point in the link's frame [m], and the world
/// point the cursor holds it toward [m].
#[derive(Debug, Clone, Copy)]
pub struct Spring {
    pub link: usize,
    pub local: Vector3<f64>,
    pub goal: Vector3<f64>,
}

/// What the thread and the window share, behind one lock.
pub struct Live {
    /// The simulation.
    pub session: Session,
    /// Set by the window every frame.
    pub pace: Pace,
    /// Set by the window while a Ctrl+drag holds; pulled every tick.
    pub spring: Option<Spring>,
    /// Plot samples since the window last took them.
    pub samples: Vec<Sample>,
    /// Seconds simulated since the window opened, resets included.
    pub simulated: f64,
    /// Simulated over wall time in the last window while running, `None` while paused or
    /// fallen.
    pub real_time_factor: Option<f64>,
    /// When the thread last had to drop time it could not catch up.
    pub dropped: Option<Instant>,
    /// Wall time not yet simulated, times the speed [s]; zeroed by resets.
    pub backlog: f64,
    /// When the thread last counted the wall clock; a reset sets it to now, so that the time
    /// it took is not caught up.
    pub clock: Instant,
    /// The error that stopped the thread.
    pub error: Option<anyhow::Error>,
}

impl Live {
    /// One control tick with the spring's pull, and its plot sample.
    fn tick(&mut self) -> anyhow::Result<()> {
        if let Some(Spring { link, local, goal }) = self.spring {
            let pose = self.session.runner().link_poses()[link];
            let anchor = (pose * nalgebra::Point3::from(local)).coords;
            let stretch = goal - anchor;
            let stretch = stretch * (SPRING.1 / stretch.norm().max(SPRING.1)).min(1.0);
            self.session.apply(Command::Pull {
                link,
                point: anchor,
                force: SPRING.0 * stretch,
            })?;
        }
        let dt = self.session.runner().config().sim.dt;
        let tick = self.session.step()?;
        self.simulated += dt;
        let index = (tick.time / dt).round() as u64;
        if self.samples.len() >= MAX_SAMPLES {
            // No window took them (minimised): the oldest go, as the plots would drop them.
            self.samples.drain(..MAX_SAMPLES / 2);
        }
        if index.is_multiple_of(SAMPLE_EVERY) || tick.fall.is_some() {
            let st = &tick.stepper;
            self.samples.push(Sample {
                t: tick.time,
                com: tick.com.com.into(),
                dcm: st.dcm.into(),
                vrp: st.vrp.map_or([f64::NAN; 3], |v| v.into()),
                step_time: st.plan.step_time,
            });
        }
        Ok(())
    }

    fn fallen(&self) -> bool {
        self.session
            .last_tick
            .as_ref()
            .is_some_and(|t| t.fall.is_some())
    }
}

/// The state the thread and the window share.
#[derive(Clone)]
pub(crate) struct Shared(Arc<Mutex<Live>>);

impl Shared {
    /// Locked. Hold it briefly: the thread waits for it every tick.
    pub fn lock(&self) -> MutexGuard<'_, Live> {
        // A panic on the thread poisons the lock; what it left is still the last state.
        self.0.lock().unwrap_or_else(|p| p.into_inner())
    }
}

/// The simulation thread and the state it shares with the window.
pub struct Physics {
    live: Shared,
    quit: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl Physics {
    /// Shares `session`, stepped once so that there is a tick to draw; the thread starts with
    /// [`Physics::start`].
    pub fn new(mut session: Session) -> anyhow::Result<Self> {
        if session.last_tick.is_none() {
            session.step()?;
        }
        let live = Live {
            session,
            pace: Pace {
                paused: false,
                speed: 1.0,
                single_step: false,
            },
            spring: None,
            samples: Vec::new(),
            simulated: 0.0,
            real_time_factor: None,
            dropped: None,
            backlog: 0.0,
            clock: Instant::now(),
            error: None,
        };
        Ok(Self {
            live: Shared(Arc::new(Mutex::new(live))),
            quit: Arc::new(AtomicBool::new(false)),
            thread: None,
        })
    }

    /// Starts stepping (once; the window calls it when it opens).
    pub fn start(&mut self) -> anyhow::Result<()> {
        if self.thread.is_some() {
            return Ok(());
        }
        let (live, quit) = (self.live.clone(), self.quit.clone());
        let thread = std::thread::Builder::new()
            .name("gaitlab physics".into())
            .spawn(move || run(&live, &quit))?;
        self.thread = Some(thread);
        Ok(())
    }

    /// The shared state, locked. Hold it briefly: the thread waits for it every tick.
    pub fn lock(&self) -> MutexGuard<'_, Live> {
        self.live.lock()
    }

    /// A handle on the shared state that borrows nothing of `self`.
    pub(crate) fn shared(&self) -> Shared {
        self.live.clone()
    }

    /// Whether the thread has ended (an error, reported in [`Live::error`], or a panic).
    pub fn ended(&self) -> bool {
        self.thread.as_ref().is_some_and(|t| t.is_finished())
    }

    /// Stops the thread and waits for it.
    pub fn stop(&mut self) {
        self.quit.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take()
            && t.join().is_err()
        {
            self.lock().error = Some(anyhow::anyhow!("the physics thread panicked"));
        }
    }
}

impl Drop for Physics {
    fn drop(&mut self) {
        self.stop();
    }
}

/// The thread: every round adds the wall time since the last round (times the speed) to the
/// backlog, steps the whole ticks in it, and sleeps until the next tick is due. A thread that
/// was not scheduled for a while catches up; one behind by more than [`MAX_LAG`] drops the rest.
fn run(live: &Shared, quit: &AtomicBool) {
    let mut window = (Instant::now(), 0.0);
    while !quit.load(Ordering::Relaxed) {
        let mut l = live.lock();
        // The clock is read under the lock: the time a reset held it is not owed.
        let now = Instant::now();
        let gap = now.duration_since(l.clock).as_secs_f64();
        l.clock = now;
        let dt = l.session.runner().config().sim.dt;
        let mut ticks = 0;
        let single = std::mem::take(&mut l.pace.single_step);
        if single {
            ticks = 1;
        } else if l.pace.paused || l.fallen() {
            l.backlog = 0.0;
        } else {
            l.backlog += gap * l.pace.speed;
            if l.backlog > MAX_LAG * l.pace.speed {
                l.backlog = MAX_LAG * l.pace.speed;
                l.dropped = Some(now);
            }
            ticks = (l.backlog / dt).floor() as usize;
        }
        let mut done = 0;
        // Read again under the lock every tick: a pause or a reset may have come between.
        while done < ticks && !l.fallen() && (single || (!l.pace.paused && l.backlog >= dt)) {
            if let Err(e) = l.tick() {
                l.error = Some(e);
                return;
            }
            l.backlog = (l.backlog - dt).max(0.0);
            done += 1;
            // Unlocked between ticks, so that a frame waits for one tick at most.
            drop(l);
            l = live.lock();
        }
        window.1 += done as f64 * dt;
        let elapsed = window.0.elapsed().as_secs_f64();
        if elapsed >= RATE_WINDOW {
            let running = !l.pace.paused && !l.fallen();
            l.real_time_factor = running.then_some(window.1 / elapsed);
            window = (Instant::now(), 0.0);
        }
        // The next tick is due when the backlog holds one; paused or fallen, nothing is due.
        let wait = if l.pace.paused || l.fallen() {
            0.01
        } else {
            ((dt - l.backlog) / l.pace.speed.max(1e-3)).clamp(2e-4, 0.01)
        };
        drop(l);
        std::thread::sleep(Duration::from_secs_f64(wait));
    }
}
