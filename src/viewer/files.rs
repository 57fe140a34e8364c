//! The viewer's files: "Save scenario…" and "Load scenario…" in egui_file's dialog, drawn inside
//! the window (it needs no desktop portal, so it works under Xvfb and in tests too), and the
//! names of live recordings.

use super::session::Command;
use std::path::{Path, PathBuf};

/// What a file dialog is open for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FileAction {
    /// Write the session as a scenario.
    SaveScenario,
    /// Open a scenario file.
    LoadScenario,
    /// Open a push sweep's `sweep.json` for the robustness panel.
    LoadEnvelope,
}

/// The file dialog, when one is open.
#[derive(Default)]
pub(crate) struct FileDialogs {
    open: Option<(FileAction, egui_file::FileDialog)>,
}

/// The stem of a scenario's name: `walk-forward` for both the built-in and `dir/walk-forward.toml`.
fn stem(scenario: &str) -> String {
    Path::new(scenario)
        .file_stem()
        .and_then(|s| s.to_str())
        .filter(|s| !s.is_empty())
        .unwrap_or("session")
        .to_string()
}

impl FileDialogs {
    /// Opens the dialog for `action`, in the working directory; a save proposes
    /// `<scenario>-tuned.toml`.
    pub(crate) fn request(&mut self, action: FileAction, scenario: &str) {
        let extension = if action == FileAction::LoadEnvelope {
            "json"
        } else {
            "toml"
        };
        let only: egui_file::Filter<PathBuf> =
            Box::new(move |p: &Path| p.extension().is_some_and(|e| e == extension));
        let mut dialog = match action {
            FileAction::SaveScenario => egui_file::FileDialog::save_file()
                .title("Save the session as a scenario")
                .default_filename(format!("{}-tuned.toml", stem(scenario))),
            FileAction::LoadScenario => egui_file::FileDialog::open_file().title("Load a scenario"),
            FileAction::LoadEnvelope => egui_file::FileDialog::open_file()
                .title("Load a push sweep (sweep.json of `gaitlab sweep push`)"),
        }
        .show_files_filter(only)
        .initial_path(std::env::current_dir().unwrap_or_default());
        dialog.open();
        self.open = Some((action, dialog));
    }

    /// Draws the open dialog; once the user confirms, what for and the file.
    pub fn show(&mut self, ctx: &egui::Context) -> Option<(FileAction, PathBuf)> {
        let (action, dialog) = self.open.as_mut()?;
        let state = dialog.show(ctx).state();
        match state {
            egui_file::State::Open => None,
            egui_file::State::Selected => {
                let path = dialog.path().map(Path::to_path_buf);
                let action = *action;
                self.open = None;
                path.map(|p| (action, p))
            }
            egui_file::State::Cancelled | egui_file::State::Closed => {
                self.open = None;
                None
            }
        }
    }
}

/// The session command of a confirmed dialog (the envelope is the window's, not the session's).
pub fn command(action: FileAction, path: PathBuf) -> Option<Command> {
    match action {
        FileAction::SaveScenario => Some(Command::SaveScenario(path)),
        FileAction::LoadScenario => Some(Command::Load(path.display().to_string())),
        FileAction::LoadEnvelope => None,
    }
}

/// A new recording's file: `gaitlab-<scenario>-<unix milliseconds>.rrd` in the working
/// directory, with a suffix when that exists (Ctrl+R twice in a millisecond).
pub(crate) fn recording_path(scenario: &str) -> PathBuf {
    let ms = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_millis());
    let base = format!("gaitlab-{}-{ms}", stem(scenario));
    (0..)
        .map(|k| match k {
            0 => PathBuf::from(format!("{base}.rrd")),
            k => PathBuf::from(format!("{base}-{k}.rrd")),
        })
        .find(|p| !p.exists())
        .unwrap_or_else(|| PathBuf::from(format!("{base}.rrd")))
}
