//! Safe output files, shared by the CLI, `simulation::output` and `ftc::paper`.
//!
//! - **Atomic files** ([`AtomicFile`]): every file is written under a temporary name in
//!   its target folder (`.rotor-ftc-tmp.<pid>.<n>.<name>`) and renamed into place when
//!   complete, so a run killed mid-write leaves the previous file or the complete new
//!   one, never a truncated one. A temporary left by a killed run is removed by the
//!   next run into the folder.
//! - **A lock on the output folder** ([`OutputDir`]): `.rotor-ftc.lock`, an advisory
//!   lock held by the open file (so the system releases it when the process dies,
//!   however it dies); its text names the holder (process id and command line). A
//!   second run into a locked folder fails with [`FilesError::Locked`].
//! - **A manifest** (`.rotor-ftc-manifest`, one name a line) of the files and folders
//!   rotor-ftc wrote there. A folder holding anything else is refused
//!   ([`FilesError::Foreign`]) unless `force` is given. A name goes into the manifest
//!   *before* its file is renamed into place, so a killed run cannot leave a file of
//!   ours that the next run would take for the user's.
//! - **Inputs are never outputs**: an output that is one of the run's inputs (the same
//!   path, or the same file through a symbolic or hard link) is refused
//!   ([`FilesError::SameAsInput`]) before anything is written.
//! - **One command's folder is not another's**: a folder prepared for a command
//!   ([`OutputDir::prepare_for`]) records which (`.rotor-ftc-kind`), and another command
//!   refuses it ([`FilesError::OtherCommand`]): `simulate` never replaces a campaign's
//!   `summary.json`, a campaign report never a campaign's `runs.csv`.
//! - **A refused folder is left as it was**: every check that can refuse runs before
//!   anything is written there (no lock file is left behind, no temporary removed); a
//!   `.rotor-ftc-tmp.*` file is only taken for a killed run's when the folder is already
//!   rotor-ftc's (it holds the lock or manifest file), otherwise it is the user's.
//! - **Inputs are bounded** ([`read_text`]): a text input larger than its limit (a
//!   device such as `/dev/zero`, a wrong file) is refused instead of read forever.
//! - **Names are names**: the file names given to an [`OutputDir`] are single path
//!   components (no `/`, no `..`), so nothing is written outside the folder.
//!
//! This module deals with files only (no format): it can be gated with the formats.

use std::collections::BTreeSet;
use std::fs::{File, OpenOptions};
use std::io::{BufWriter, Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use thiserror::Error;

/// Name of the lock file in an output folder.
pub const LOCK_FILE: &str = ".rotor-ftc.lock";
/// Name of the manifest in an output folder.
pub const MANIFEST_FILE: &str = ".rotor-ftc-manifest";
/// Prefix of temporary files (`.rotor-ftc-tmp.<pid>.<n>.<name>`).
pub const TEMP_PREFIX: &str = ".rotor-ftc-tmp.";
/// Name of the file naming the command whose folder it is.
pub const KIND_FILE: &str = ".rotor-ftc-kind";
/// The most bytes [`read_text`] reads of a scenario, airframe or parameter file.
pub const MAX_TEXT_BYTES: u64 = 16 << 20;

/// Read the text file `path`, refusing it past `limit` bytes (so that `/dev/zero` or a
/// wrong multi-gigabyte file is an error, not a hang). The error is the system's, or
/// `InvalidData` naming the limit.
pub fn read_text(path: &Path, limit: u64) -> std::io::Result<String> {
    let mut text = String::new();
    File::open(path)?.take(limit + 1).read_to_string(&mut text)?;
    if text.len() as u64 > limit {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("larger than {} MiB: not a text input of rotor-ftc", limit >> 20),
        ));
    }
    Ok(text)
}

/// A reader that fails once a line (bytes between newlines) is longer than `max_line`
/// bytes: a CSV reader on `/dev/zero` stops with an error instead of growing one record
/// forever.
#[derive(Debug)]
pub struct LineBound<R> {
    inner: R,
    max_line: usize,
    current: usize,
}

impl<R> LineBound<R> {
    /// Wrap `inner`, allowing lines of at most `max_line` bytes.
    pub fn new(inner: R, max_line: usize) -> Self {
        LineBound { inner, max_line, current: 0 }
    }
}

impl<R: Read> Read for LineBound<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(buf)?;
        for &b in &buf[..n] {
            self.current = if b == b'\n' { 0 } else { self.current + 1 };
            if self.current > self.max_line {
                return Err(std::io::Error::new(
                    std::io::ErrorKind::InvalidData,
                    format!("a line longer than {} bytes: not a text log", self.max_line),
                ));
            }
        }
        Ok(n)
    }
}

/// Why an output could not be prepared or written. Messages name the path.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum FilesError {
    /// A system call failed.
    #[error("{path}: cannot {action}: {source}")]
    Io {
        /// The path.
        path: String,
        /// What was being done (`create the folder`, `write`, ...).
        action: &'static str,
        /// The system's error.
        source: std::io::Error,
    },
    /// The output path exists and is not a folder.
    #[error("{path}: expected an output folder, found a file")]
    NotADirectory {
        /// The path.
        path: String,
    },
    /// Another run holds the folder's lock.
    #[error("{path}: another rotor-ftc run is writing into this folder ({holder}); wait for it to finish or choose another output folder")]
    Locked {
        /// The folder.
        path: String,
        /// Who holds it (process id and command line), as the holder wrote it.
        holder: String,
    },
    /// The folder holds files rotor-ftc did not write.
    #[error("{path}: the folder holds files rotor-ftc did not write ({files}); choose a new or empty folder, or pass --force to write into it anyway")]
    Foreign {
        /// The folder.
        path: String,
        /// Some of the foreign names, comma-separated.
        files: String,
    },
    /// An output would overwrite one of the inputs.
    #[error("{output}: is the input {input} (the same file); choose another output")]
    SameAsInput {
        /// The output path.
        output: String,
        /// The input path.
        input: String,
    },
    /// The folder holds another command's output.
    #[error("{path}: holds the output of `rotor-ftc {found}`; `rotor-ftc {wanted}` does not write into another command's folder: choose another folder")]
    OtherCommand {
        /// The folder.
        path: String,
        /// The command whose folder it is.
        found: String,
        /// The command that was refused.
        wanted: String,
    },
    /// The output path is a symbolic link to nothing.
    #[error(
        "{path}: is a symbolic link to {target}, which does not exist; create that folder or choose another output"
    )]
    DanglingLink {
        /// The link.
        path: String,
        /// Where it points.
        target: String,
    },
    /// The output path exists and is not a regular file (a symbolic link, a device, a
    /// FIFO, a socket, a folder): renaming over it would replace that thing itself.
    #[error("{path}: is {found}, not a regular file; rotor-ftc writes a file only where there is none or a regular file: choose another output")]
    NotARegularFile {
        /// The path.
        path: String,
        /// What is there (`a symbolic link`, `a character device`, …).
        found: &'static str,
    },
    /// A file name that is not a single plain component.
    #[error("`{name}`: expected a plain file name (no `/`, `\\`, `..` or leading `.`)")]
    BadName {
        /// The name.
        name: String,
    },
}

fn io_err<'a>(path: &'a Path, action: &'static str) -> impl FnOnce(std::io::Error) -> FilesError + 'a {
    move |source| FilesError::Io { path: path.display().to_string(), action, source }
}

/// Whether `name` is a plain, visible file name: one path component, not `.`/`..`, no
/// separator, no leading dot, no control character.
pub fn is_plain_name(name: &str) -> bool {
    !name.is_empty()
        && !name.starts_with('.')
        && !name.contains(['/', '\\'])
        && !name.chars().any(char::is_control)
        && Path::new(name).components().count() == 1
}

/// The identity of an existing file (device and inode on Unix; the canonical path
/// elsewhere), which links share.
#[derive(Debug, Clone, PartialEq, Eq)]
struct FileId {
    #[cfg(unix)]
    dev_ino: (u64, u64),
    canonical: Option<PathBuf>,
}

impl FileId {
    fn of(path: &Path) -> Option<FileId> {
        let meta = std::fs::metadata(path).ok()?;
        #[cfg(not(unix))]
        let _ = &meta;
        Some(FileId {
            #[cfg(unix)]
            dev_ino: {
                use std::os::unix::fs::MetadataExt;
                (meta.dev(), meta.ino())
            },
            canonical: std::fs::canonicalize(path).ok(),
        })
    }

    fn same(&self, other: &FileId) -> bool {
        #[cfg(unix)]
        {
            self.dev_ino == other.dev_ino
        }
        #[cfg(not(unix))]
        {
            self.canonical.is_some() && self.canonical == other.canonical
        }
    }
}

/// The inputs of a run, to refuse outputs that are one of them.
#[derive(Debug, Clone, Default)]
pub struct Inputs {
    files: Vec<(String, FileId)>,
}

impl Inputs {
    /// The existing files among `paths` (names of presets and built-ins, which are not
    /// files, are skipped).
    pub fn new<P: AsRef<Path>>(paths: &[P]) -> Inputs {
        let files = paths
            .iter()
            .filter_map(|p| {
                let p = p.as_ref();
                FileId::of(p).filter(|_| p.is_file()).map(|id| (p.display().to_string(), id))
            })
            .collect();
        Inputs { files }
    }

    /// `Err(SameAsInput)` if `output` (existing, possibly a link) is one of the inputs.
    pub fn check(&self, output: &Path) -> Result<(), FilesError> {
        // A symbolic link at the output path: what it points to counts (metadata
        // follows it), and so does the link itself (renaming over it would not hurt
        // the input, but the user clearly meant the input: refuse).
        let Some(id) = FileId::of(output) else { return Ok(()) };
        match self.files.iter().find(|(_, input)| input.same(&id)) {
            Some((input, _)) => {
                Err(FilesError::SameAsInput { output: output.display().to_string(), input: input.clone() })
            }
            None => Ok(()),
        }
    }
}

/// `Err(NotARegularFile)` if something other than a regular file is at `path` (not
/// followed when it is a symbolic link); `Ok` when nothing is there or a regular file.
/// `folder_ok` also accepts a folder (for [`OutputDir::claim`], which claims subfolders).
pub fn check_replaceable(path: &Path, folder_ok: bool) -> Result<(), FilesError> {
    let Ok(meta) = path.symlink_metadata() else { return Ok(()) };
    let t = meta.file_type();
    if t.is_file() || (folder_ok && t.is_dir()) {
        return Ok(());
    }
    let found = if t.is_symlink() {
        "a symbolic link"
    } else if t.is_dir() {
        "a folder"
    } else {
        special_kind(&t)
    };
    Err(FilesError::NotARegularFile { path: path.display().to_string(), found })
}

#[cfg(unix)]
fn special_kind(t: &std::fs::FileType) -> &'static str {
    use std::os::unix::fs::FileTypeExt;
    if t.is_char_device() {
        "a character device"
    } else if t.is_block_device() {
        "a block device"
    } else if t.is_fifo() {
        "a FIFO (named pipe)"
    } else if t.is_socket() {
        "a socket"
    } else {
        "not a file"
    }
}

#[cfg(not(unix))]
fn special_kind(_: &std::fs::FileType) -> &'static str {
    "not a file"
}

static TEMP_COUNTER: AtomicU64 = AtomicU64::new(0);

/// A file being written under a temporary name beside its target; [`commit`](Self::commit)
/// renames it into place. Dropped without a commit, the temporary is removed.
#[derive(Debug)]
pub struct AtomicFile {
    temp: PathBuf,
    target: PathBuf,
    writer: Option<BufWriter<File>>,
}

impl AtomicFile {
    /// Start writing `target` (its folder must exist), refusing it if it is one of
    /// `inputs`.
    pub fn create(target: &Path, inputs: &Inputs) -> Result<AtomicFile, FilesError> {
        inputs.check(target)?;
        let name = target.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        if name.is_empty() || name == ".." {
            return Err(FilesError::BadName { name: target.display().to_string() });
        }
        check_replaceable(target, false)?;
        let dir = target.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
        let temp = dir.join(format!(
            "{TEMP_PREFIX}{}.{}.{name}",
            std::process::id(),
            TEMP_COUNTER.fetch_add(1, Ordering::Relaxed)
        ));
        let file = OpenOptions::new().write(true).create_new(true).open(&temp).map_err(io_err(target, "create"))?;
        Ok(AtomicFile { temp, target: target.to_path_buf(), writer: Some(BufWriter::with_capacity(1 << 16, file)) })
    }

    /// The temporary path (for writers that want a path, e.g. the SVG plots; the file
    /// exists and is empty until they write it).
    pub fn temp_path(&self) -> &Path {
        &self.temp
    }

    /// The final path.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Flush, sync and rename into place; returns the final path.
    pub fn commit(mut self) -> Result<PathBuf, FilesError> {
        if let Some(w) = self.writer.take() {
            let file = w.into_inner().map_err(|e| FilesError::Io {
                path: self.target.display().to_string(),
                action: "write",
                source: e.into_error(),
            })?;
            file.sync_all().map_err(io_err(&self.target, "write"))?;
        }
        std::fs::rename(&self.temp, &self.target).map_err(io_err(&self.target, "rename into place"))?;
        self.temp = PathBuf::new();
        Ok(std::mem::take(&mut self.target))
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        match &mut self.writer {
            Some(w) => w.write(buf),
            None => Err(std::io::Error::other("the file was handed to another writer")),
        }
    }

    fn flush(&mut self) -> std::io::Result<()> {
        match &mut self.writer {
            Some(w) => w.flush(),
            None => Ok(()),
        }
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if !self.temp.as_os_str().is_empty() {
            self.writer = None;
            let _ = std::fs::remove_file(&self.temp);
        }
    }
}

/// An output folder prepared for one run: created, locked, checked for foreign files,
/// with the run's inputs to refuse (module docs).
#[derive(Debug)]
pub struct OutputDir {
    path: PathBuf,
    // Held for the lifetime of the value: the advisory lock (None for a subfolder,
    // which its parent's lock covers).
    _lock: Option<File>,
    manifest: BTreeSet<String>,
    inputs: Inputs,
}

impl OutputDir {
    /// Prepare `path` for writing: create it if needed, take its lock, refuse it if it
    /// holds files rotor-ftc did not write (unless `force`), remove temporaries left by
    /// killed runs. Outputs will be refused if they are one of `inputs`. A refused
    /// folder is left unchanged (module docs).
    pub fn prepare(path: &Path, inputs: Inputs, force: bool) -> Result<OutputDir, FilesError> {
        Self::prepare_inner(path, None, inputs, force)
    }

    /// [`prepare`](Self::prepare) for the command `kind` (`simulate`, `campaign`, …): a
    /// folder that holds another command's output is refused, even with `force`, and the
    /// folder is marked as `kind`'s.
    pub fn prepare_for(path: &Path, kind: &str, inputs: Inputs, force: bool) -> Result<OutputDir, FilesError> {
        Self::prepare_inner(path, Some(kind), inputs, force)
    }

    fn prepare_inner(path: &Path, kind: Option<&str>, inputs: Inputs, force: bool) -> Result<OutputDir, FilesError> {
        if path.symlink_metadata().is_ok() && !path.exists() {
            let target = std::fs::read_link(path).map(|t| t.display().to_string()).unwrap_or_default();
            return Err(FilesError::DanglingLink { path: path.display().to_string(), target });
        }
        if path.exists() && !path.is_dir() {
            return Err(FilesError::NotADirectory { path: path.display().to_string() });
        }
        let mut dir = OutputDir { path: path.to_path_buf(), _lock: None, manifest: BTreeSet::new(), inputs };
        // Every refusal before the first write: nothing of a refused folder changes.
        if path.is_dir() {
            dir.check_contents(kind, force)?;
        }
        let lock_existed = path.join(LOCK_FILE).exists();
        let was_ours = dir.is_ours();
        #[cfg(test)]
        mutation_tests::before_lock(path);
        dir._lock = Some(Self::create_and_lock(path)?);
        // Again under the lock (another run may have written in between).
        if let Err(e) = dir.check_contents(kind, force) {
            dir._lock = None;
            if !lock_existed {
                let _ = std::fs::remove_file(path.join(LOCK_FILE));
            }
            return Err(e);
        }
        if was_ours {
            dir.remove_stale_temporaries();
        }
        if let Some(kind) = kind {
            if dir.kind().as_deref() != Some(kind) {
                let target = path.join(KIND_FILE);
                let mut f = AtomicFile::create(&target, &Inputs::default())?;
                f.write_all(kind.as_bytes()).map_err(io_err(&target, "write"))?;
                f.commit()?;
            }
        }
        Ok(dir)
    }

    /// The command whose folder this is: its kind file, or for a folder written before
    /// kind files, what its manifest shows (`campaign.json`: a campaign; `timeseries.csv`:
    /// a simulation).
    fn kind(&self) -> Option<String> {
        if let Ok(text) = std::fs::read_to_string(self.path.join(KIND_FILE)) {
            return Some(text.trim().to_string());
        }
        if self.manifest.contains("campaign.json") {
            Some("campaign".into())
        } else if self.manifest.contains("timeseries.csv") {
            Some("simulate".into())
        } else {
            None
        }
    }

    /// Whether rotor-ftc has prepared this folder before (its lock or manifest is there).
    fn is_ours(&self) -> bool {
        self.path.join(LOCK_FILE).exists() || self.path.join(MANIFEST_FILE).exists()
    }

    /// Remove the temporaries of killed runs (only for a folder that was already ours).
    fn remove_stale_temporaries(&self) {
        let Ok(entries) = std::fs::read_dir(&self.path) else { return };
        for entry in entries.flatten() {
            if entry.file_name().to_string_lossy().starts_with(TEMP_PREFIX) {
                // Left by a killed run (the lock is ours, so no live run owns it; and the
                // folder was rotor-ftc's before, so it is not the user's).
                let _ = std::fs::remove_file(entry.path());
            }
        }
    }

    fn create_and_lock(path: &Path) -> Result<File, FilesError> {
        std::fs::create_dir_all(path).map_err(io_err(path, "create the folder"))?;
        let lock_path = path.join(LOCK_FILE);
        let mut lock = OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(&lock_path)
            .map_err(io_err(&lock_path, "create the lock"))?;
        match lock.try_lock() {
            Ok(()) => {}
            Err(std::fs::TryLockError::WouldBlock) => {
                let mut holder = String::new();
                let _ = lock.read_to_string(&mut holder);
                let holder = holder.trim();
                let holder = if holder.is_empty() { "holder unknown" } else { holder };
                return Err(FilesError::Locked { path: path.display().to_string(), holder: holder.to_string() });
            }
            Err(std::fs::TryLockError::Error(e)) => return Err(io_err(&lock_path, "lock")(e)),
        }
        let args: Vec<String> = std::env::args().collect();
        let holder = format!("pid {}: {}", std::process::id(), args.join(" "));
        lock.set_len(0)
            .and_then(|_| lock.seek(SeekFrom::Start(0)))
            .and_then(|_| lock.write_all(holder.as_bytes()))
            .and_then(|_| lock.flush())
            .map_err(io_err(&lock_path, "write the lock"))?;
        Ok(lock)
    }

    /// Read the manifest and refuse the folder if it is another command's (`kind`) or
    /// holds names rotor-ftc did not write (unless `force`); writes nothing.
    fn check_contents(&mut self, kind: Option<&str>, force: bool) -> Result<(), FilesError> {
        let manifest_path = self.path.join(MANIFEST_FILE);
        self.manifest.clear();
        if let Ok(text) = std::fs::read_to_string(&manifest_path) {
            self.manifest = text.lines().map(str::trim).filter(|l| !l.is_empty()).map(String::from).collect();
        }
        if let (Some(wanted), Some(found)) = (kind, self.kind()) {
            if wanted != found {
                return Err(FilesError::OtherCommand {
                    path: self.path.display().to_string(),
                    found,
                    wanted: wanted.into(),
                });
            }
        }
        let ours = self.is_ours();
        let entries = std::fs::read_dir(&self.path).map_err(io_err(&self.path, "list the folder"))?;
        let mut foreign = Vec::new();
        for entry in entries {
            let entry = entry.map_err(io_err(&self.path, "list the folder"))?;
            let name = entry.file_name().to_string_lossy().into_owned();
            if name == LOCK_FILE || name == MANIFEST_FILE || name == KIND_FILE {
                continue;
            }
            if ours && name.starts_with(TEMP_PREFIX) {
                continue;
            }
            if !self.manifest.contains(&name) {
                foreign.push(name);
            }
        }
        if !foreign.is_empty() && !force {
            foreign.sort();
            let more = foreign.len().saturating_sub(5);
            let mut files = foreign.into_iter().take(5).collect::<Vec<_>>().join(", ");
            if more > 0 {
                files.push_str(&format!(" and {more} more"));
            }
            return Err(FilesError::Foreign { path: self.path.display().to_string(), files });
        }
        Ok(())
    }

    /// Whether `name` is in the manifest (a file rotor-ftc wrote here).
    pub fn holds(&self, name: &str) -> bool {
        self.manifest.contains(name)
    }

    /// The folder.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Refuse now (before a long run) any of `names` that would overwrite an input.
    pub fn check_names(&self, names: &[&str]) -> Result<(), FilesError> {
        for name in names {
            if !is_plain_name(name) {
                return Err(FilesError::BadName { name: name.to_string() });
            }
            self.inputs.check(&self.path.join(name))?;
        }
        Ok(())
    }

    fn record(&mut self, name: &str) -> Result<(), FilesError> {
        if self.manifest.insert(name.to_string()) {
            let target = self.path.join(MANIFEST_FILE);
            let mut text: String = self.manifest.iter().map(|n| format!("{n}\n")).collect();
            if text.is_empty() {
                text.push('\n');
            }
            let mut f = AtomicFile::create(&target, &Inputs::default())?;
            f.write_all(text.as_bytes()).map_err(io_err(&target, "write"))?;
            f.commit()?;
        }
        Ok(())
    }

    /// Record `name` (a plain name) as rotor-ftc's in the manifest and return its path,
    /// for a file written in place by its own writer (`campaign`'s `runs.csv`, appended
    /// row by row) or a subfolder with its own [`OutputDir`].
    pub fn claim(&mut self, name: &str) -> Result<PathBuf, FilesError> {
        self.check_names(&[name])?;
        check_replaceable(&self.path.join(name), true)?;
        self.record(name)?;
        Ok(self.path.join(name))
    }

    /// Start writing the file `name` in this folder (a plain name).
    pub fn create(&mut self, name: &str) -> Result<AtomicFile, FilesError> {
        self.check_names(&[name])?;
        AtomicFile::create(&self.path.join(name), &self.inputs)
    }

    /// Rename `file` (made by [`create`](Self::create)) into place, after recording it
    /// in the manifest.
    pub fn commit(&mut self, file: AtomicFile) -> Result<PathBuf, FilesError> {
        let name = file.target().file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        self.record(&name)?;
        file.commit()
    }

    /// Write `bytes` as the file `name`, atomically; returns its path.
    pub fn write(&mut self, name: &str, bytes: &[u8]) -> Result<PathBuf, FilesError> {
        let mut f = self.create(name)?;
        f.write_all(bytes).map_err(io_err(f.target(), "write"))?;
        self.commit(f)
    }

    /// A subfolder `name`, recorded in this folder's manifest and with a manifest of
    /// its own (this folder's lock covers it). Foreign files in it are refused unless
    /// `force`.
    pub fn subdir(&mut self, name: &str, force: bool) -> Result<OutputDir, FilesError> {
        self.check_names(&[name])?;
        // Ours if an earlier run recorded it here (it may have been killed before the
        // subfolder's own manifest was written).
        let recorded = self.manifest.contains(name);
        self.record(name)?;
        let path = self.path.join(name);
        if path.exists() && !path.is_dir() {
            return Err(FilesError::NotADirectory { path: path.display().to_string() });
        }
        let mut dir = OutputDir { path, _lock: None, manifest: BTreeSet::new(), inputs: self.inputs.clone() };
        let was_ours = recorded || dir.is_ours();
        std::fs::create_dir_all(&dir.path).map_err(io_err(&dir.path, "create the folder"))?;
        dir.check_contents(None, force)?;
        if was_ours {
            dir.remove_stale_temporaries();
        }
        Ok(dir)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("rotor-ftc-files-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    #[test]
    fn plain_names() {
        for ok in ["summary.json", "a-b_c.1"] {
            assert!(is_plain_name(ok), "{ok}");
        }
        for bad in ["", ".", "..", "../x", "a/b", "/abs", ".hidden", "a\\b", "x\ny"] {
            assert!(!is_plain_name(bad), "{bad}");
        }
    }

    #[test]
    fn a_dropped_file_leaves_nothing_and_a_committed_one_replaces_the_old() {
        let d = temp("atomic");
        let mut dir = OutputDir::prepare(&d, Inputs::default(), false).unwrap();
        dir.write("a.txt", b"old").unwrap();
        let mut f = dir.create("a.txt").unwrap();
        f.write_all(b"new, half written").unwrap();
        drop(f);
        assert_eq!(std::fs::read_to_string(d.join("a.txt")).unwrap(), "old");
        let names: Vec<String> =
            std::fs::read_dir(&d).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
        assert!(!names.iter().any(|n| n.starts_with(TEMP_PREFIX)), "{names:?}");
        dir.write("a.txt", b"new").unwrap();
        assert_eq!(std::fs::read_to_string(d.join("a.txt")).unwrap(), "new");
        drop(dir);
        // Our own files do not make the folder foreign; a user's file does.
        OutputDir::prepare(&d, Inputs::default(), false).unwrap();
        std::fs::write(d.join("notes.txt"), "mine").unwrap();
        let e = OutputDir::prepare(&d, Inputs::default(), false).unwrap_err();
        assert!(e.to_string().contains("notes.txt") && e.to_string().contains("--force"), "{e}");
        OutputDir::prepare(&d, Inputs::default(), true).unwrap();
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn a_held_lock_names_its_holder() {
        let d = temp("lock");
        let _first = OutputDir::prepare(&d, Inputs::default(), false).unwrap();
        let e = OutputDir::prepare(&d, Inputs::default(), false).unwrap_err();
        assert!(matches!(e, FilesError::Locked { .. }), "{e}");
        assert!(e.to_string().contains(&format!("pid {}", std::process::id())), "{e}");
        drop(_first);
        OutputDir::prepare(&d, Inputs::default(), false).unwrap();
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn an_input_is_never_an_output_even_through_links() {
        let d = temp("inputs");
        std::fs::create_dir_all(&d).unwrap();
        let input = d.join("log.csv");
        std::fs::write(&input, "data").unwrap();
        let inputs = Inputs::new(&[&input]);
        assert!(matches!(AtomicFile::create(&input, &inputs), Err(FilesError::SameAsInput { .. })));
        let hard = d.join("hard.csv");
        std::fs::hard_link(&input, &hard).unwrap();
        assert!(matches!(AtomicFile::create(&hard, &inputs), Err(FilesError::SameAsInput { .. })));
        #[cfg(unix)]
        {
            let soft = d.join("soft.csv");
            std::os::unix::fs::symlink(&input, &soft).unwrap();
            assert!(matches!(AtomicFile::create(&soft, &inputs), Err(FilesError::SameAsInput { .. })));
        }
        assert!(AtomicFile::create(&d.join("other.csv"), &inputs).is_ok());
        assert_eq!(std::fs::read_to_string(&input).unwrap(), "data");
        let _ = std::fs::remove_dir_all(&d);
    }
}

#[cfg(test)]
mod mutation_tests;
