//! Another process holding a database's write lock, as an import, a backup or an
//! operator's `sqlite3` would: the tests of what the server and the command line do
//! beside it.

use std::path::Path;
use std::process::{Child, Stdio};

/// Another process holding `db`'s write lock, as an import, a backup or an operator's
/// `sqlite3` would: Python's `sqlite3` module (the test command's Python) in
/// `BEGIN IMMEDIATE` until [`LockHolder::release`].
pub struct LockHolder(Child);

impl LockHolder {
    /// Takes `db`'s write lock in another process; returns once it holds it.
    pub fn take(db: &Path) -> LockHolder {
        use std::io::BufRead;
        let mut child = std::process::Command::new("python3")
            .args([
                "-c",
                "import sqlite3, sys\n\
                 c = sqlite3.connect(sys.argv[1], isolation_level=None)\n\
                 c.execute('BEGIN IMMEDIATE')\n\
                 print('held', flush=True)\n\
                 sys.stdin.read()\n\
                 c.execute('ROLLBACK')\n\
                 c.close()",
            ])
            .arg(db)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .spawn()
            .expect("python3 runs (the test command installs the Python test tools)");
        let mut line = String::new();
        std::io::BufReader::new(child.stdout.take().expect("stdout"))
            .read_line(&mut line)
            .expect("python3 answers");
        assert_eq!(line.trim(), "held", "the other process took the write lock");
        LockHolder(child)
    }

    /// Ends the other process's transaction and waits for it to exit.
    pub fn release(mut self) {
        drop(self.0.stdin.take());
        let status = self.0.wait().expect("python3 exits");
        assert!(status.success(), "{status:?}");
    }
}

impl Drop for LockHolder {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}
