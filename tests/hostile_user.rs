//! Issue 12 (5): a local user who cannot interfere. iceoryx2 0.10 creates each
//! prefix's management file in /dev/shm world-writable. Another user truncating it
//! made every new process on the prefix hang with no output (`pursuit status`,
//! `stop`, a restarted plant); creating it before the daemon blocked `pursuitd` with
//! an error naming neither the file nor its owner.
//!
//! Here an unprivileged user (`pursuit-hostile`, created if absent; CI runs as root)
//! tries, against a daemon run by this test's user: `status`, `stop`, starting its own
//! daemon (which would publish commands), truncating the management file, and
//! pre-creating it for a prefix not yet in use. Nothing may take 2 s or longer, the
//! daemon must run on untouched, and every error names the file or the service.
//!
//! Skipped with a message only where the user cannot be created (not root) and does
//! not exist; under CI (`$CI` set) that is a failure.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

use common::*;

const USER: &str = "pursuit-hostile";
const LIMIT: Duration = Duration::from_secs(2);

fn user_exists() -> bool {
    Command::new("id")
        .arg(USER)
        .output()
        .is_ok_and(|o| o.status.success())
}

/// The hostile user, created when possible; `None` (with the reason) otherwise.
fn hostile_user() -> Option<()> {
    if user_exists() {
        return Some(());
    }
    let created = Command::new("useradd")
        .args([
            "--system",
            "--no-create-home",
            "--shell",
            "/usr/sbin/nologin",
            USER,
        ])
        .output();
    match created {
        Ok(o) if o.status.success() || user_exists() => Some(()),
        other => {
            let why = match other {
                Ok(o) => String::from_utf8_lossy(&o.stderr).into_owned(),
                Err(e) => e.to_string(),
            };
            assert!(
                std::env::var_os("CI").is_none(),
                "CI must run this test: cannot create user {USER}: {why}"
            );
            eprintln!("SKIPPED hostile_user: cannot create user {USER} ({why}); run as root");
            None
        }
    }
}

/// Runs `program args` as the hostile user; returns the output and how long it took.
fn as_hostile(program: &Path, args: &[&str]) -> (Output, Duration) {
    let t0 = Instant::now();
    let out = Command::new("runuser")
        .args(["-u", USER, "--"])
        .arg(program)
        .args(args)
        .current_dir("/")
        .output()
        .expect("runuser");
    (out, t0.elapsed())
}

fn timed(program: &Path, args: &[&str]) -> (Output, Duration) {
    let t0 = Instant::now();
    let out = Command::new(program)
        .args(args)
        .current_dir("/")
        .output()
        .expect("run");
    (out, t0.elapsed())
}

fn err(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A refusal within the limit whose error names one of `names`.
fn refused(what: &str, (out, took): (Output, Duration), names: &[&str]) -> String {
    let e = err(&out);
    assert!(!out.status.success(), "{what} succeeded: {e}");
    assert!(took < LIMIT, "{what} took {took:?}: {e}");
    assert!(
        names.iter().any(|n| e.contains(n)),
        "{what}: the error names none of {names:?}: {e}"
    );
    e
}

fn management_file(prefix: &str) -> PathBuf {
    let (_, config) = ipc_config(prefix);
    let files = pursuit_interface::transport::management_files(&config);
    assert_eq!(files.len(), 1, "one management file of {prefix}: {files:?}");
    files[0].clone()
}

#[test]
fn an_unprivileged_user_can_neither_command_nor_stop_nor_hang_the_prefix() {
    if hostile_user().is_none() {
        return;
    }
    let pfx = prefix("hostile");
    let prefix = pfx.as_str();
    let dir = temp_dir("hostile");
    let mut daemon = Proc::start(
        "pursuitd",
        &["--prefix", prefix, "--duration", "60"],
        &dir.join("pursuitd.log"),
    );
    let running = poll(Duration::from_secs(15), || status(prefix));
    assert!(running.is_some(), "{}", log_text(&dir.join("pursuitd.log")));
    let daemon_pid = daemon.pid().to_string();
    let status_service = format!("{prefix}/status");
    let root_path = "/tmp/iceoryx2";

    // Reading, stopping, commanding as the other user: refused at once.
    let pursuit = bin("pursuit");
    let e = refused(
        "status as another user",
        as_hostile(&pursuit, &["status", "--prefix", prefix]),
        &[&status_service, root_path, "global_mgmt"],
    );
    assert!(!e.contains(&daemon_pid), "read the daemon's status: {e}");
    refused(
        "stop as another user",
        as_hostile(&pursuit, &["stop", "--prefix", prefix]),
        &[&status_service, root_path, "global_mgmt"],
    );
    refused(
        "a daemon (a commander) as another user",
        as_hostile(&bin("pursuitd"), &["--prefix", prefix, "--duration", "1"]),
        &[root_path, "global_mgmt", "pursuitd"],
    );
    assert!(
        daemon.child.try_wait().expect("try_wait").is_none(),
        "the daemon runs on"
    );
    let s = status(prefix).expect("the daemon still publishes");
    assert_eq!(s["pid"].to_string(), daemon_pid, "the same daemon");
    assert_eq!(
        s["counters"]["rejected"]
            .as_object()
            .expect("rejected")
            .values()
            .map(|v| v.as_u64().expect("count"))
            .sum::<u64>(),
        0,
        "nothing from that user reached the daemon: {s}"
    );

    // Truncating the management file: new processes on the prefix fail at once,
    // naming the file and its owner, instead of hanging.
    let file = management_file(prefix);
    let file_s = file.display().to_string();
    let trunc = as_hostile(Path::new("truncate"), &["-s", "0", &file_s]);
    assert!(trunc.0.status.success(), "truncate: {}", err(&trunc.0));
    for (what, program, args) in [
        (
            "status",
            pursuit.clone(),
            vec!["status", "--prefix", prefix],
        ),
        ("stop", pursuit.clone(), vec!["stop", "--prefix", prefix]),
        (
            "a restarted plant",
            bin("sim-plant"),
            vec!["--prefix", prefix, "--duration", "1"],
        ),
    ] {
        let e = refused(
            &format!("{what} on a truncated management file"),
            timed(&program, &args),
            &[&file_s],
        );
        assert!(e.contains("empty (truncated)"), "{what}: says what: {e}");
        assert!(e.contains("owner uid"), "{what}: names the owner: {e}");
    }
    assert!(
        daemon.child.try_wait().expect("try_wait").is_none(),
        "the running daemon is not hurt"
    );
    let _ = daemon.stop(Duration::from_secs(10));
    remove_shm(prefix);

    // Pre-creating the file of a prefix not yet in use: the daemon is refused at
    // once, naming the file and the user who owns it.
    let other = common::prefix("precreated");
    let (_, own) = ipc_config(prefix);
    let (_, their) = ipc_config(&other);
    let name = file
        .file_name()
        .expect("file name")
        .to_string_lossy()
        .replacen(
            &own.global.prefix.to_string(),
            &their.global.prefix.to_string(),
            1,
        );
    let planted = Path::new("/dev/shm").join(name);
    let planted_s = planted.display().to_string();
    let made = as_hostile(
        Path::new("sh"),
        &[
            "-c",
            &format!("printf 'x' > '{planted_s}' && chmod 666 '{planted_s}'"),
        ],
    );
    assert!(made.0.status.success(), "pre-create: {}", err(&made.0));
    let e = refused(
        "pursuitd on a pre-created management file",
        timed(&bin("pursuitd"), &["--prefix", &other, "--duration", "1"]),
        &[&planted_s],
    );
    assert!(e.contains("owned by another user"), "says what: {e}");
    assert!(e.contains(USER), "names the owner: {e}");
    let _ = std::fs::remove_file(&planted);
    remove_shm(&other);
    let _ = std::fs::remove_dir_all(dir);
}
