//! scripts/slurm on a real one-node Slurm cluster that this test starts on loopback:
//! munged, slurmctld and slurmd on a minimal slurm.conf in a temporary directory
//! (no cgroups, proctrack/linuxproc, munge on a private socket and key). It submits
//! a 4-task array of 40 seeds of scenarios/figure2.toml through submit.sh, requeues
//! one task part-way (`scontrol requeue` of the running task: Slurm stops it with
//! SIGTERM, batch writes the runs in flight, and the task reruns with --resume),
//! waits for the afterok report job and checks that the merged runs equal
//! `batch --seeds 0..40` on one machine, line for line.
//!
//! Skips, saying so, without Slurm or munge or when not root;
//! MARCOPOLO_REQUIRE_SLURM=1 (set by CI) makes that a failure. Every daemon it
//! started is stopped, also when it fails.

use serde_json::Value;
use std::ffi::OsStr;
use std::fs;
use std::net::TcpListener;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::thread::sleep;
use std::time::{Duration, Instant};

const TOOLS: [&str; 10] = [
    "munged",
    "mungekey",
    "slurmctld",
    "slurmd",
    "sinfo",
    "sbatch",
    "squeue",
    "scontrol",
    "scancel",
    "bash",
];
/// Keys of a batch line that depend on the machine rather than on the run.
const TIMING_KEYS: [&str; 3] = ["wall_s", "wall_time", "elapsed_s"];

fn find_tool(name: &str) -> Option<PathBuf> {
    let path = std::env::var_os("PATH").unwrap_or_default();
    // The daemons live in /usr/sbin, which a non-login PATH may lack.
    std::env::split_paths(&path)
        .chain(["/usr/sbin", "/sbin"].map(PathBuf::from))
        .map(|dir| dir.join(name))
        .find(|p| p.is_file())
}

fn slurm_ready() -> Result<(), String> {
    let missing: Vec<&str> = TOOLS
        .into_iter()
        .filter(|t| find_tool(t).is_none())
        .collect();
    if !missing.is_empty() {
        return Err(format!(
            "{} not found (Debian: apt-get install slurm-wlm munge)",
            missing.join(", ")
        ));
    }
    // SAFETY: geteuid has no preconditions.
    if unsafe { libc::geteuid() } != 0 {
        return Err("the test cluster runs its daemons as root and this is not root".into());
    }
    Ok(())
}

fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

fn short_hostname() -> String {
    let name = fs::read_to_string("/proc/sys/kernel/hostname")
        .ok()
        .or_else(|| {
            let out = Command::new("hostname").output().ok()?;
            Some(String::from_utf8_lossy(&out.stdout).into_owned())
        })
        .unwrap_or_default();
    let name = name.trim().split('.').next().unwrap_or("").to_string();
    assert!(!name.is_empty(), "cannot tell this machine's host name");
    name
}

fn tail(path: &Path, lines: usize) -> String {
    let text = fs::read_to_string(path).unwrap_or_else(|e| format!("({e})"));
    let all: Vec<&str> = text.lines().collect();
    all[all.len().saturating_sub(lines)..].join("\n")
}

/// The cluster: its daemons and its directory. Dropping it cancels the jobs,
/// stops the daemons and kills whatever still runs under this slurm.conf.
struct Cluster {
    dir: tempfile::TempDir,
    conf: PathBuf,
    daemons: Vec<(&'static str, Child)>,
}

impl Cluster {
    fn path(&self, name: &str) -> PathBuf {
        self.dir.path().join(name)
    }

    /// A command that talks to this cluster only.
    fn cmd(&self, program: impl AsRef<OsStr>) -> Command {
        let mut cmd = Command::new(program);
        for (key, _) in std::env::vars_os() {
            if key.to_string_lossy().starts_with("SLURM_") {
                cmd.env_remove(key);
            }
        }
        cmd.env("SLURM_CONF", &self.conf);
        cmd
    }

    fn run(&self, program: &str, args: &[&str]) -> Output {
        let tool = find_tool(program).unwrap_or_else(|| PathBuf::from(program));
        self.cmd(tool)
            .args(args)
            .stdin(Stdio::null())
            .output()
            .unwrap_or_else(|e| panic!("cannot run {program}: {e}"))
    }

    /// stdout of a command that must succeed.
    fn ok(&self, program: &str, args: &[&str]) -> String {
        let out = self.run(program, args);
        assert!(
            out.status.success(),
            "{program} {args:?} failed ({}): {}{}",
            out.status,
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8_lossy(&out.stdout).trim().to_string()
    }

    fn spawn(&mut self, name: &'static str, args: &[&str]) {
        let log = fs::File::create(self.path(&format!("{name}.out"))).unwrap();
        let child = self
            .cmd(find_tool(name).unwrap())
            .args(args)
            .stdin(Stdio::null())
            .stdout(log.try_clone().unwrap())
            .stderr(log)
            .spawn()
            .unwrap_or_else(|e| panic!("cannot start {name}: {e}"));
        self.daemons.push((name, child));
    }

    fn check_daemons(&mut self) {
        for (name, child) in &mut self.daemons {
            if let Ok(Some(status)) = child.try_wait() {
                panic!("{name} exited early ({status})");
            }
        }
    }

    /// A job's `JobState`, from `scontrol show job` (finished jobs stay there for
    /// MinJobAge, 300 s).
    fn job_state(&self, job: &str) -> (String, String) {
        let out = self.run("scontrol", &["-o", "show", "job", job]);
        let text = String::from_utf8_lossy(&out.stdout);
        let field = |key: &str| {
            text.split_whitespace()
                .find_map(|w| w.strip_prefix(key))
                .unwrap_or("")
                .to_string()
        };
        (field("JobState="), field("Reason="))
    }

    fn start() -> Cluster {
        let dir = tempfile::Builder::new()
            .prefix("marcopolo-slurm.")
            .tempdir()
            .unwrap();
        let conf = dir.path().join("slurm.conf");
        let mut cluster = Cluster {
            dir,
            conf,
            daemons: Vec::new(),
        };
        let d = cluster.dir.path().to_path_buf();
        let p = |name: &str| d.join(name).display().to_string();
        fs::create_dir(d.join("state")).unwrap();
        fs::create_dir(d.join("spool")).unwrap();

        // munge: a private key and socket.
        cluster.ok("mungekey", &["--create", "--keyfile", &p("munge.key")]);
        cluster.spawn(
            "munged",
            &[
                "--foreground",
                "--force",
                &format!("--key-file={}", p("munge.key")),
                &format!("--socket={}", p("munge.sock")),
                &format!("--pid-file={}", p("munged.pid")),
                &format!("--log-file={}", p("munged.log")),
                &format!("--seed-file={}", p("munged.seed")),
            ],
        );
        let deadline = Instant::now() + Duration::from_secs(20);
        while !d.join("munge.sock").exists() {
            cluster.check_daemons();
            assert!(Instant::now() < deadline, "munged made no socket in 20 s");
            sleep(Duration::from_millis(100));
        }

        let host = short_hostname();
        let (ctld_port, d_port) = (free_port(), free_port());
        let conf = format!(
            "ClusterName=marcopolotest
SlurmctldHost={host}(127.0.0.1)
SlurmctldPort={ctld_port}
SlurmdPort={d_port}
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket={sock},cred_expire=5
StateSaveLocation={state}
SlurmdSpoolDir={spool}
SlurmctldPidFile={ctld_pid}
SlurmdPidFile={d_pid}
SlurmctldLogFile={ctld_log}
SlurmdLogFile={d_log}
SlurmctldDebug=info
SlurmdDebug=info
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
MpiDefault=none
ReturnToService=2
JobRequeue=1
KillWait=10
NodeName={host} NodeAddr=127.0.0.1 CPUs=2 State=UNKNOWN
PartitionName=debug Nodes=ALL Default=YES MaxTime=INFINITE State=UP
",
            sock = p("munge.sock"),
            state = p("state"),
            spool = p("spool"),
            ctld_pid = p("slurmctld.pid"),
            d_pid = p("slurmd.pid"),
            ctld_log = p("slurmctld.log"),
            d_log = p("slurmd.log"),
        );
        fs::write(&cluster.conf, conf).unwrap();
        cluster.spawn("slurmctld", &["-D", "-c", "-i"]);
        cluster.spawn("slurmd", &["-D"]);

        // Bounded wait for the node to come up idle.
        let deadline = Instant::now() + Duration::from_secs(60);
        let mut resumed = false;
        loop {
            cluster.check_daemons();
            let out = cluster.run("sinfo", &["-h", "-o", "%T"]);
            let state = String::from_utf8_lossy(&out.stdout).trim().to_string();
            if out.status.success() && state == "idle" {
                break;
            }
            if state.starts_with("down") && !resumed {
                cluster.run(
                    "scontrol",
                    &["update", &format!("nodename={host}"), "state=resume"],
                );
                resumed = true;
            }
            assert!(
                Instant::now() < deadline,
                "the node is not idle after 60 s (sinfo says {state:?})"
            );
            sleep(Duration::from_millis(250));
        }
        cluster
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        if std::thread::panicking() {
            for name in ["slurmctld.log", "slurmd.log", "munged.log"] {
                eprintln!("--- {name}\n{}", tail(&self.path(name), 30));
            }
            if let Ok(entries) = fs::read_dir(self.path("out")) {
                for entry in entries.flatten() {
                    let name = entry.file_name().to_string_lossy().into_owned();
                    if name.ends_with(".out") {
                        eprintln!("--- out/{name}\n{}", tail(&entry.path(), 20));
                    }
                }
            }
        }
        // Cancel the jobs (their slurmstepd outlive slurmd), briefly waiting.
        if self.daemons.iter().any(|(n, _)| *n == "slurmctld") {
            let _ = self.cmd("scancel").args(["--user", "root"]).output();
            let deadline = Instant::now() + Duration::from_secs(15);
            while Instant::now() < deadline {
                let out = self.cmd("squeue").args(["-h", "-o", "%i"]).output();
                match out {
                    Ok(o) if o.status.success() && !o.stdout.is_empty() => {}
                    _ => break,
                }
                sleep(Duration::from_millis(200));
            }
        }
        // Stop the daemons: slurmd, slurmctld, munged.
        while let Some((_, mut child)) = self.daemons.pop() {
            // SAFETY: kill on the pid of a child this test spawned and has not reaped.
            unsafe { libc::kill(child.id() as libc::pid_t, libc::SIGTERM) };
            let deadline = Instant::now() + Duration::from_secs(10);
            while matches!(child.try_wait(), Ok(None)) && Instant::now() < deadline {
                sleep(Duration::from_millis(50));
            }
            let _ = child.kill();
            let _ = child.wait();
        }
        // Whatever still runs under this slurm.conf (a slurmstepd, a batch task)
        // was started by this cluster: kill it by pid.
        let marker = format!("SLURM_CONF={}", self.conf.display());
        let me = std::process::id();
        if let Ok(procs) = fs::read_dir("/proc") {
            for entry in procs.flatten() {
                let Ok(pid) = entry.file_name().to_string_lossy().parse::<u32>() else {
                    continue;
                };
                if pid == me {
                    continue;
                }
                let Ok(environ) = fs::read(entry.path().join("environ")) else {
                    continue;
                };
                if environ.split(|b| *b == 0).any(|v| v == marker.as_bytes()) {
                    // SAFETY: kill on a pid; at worst it has exited already.
                    unsafe { libc::kill(pid as libc::pid_t, libc::SIGKILL) };
                }
            }
        }
    }
}

/// A batch file's runs, without timing keys, in seed order.
fn runs(path: &Path) -> Vec<Value> {
    let text = fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut runs: Vec<Value> = text
        .lines()
        .map(|line| {
            let mut run: Value = serde_json::from_str(line)
                .unwrap_or_else(|e| panic!("{}: {e}: {line}", path.display()));
            let object = run.as_object_mut().expect("a batch line is an object");
            for key in TIMING_KEYS {
                object.remove(key);
            }
            run
        })
        .collect();
    runs.sort_by_key(|run| run["seed"].as_u64().expect("a batch line has a seed"));
    runs
}

#[test]
fn slurm_array_with_a_requeued_task_matches_one_batch() {
    if let Err(why) = slurm_ready() {
        if std::env::var("MARCOPOLO_REQUIRE_SLURM").as_deref() == Ok("1") {
            panic!("MARCOPOLO_REQUIRE_SLURM=1 but {why}");
        }
        eprintln!("SKIPPED: {why}; set MARCOPOLO_REQUIRE_SLURM=1 to make this a failure");
        return;
    }
    let started = Instant::now();
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let bin = env!("CARGO_BIN_EXE_marcopolo");
    let scenario = root.join("scenarios/figure2.toml");

    let mut cluster = Cluster::start();
    eprintln!("cluster up after {:.1} s", started.elapsed().as_secs_f64());

    // The reference: the same seeds in one batch, on this machine.
    let direct = cluster.path("direct.jsonl");
    let status = Command::new(bin)
        .arg("batch")
        .arg(&scenario)
        .args(["--seeds", "0..40", "--out"])
        .arg(&direct)
        .stderr(Stdio::null())
        .status()
        .unwrap();
    assert!(status.success(), "direct batch failed: {status}");

    let out = cluster.path("out");
    let submit = cluster
        .cmd("bash")
        .arg(root.join("scripts/slurm/submit.sh"))
        .arg(&scenario)
        .args(["--seeds", "0..40", "--tasks", "4", "--out"])
        .arg(&out)
        .arg("--bin")
        .arg(bin)
        .current_dir(root)
        .stdin(Stdio::null())
        .output()
        .unwrap();
    assert!(
        submit.status.success(),
        "submit.sh failed: {}",
        String::from_utf8_lossy(&submit.stderr)
    );
    let ids: Vec<String> = String::from_utf8_lossy(&submit.stdout)
        .lines()
        .map(str::to_string)
        .collect();
    assert_eq!(ids.len(), 2, "submit.sh prints two job ids: {ids:?}");
    let (array, report) = (&ids[0], &ids[1]);
    let task = format!("{array}_2");

    // Requeue task 2 once it has written a run: Slurm sends it SIGTERM, batch
    // writes the runs in flight and exits; the task runs again with --resume.
    let shard = out.join("runs-2.jsonl");
    let lines = |p: &Path| fs::read_to_string(p).map_or(0, |t| t.lines().count());
    let deadline = Instant::now() + Duration::from_secs(120);
    loop {
        cluster.check_daemons();
        let (state, _) = cluster.job_state(&task);
        let done = lines(&shard);
        if state == "RUNNING" && done >= 1 {
            cluster.ok("scontrol", &["requeue", &task]);
            eprintln!("requeued {task} with {done} of 10 runs written");
            break;
        }
        assert!(
            !matches!(state.as_str(), "COMPLETED" | "FAILED" | "CANCELLED"),
            "{task} ended ({state}) before it could be requeued"
        );
        assert!(Instant::now() < deadline, "{task} did not start in 120 s");
        sleep(Duration::from_millis(50));
    }

    // Wait for the report job. A requeued job waits cred_expire (5 s here)
    // before it may start again; move its begin time to now.
    let deadline = Instant::now() + Duration::from_secs(240);
    let mut hurried = 0;
    loop {
        cluster.check_daemons();
        let (state, reason) = cluster.job_state(report);
        match state.as_str() {
            "COMPLETED" => break,
            "PENDING" | "RUNNING" | "CONFIGURING" | "COMPLETING" => {}
            _ => panic!("the report job {report} ended {state} ({reason})"),
        }
        assert!(
            reason != "DependencyNeverSatisfied",
            "the report job {report} can never run: an array task failed"
        );
        let (task_state, task_reason) = cluster.job_state(&task);
        if task_state == "PENDING" && task_reason == "BeginTime" && hurried < 5 {
            cluster.run(
                "scontrol",
                &["update", &format!("jobid={task}"), "StartTime=now"],
            );
            hurried += 1;
        }
        assert!(
            Instant::now() < deadline,
            "the report job {report} is still {state} ({reason}) after 240 s"
        );
        sleep(Duration::from_millis(250));
    }

    let log = fs::read_to_string(out.join(format!("slurm-{array}_2.out"))).unwrap();
    assert!(
        log.contains("restart 1"),
        "task 2 did not run a second time:\n{log}"
    );
    assert!(log.contains("resuming"), "task 2 did not resume:\n{log}");
    if !log.contains("stopped by SIGTERM") {
        eprintln!("note: task 2 had finished before the requeue reached it:\n{log}");
    }

    let merged = runs(&out.join("runs.jsonl"));
    let direct = runs(&direct);
    assert_eq!(merged.len(), 40, "the merged file holds 40 runs");
    assert_eq!(merged.len(), direct.len());
    for (a, b) in merged.iter().zip(&direct) {
        assert_eq!(a, b, "seed {} differs", b["seed"]);
    }
    let png = fs::metadata(out.join("capture.png")).expect("report wrote capture.png");
    assert!(png.len() > 0, "capture.png is empty");
    let report_text = fs::read_to_string(out.join("report.txt")).unwrap();
    assert!(
        report_text.contains("40 runs"),
        "report output: {report_text}"
    );
    drop(cluster);
    eprintln!("done in {:.1} s", started.elapsed().as_secs_f64());
}
