//! A runs CSV written while a study runs (issue 11, part 4): each finished
//! run's rows are appended, flushed and synced to disk as the run ends, so
//! an interrupted `bench-run` loses at most the runs in flight, and
//! `--resume` reads back what is there. A lock file next to the output
//! keeps two writers off the same file.

use super::runs_csv::{RunRow, RunsError};
use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// The lock of one output file: `<out>.lock`, created with `create_new`
/// (so two writers cannot both hold it), holding the writer's process id,
/// removed when dropped.
#[derive(Debug)]
pub struct OutputLock {
    path: PathBuf,
    /// The process id of a dead writer whose lock was taken over.
    pub stale_pid: Option<u32>,
}

/// The lock file of `out`.
pub fn lock_path(out: &Path) -> PathBuf {
    let mut name = out.file_name().unwrap_or_default().to_os_string();
    name.push(".lock");
    out.with_file_name(name)
}

impl OutputLock {
    /// Takes the lock of `out`. A lock left by a process that no longer
    /// runs (checked on Linux through `/proc`; elsewhere every lock counts
    /// as live) is taken over; a live one is an error naming the lock file.
    pub fn acquire(out: &Path) -> Result<OutputLock, String> {
        let path = lock_path(out);
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        }
        match Self::create(&path) {
            Ok(()) => Ok(OutputLock {
                path,
                stale_pid: None,
            }),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => Self::take_stale(path),
            Err(e) => Err(format!(
                "{}: cannot create the lock file: {e}",
                path.display()
            )),
        }
    }

    fn create(path: &Path) -> std::io::Result<()> {
        let mut file = OpenOptions::new().write(true).create_new(true).open(path)?;
        writeln!(file, "{}", std::process::id())?;
        file.sync_all()
    }

    /// Takes over the lock at `path` if its writer is gone.
    fn take_stale(path: PathBuf) -> Result<OutputLock, String> {
        let pid = std::fs::read_to_string(&path)
            .ok()
            .and_then(|t| t.trim().parse::<u32>().ok());
        let dead = pid.filter(|&p| !process_alive(p));
        let Some(dead) = dead else {
            return Err(format!(
                "{}: the lock file exists: another bench-run{} is writing this output; \
                 wait for it, or remove the lock file if no such run is alive",
                path.display(),
                pid.map_or(String::new(), |p| format!(" (process {p})"))
            ));
        };
        std::fs::remove_file(&path).map_err(|e| format!("{}: {e}", path.display()))?;
        Self::create(&path).map_err(|e| format!("{}: {e}", path.display()))?;
        Ok(OutputLock {
            path,
            stale_pid: Some(dead),
        })
    }
}

/// Whether process `pid` runs: on Linux, whether `/proc/<pid>` exists
/// and is no zombie (killed, not yet reaped); elsewhere always true (a
/// lock is never taken over).
fn process_alive(pid: u32) -> bool {
    if !Path::new("/proc/self").exists() {
        return true;
    }
    match std::fs::read_to_string(format!("/proc/{pid}/stat")) {
        // The state follows the command name, which is in parentheses.
        Ok(stat) => stat
            .rsplit_once(')')
            .and_then(|(_, rest)| rest.split_whitespace().next())
            .is_none_or(|state| state != "Z" && state != "X"),
        Err(_) => Path::new(&format!("/proc/{pid}")).exists(),
    }
}

impl Drop for OutputLock {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
    }
}

/// Rows of a runs CSV that may have been cut short by an interruption: a
/// last line without its newline is dropped; a missing file has no rows.
/// Any other unreadable row is an error naming the file and the line.
pub fn read_finished_rows(path: &Path) -> Result<Vec<RunRow>, RunsError> {
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => {
            return Err(RunsError {
                file: path.to_path_buf(),
                reason: e.to_string(),
            })
        }
    };
    let complete = &text[..text.rfind('\n').map_or(0, |i| i + 1)];
    csv::Reader::from_reader(complete.as_bytes())
        .deserialize()
        .map(|row| {
            row.map_err(|e| RunsError {
                file: path.to_path_buf(),
                reason: e.to_string(),
            })
        })
        .collect()
}

/// A runs CSV open for appending finished runs.
#[derive(Debug)]
pub struct Journal {
    /// The file and whether its header is written.
    file: Mutex<(File, bool)>,
}

impl Journal {
    /// Starts `path` afresh holding `rows` (those kept from an earlier,
    /// interrupted run; replaced atomically), then opens it for appending.
    pub fn create(path: &Path, rows: &[RunRow]) -> std::io::Result<Journal> {
        let bytes = csv_bytes(rows, true)?;
        super::write_atomic(path, &bytes)?;
        let file = OpenOptions::new().append(true).open(path)?;
        Ok(Journal {
            file: Mutex::new((file, !rows.is_empty())),
        })
    }

    /// Appends `rows` (one finished run) and syncs them to disk.
    pub fn append(&self, rows: &[RunRow]) -> std::io::Result<()> {
        if rows.is_empty() {
            return Ok(());
        }
        let mut guard = self.file.lock().unwrap_or_else(|p| p.into_inner());
        let (file, header) = &mut *guard;
        file.write_all(&csv_bytes(rows, !*header)?)?;
        file.flush()?;
        file.sync_data()?;
        *header = true;
        Ok(())
    }
}

/// `rows` as CSV, with or without the header line.
fn csv_bytes(rows: &[RunRow], header: bool) -> std::io::Result<Vec<u8>> {
    let mut w = csv::WriterBuilder::new()
        .has_headers(header)
        .from_writer(Vec::new());
    for r in rows {
        w.serialize(r).map_err(std::io::Error::other)?;
    }
    w.into_inner()
        .map_err(|e| std::io::Error::other(e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_second_lock_is_refused_naming_the_file_and_freed_on_drop() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("runs.csv");
        let first = OutputLock::acquire(&out).unwrap();
        let err = OutputLock::acquire(&out).unwrap_err();
        assert!(err.contains("runs.csv.lock"), "{err}");
        drop(first);
        assert!(!lock_path(&out).exists());
        OutputLock::acquire(&out).unwrap();
    }

    #[test]
    fn a_dead_writers_lock_is_taken_over() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("runs.csv");
        // Pid beyond any kernel's pid_max: never alive.
        std::fs::write(lock_path(&out), "4294967295\n").unwrap();
        if Path::new("/proc/self").exists() {
            let lock = OutputLock::acquire(&out).unwrap();
            assert_eq!(lock.stale_pid, Some(4_294_967_295));
        }
    }

    #[test]
    fn a_cut_last_line_is_dropped() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("runs.csv");
        std::fs::write(&path, "scenario,method\nstatic,two").unwrap();
        // Only the header is complete: no rows, and no error.
        assert!(read_finished_rows(&path).unwrap().is_empty());
        assert!(read_finished_rows(&dir.path().join("none.csv"))
            .unwrap()
            .is_empty());
    }
}
