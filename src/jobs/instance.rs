//! Which process runs a job: the owner written on a job's row while it runs.
//!
//! An owner is `<host>:<pid>:<start ticks>:<instance>`: the host name, the process id,
//! the process's start time (field 22 of `/proc/<pid>/stat`, clock ticks since boot) and
//! a random instance number drawn at start-up. On the same host, an owner whose process
//! id no longer exists, or exists with another start time (the id was reused), is gone —
//! a fact that needs no waiting. An owner on another host cannot be checked: its job is
//! taken over only once its lease has expired.

use std::sync::OnceLock;

/// The owner string of this process (computed once).
pub fn current() -> &'static str {
    static OWNER: OnceLock<String> = OnceLock::new();
    OWNER.get_or_init(|| {
        let pid = std::process::id();
        format!(
            "{}:{pid}:{}:{:016x}",
            host(),
            start_ticks(pid).unwrap_or(0),
            instance_number()
        )
    })
}

/// This process's random instance number in hex (the owner's last part): a prefix that
/// keeps ids made by this process apart from an earlier process's.
pub fn short_id() -> &'static str {
    current().rsplit(':').next().unwrap_or("0")
}

/// Whether `owner` is a process of this host that no longer exists (the pid is gone, is
/// a zombie — exited, not yet reaped by its parent, as for a moment after a `kill -9` —
/// or now belongs to a process started at another time). `false` for this process, for a
/// live process, for another host's owner and for a string that is not an owner.
pub fn is_gone(owner: &str) -> bool {
    if owner == current() {
        return false;
    }
    let mut parts = owner.split(':');
    let (Some(owner_host), Some(pid), Some(ticks)) = (parts.next(), parts.next(), parts.next())
    else {
        return false;
    };
    if owner_host != host() {
        return false;
    }
    let (Ok(pid), Ok(ticks)) = (pid.parse::<u32>(), ticks.parse::<u64>()) else {
        return false;
    };
    if !std::path::Path::new("/proc/self/stat").exists() {
        // No process table to look at: nothing can be told without waiting.
        return false;
    }
    match process_stat(pid) {
        None => !proc_exists(pid),
        // A zombie has exited (its parent has not reaped it yet): it runs nothing.
        Some(('Z' | 'X' | 'x', _)) => true,
        Some((_, t)) => ticks != 0 && t != ticks,
    }
}

/// Why a job's row left queued or running is abandoned: taken over at start-up (the
/// nightly rows re-run, the work jobs marked interrupted).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Abandoned {
    /// Its owner is a process of this host that no longer exists ([`is_gone`]).
    OwnerGone,
    /// Its lease has passed (or it has none) and its owner cannot be told gone.
    LeaseExpired,
}

/// Whether a row left queued or running by `owner` (`None`: no owner written), whose
/// lease has passed when `lease_expired`, is abandoned: a gone owner at once; any other
/// owner (this process included: [`is_gone`] is false for it) once its lease has
/// passed. The one rule of both start-up recoveries.
pub fn abandoned(owner: Option<&str>, lease_expired: bool) -> Option<Abandoned> {
    if owner.is_some_and(is_gone) {
        Some(Abandoned::OwnerGone)
    } else if lease_expired {
        Some(Abandoned::LeaseExpired)
    } else {
        None
    }
}

fn proc_exists(pid: u32) -> bool {
    std::path::Path::new(&format!("/proc/{pid}")).exists()
}

/// Host name (`/proc/sys/kernel/hostname`, else `$HOSTNAME`, else `localhost`).
fn host() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .ok()
        .map(|s| s.trim().to_string())
        .filter(|s| !s.is_empty())
        .or_else(|| std::env::var("HOSTNAME").ok())
        .unwrap_or_else(|| "localhost".into())
        .replace(':', "_")
}

/// Start time of process `pid` (clock ticks after boot, `/proc/<pid>/stat` field 22).
fn start_ticks(pid: u32) -> Option<u64> {
    process_stat(pid).map(|(_, ticks)| ticks)
}

/// State (`/proc/<pid>/stat` field 3: `R`, `S`, `D`, `Z` zombie, `X` dead, …) and start
/// time (field 22, clock ticks after boot) of process `pid`.
fn process_stat(pid: u32) -> Option<(char, u64)> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // The command name (field 2) is in parentheses and may hold spaces: count after it.
    let mut fields = stat[stat.rfind(')')? + 1..].split_whitespace();
    let state = fields.next()?.chars().next()?;
    let ticks = fields.nth(18)?.parse().ok()?;
    Some((state, ticks))
}

/// A random number for this process's lifetime (from the standard library's randomly
/// keyed hasher and the clock: unique enough to tell two starts apart, not a secret).
fn instance_number() -> u64 {
    use std::hash::{BuildHasher, Hasher};
    let mut h = std::collections::hash_map::RandomState::new().build_hasher();
    h.write_u128(
        std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos()),
    );
    h.write_u32(std::process::id());
    h.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn this_process_is_not_gone_and_a_dead_pid_is() {
        let me = current();
        assert!(!is_gone(me));
        let parts: Vec<&str> = me.split(':').collect();
        assert_eq!(parts.len(), 4, "{me}");
        // Same pid, another start time: the pid was reused, the owner is gone.
        let reused = format!(
            "{}:{}:{}:0",
            parts[0],
            parts[1],
            parts[2].parse::<u64>().unwrap() + 1
        );
        assert!(is_gone(&reused));
        // A pid above the kernel's maximum never exists.
        assert!(is_gone(&format!("{}:4294967294:1:0", parts[0])));
        // Another host cannot be checked.
        assert!(!is_gone("some-other-host:1:1:0"));
        assert!(!is_gone("not an owner"));
    }

    /// A process that has exited but is not reaped yet (a zombie: what a server killed
    /// with SIGKILL is until its parent waits for it) is gone.
    #[test]
    fn an_exited_process_not_yet_reaped_is_gone() {
        let mut child = std::process::Command::new("sleep")
            .arg("0.2")
            .spawn()
            .unwrap();
        let pid = child.id();
        let ticks = start_ticks(pid).unwrap();
        let owner = format!("{}:{pid}:{ticks}:0", host());
        assert!(!is_gone(&owner), "running");
        let t0 = std::time::Instant::now();
        while process_stat(pid).is_some_and(|(state, _)| state != 'Z') {
            assert!(t0.elapsed().as_secs() < 10, "the child never exited");
            std::thread::sleep(std::time::Duration::from_millis(20));
        }
        assert!(is_gone(&owner), "a zombie");
        child.wait().unwrap();
        assert!(is_gone(&owner), "reaped");
    }

    #[test]
    fn a_row_is_abandoned_by_a_gone_owner_at_once_and_by_another_once_its_lease_passed() {
        let me = current();
        let host = me.split(':').next().unwrap();
        let gone = format!("{host}:4294967294:1:0");
        let far = "some-other-host:1:1:0";
        // this process's own rows only once their lease has passed
        assert_eq!(abandoned(Some(me), false), None);
        assert_eq!(abandoned(Some(me), true), Some(Abandoned::LeaseExpired));
        // a gone owner at once, whatever its lease says
        assert_eq!(abandoned(Some(&gone), false), Some(Abandoned::OwnerGone));
        assert_eq!(abandoned(Some(&gone), true), Some(Abandoned::OwnerGone));
        // another host's owner (or none) once its lease has passed
        assert_eq!(abandoned(Some(far), false), None);
        assert_eq!(abandoned(Some(far), true), Some(Abandoned::LeaseExpired));
        assert_eq!(abandoned(None, false), None);
        assert_eq!(abandoned(None, true), Some(Abandoned::LeaseExpired));
    }
}
