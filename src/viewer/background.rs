//! Sweeps the viewer computes in the background, on one spare core, for the robustness panel
//! and the gait explorer: the cells arrive as they finish, with the progress, and a cancel that
//! takes effect after the cell in flight.

use crate::sweep::SweepSpec;
use serde_json::Value;
use std::collections::BTreeMap;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc::{Receiver, TryRecvError, channel};

enum Message {
    Cell(usize, Value),
    Failed(String),
}

/// A sweep running on its own thread.
pub struct SweepJob {
    total: usize,
    done: Arc<AtomicUsize>,
    cancel: Arc<AtomicBool>,
    rx: Receiver<Message>,
    /// The cells finished so far, by index.
    pub cells: BTreeMap<usize, Value>,
    /// Why it stopped early.
    pub error: Option<String>,
    finished: bool,
}

impl SweepJob {
    /// Starts `cells` of `spec` (prepared first, on the same thread).
    pub fn spawn(spec: SweepSpec, cells: Vec<usize>) -> Self {
        let (tx, rx) = channel();
        let done = Arc::new(AtomicUsize::new(0));
        let cancel = Arc::new(AtomicBool::new(false));
        let total = cells.len();
        let (d, c) = (done.clone(), cancel.clone());
        std::thread::spawn(move || {
            let prepared = match spec.prepare() {
                Ok(p) => p,
                Err(e) => {
                    let _ = tx.send(Message::Failed(format!("{e:#}")));
                    return;
                }
            };
            for i in cells {
                if c.load(Ordering::SeqCst) {
                    return;
                }
                match prepared.run_cell(i) {
                    Ok(cell) => {
                        d.fetch_add(1, Ordering::SeqCst);
                        if tx.send(Message::Cell(i, cell)).is_err() {
                            return;
                        }
                    }
                    Err(e) => {
                        let _ = tx.send(Message::Failed(format!("cell {i}: {e:#}")));
                        return;
                    }
                }
            }
        });
        Self {
            total,
            done,
            cancel,
            rx,
            cells: BTreeMap::new(),
            error: None,
            finished: total == 0,
        }
    }

    /// Takes the cells finished since the last poll; true when some arrived.
    pub fn poll(&mut self) -> bool {
        let mut got = false;
        loop {
            match self.rx.try_recv() {
                Ok(Message::Cell(i, v)) => {
                    self.cells.insert(i, v);
                    got = true;
                }
                Ok(Message::Failed(e)) => {
                    self.error = Some(e);
                    self.finished = true;
                }
                Err(TryRecvError::Empty) => break,
                Err(TryRecvError::Disconnected) => {
                    self.finished = true;
                    break;
                }
            }
        }
        got
    }

    /// Cells done and cells asked for.
    pub fn progress(&self) -> (usize, usize) {
        (self.done.load(Ordering::SeqCst), self.total)
    }

    /// Asks the thread to stop after the cell in flight.
    pub(crate) fn cancel(&self) {
        self.cancel.store(true, Ordering::SeqCst);
    }

    /// Whether the thread has stopped (done, failed or cancelled).
    pub fn finished(&self) -> bool {
        self.finished
    }
}

impl Drop for SweepJob {
    fn drop(&mut self) {
        self.cancel();
    }
}
