//! `deploy/slurm-study.sh` on a real Slurm: the test starts its own
//! slurmctld and slurmd on localhost (a private configuration, state folder and ports;
//! `auth/none`, so no munge daemon is needed), submits a 4-shard study with a `--set`
//! value holding spaces, a `MaxArraySize` of 3 (so the script must split the array) and
//! a throttle, waits for the merge job and checks that the merged throws.csv is
//! byte-identical to a single-process run of the same study.
//!
//! Skipped, with a message on stderr, only where Slurm is not installed (tools/setup
//! installs slurm-wlm) or its daemons cannot start.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_catchbench")
}

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn on_path(tool: &str) -> bool {
    Command::new("sh")
        .args(["-c", &format!("command -v {tool}")])
        .stdout(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

/// A free TCP port on localhost (bound once and released).
fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

fn output(cmd: &str, args: &[&str], conf: &Path) -> String {
    Command::new(cmd)
        .args(args)
        .env("SLURM_CONF", conf)
        .output()
        .map(|o| String::from_utf8_lossy(&o.stdout).into_owned())
        .unwrap_or_default()
}

/// The daemons, killed when the test ends however it ends.
struct Daemons(Vec<Child>);

impl Drop for Daemons {
    fn drop(&mut self) {
        for c in &mut self.0 {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

fn write_conf(dir: &Path, host: &str, user: &str) -> PathBuf {
    for sub in ["state", "spool", "log"] {
        std::fs::create_dir_all(dir.join(sub)).unwrap();
    }
    let d = dir.display();
    let conf = format!(
        "ClusterName=cbtest\n\
         SlurmctldHost={host}(127.0.0.1)\n\
         SlurmctldPort={ctld}\n\
         SlurmdPort={slurmd}\n\
         SlurmUser={user}\n\
         SlurmdUser={user}\n\
         AuthType=auth/none\n\
         CredType=cred/none\n\
         StateSaveLocation={d}/state\n\
         SlurmdSpoolDir={d}/spool\n\
         SlurmctldPidFile={d}/slurmctld.pid\n\
         SlurmdPidFile={d}/slurmd.pid\n\
         SlurmctldLogFile={d}/log/slurmctld.log\n\
         SlurmdLogFile={d}/log/slurmd.log\n\
         ProctrackType=proctrack/pgid\n\
         TaskPlugin=task/none\n\
         SelectType=select/cons_tres\n\
         SelectTypeParameters=CR_CPU_Memory\n\
         JobAcctGatherType=jobacct_gather/none\n\
         MpiDefault=none\n\
         ReturnToService=2\n\
         MaxArraySize=3\n\
         SchedulerType=sched/builtin\n\
         NodeName={host} NodeAddr=127.0.0.1 CPUs=2 RealMemory=4000 State=UNKNOWN\n\
         PartitionName=test Nodes=ALL Default=YES MaxTime=INFINITE State=UP\n",
        ctld = free_port(),
        slurmd = free_port(),
    );
    let path = dir.join("slurm.conf");
    std::fs::write(&path, conf).unwrap();
    path
}

/// Starts slurmctld and slurmd in the foreground (children of the test); `None` with
/// the reason where they do not come up within 30 s.
fn start_slurm(dir: &Path) -> Result<(Daemons, PathBuf), String> {
    let host = std::fs::read_to_string("/proc/sys/kernel/hostname")
        .map(|h| h.trim().to_owned())
        .map_err(|e| format!("no hostname: {e}"))?;
    let user = String::from_utf8_lossy(
        &Command::new("id")
            .arg("-un")
            .output()
            .map_err(|e| e.to_string())?
            .stdout,
    )
    .trim()
    .to_owned();
    let conf = write_conf(dir, &host, &user);
    let spawn = |cmd: &str, args: &[&str]| {
        Command::new(cmd)
            .args(args)
            .env("SLURM_CONF", &conf)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .map_err(|e| format!("{cmd}: {e}"))
    };
    let mut daemons = Daemons(Vec::new());
    daemons.0.push(spawn("slurmctld", &["-D", "-i"])?);
    daemons.0.push(spawn("slurmd", &["-D", "-N", &host])?);
    let started = Instant::now();
    while started.elapsed() < Duration::from_secs(30) {
        let state = output("sinfo", &["-h", "-o", "%T"], &conf);
        if state.trim() == "idle" {
            return Ok((daemons, conf));
        }
        std::thread::sleep(Duration::from_millis(300));
    }
    let log = std::fs::read_to_string(dir.join("log/slurmctld.log")).unwrap_or_default();
    let tail: Vec<&str> = log.lines().rev().take(5).collect();
    Err(format!(
        "the node did not become idle within 30 s; slurmctld.log ends: {}",
        tail.join(" | ")
    ))
}

/// The study both runs compute: tiny, with a --set value holding spaces.
const STUDY: [&str; 6] = [
    "--set",
    "name=slurm study, with spaces",
    "--set",
    "cameras.a.calibration=ground_truth",
    "--seed",
    "7",
];
const THROWS: &str = "4";

#[test]
fn slurm_array_and_merge_give_the_single_run_bytes() {
    let missing: Vec<&str> = [
        "slurmctld",
        "slurmd",
        "sbatch",
        "squeue",
        "sinfo",
        "scontrol",
    ]
    .into_iter()
    .filter(|t| !on_path(t))
    .collect();
    if !missing.is_empty() {
        eprintln!(
            "skipped: Slurm is not installed ({} not found; tools/setup installs slurm-wlm)",
            missing.join(", ")
        );
        return;
    }
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("slurm_e2e");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let (_daemons, conf) = match start_slurm(&dir.join("slurm")) {
        Ok(d) => d,
        Err(reason) => {
            eprintln!("skipped: Slurm cannot start here: {reason}");
            return;
        }
    };
    let scene = repo().join("scenes/paper-device-a.toml");
    let out = dir.join("study");
    let submit = Command::new(repo().join("deploy/slurm-study.sh"))
        .arg(&scene)
        .arg(THROWS)
        .arg("4")
        .arg(&out)
        .args(STUDY)
        .current_dir(repo())
        .env("SLURM_CONF", &conf)
        .env("CATCHBENCH_BIN", bin())
        .env("CPUS_PER_TASK", "1")
        .env("MEM_PER_TASK", "1000M")
        .env("MERGE_MEM", "500M")
        .env("MAX_RUNNING", "2")
        .env("TIME_LIMIT", "00:20:00")
        .output()
        .unwrap();
    let log = String::from_utf8_lossy(&submit.stderr).into_owned();
    assert!(submit.status.success(), "submission failed: {log}");
    // MaxArraySize=3: shards 0-2 in one array, shard 3 in a second, both throttled.
    assert!(
        log.contains("--array=0-2%2") && log.contains("--array=0-0%2"),
        "{log}"
    );

    // The single-process run, while the cluster works.
    let single = dir.join("single");
    let run = Command::new(bin())
        .arg("study")
        .arg(&scene)
        .args(["--throws", THROWS, "--threads", "1", "--out"])
        .arg(&single)
        .args(STUDY)
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );

    let started = Instant::now();
    loop {
        let queue = output("squeue", &["-h", "-o", "%i %T %r"], &conf);
        if queue.trim().is_empty() {
            break;
        }
        assert!(
            started.elapsed() < Duration::from_secs(900),
            "the jobs did not finish in 15 min: {queue}"
        );
        std::thread::sleep(Duration::from_millis(500));
    }
    let merged = out.join("merged/throws.csv");
    let logs = || {
        let mut s = String::new();
        for e in std::fs::read_dir(out.join("logs")).unwrap().flatten() {
            s += &format!(
                "== {}\n{}\n",
                e.path().display(),
                std::fs::read_to_string(e.path()).unwrap_or_default()
            );
        }
        s
    };
    assert!(
        merged.exists(),
        "no merged throws.csv; job logs:\n{}",
        logs()
    );
    let a = std::fs::read(&merged).unwrap();
    let b = std::fs::read(single.join("throws.csv")).unwrap();
    assert_eq!(
        String::from_utf8_lossy(&a),
        String::from_utf8_lossy(&b),
        "merged and single-run throws.csv differ"
    );
    // Each task ran with llvmpipe held to its CPUs.
    let script = std::fs::read_to_string(out.join("jobs/shard.sh")).unwrap();
    assert!(script.contains("LP_NUM_THREADS"), "{script}");
    let throws: usize = THROWS.parse().unwrap();
    assert_eq!(a.iter().filter(|&&c| c == b'\n').count(), throws + 1);
}
