//! The Slurm path end to end: a real one-node Slurm cluster (Debian's slurm-wlm and munge) that
//! this test starts in a temporary folder and stops, `sbatch --wait` of examples/ci/slurm.sbatch
//! as a 3-task array, then `conform merge` and `dump merge`: the merged results equal one run's,
//! the merged dump equals one dump byte for byte. A real service: the second tier
//! (`cargo test -- --ignored`, which CI runs); `--shard auto`'s reading of Slurm's variables is
//! tested in the first (tests/drivers/conform.rs, src/shard.rs).

use crate::common;

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

use crate::common::{litmus_ok, temp_dir, without_durations};

/// A munged, slurmctld and slurmd of this test's own (config, state, sockets and logs in `dir`),
/// stopped when dropped, also when the test fails.
struct Cluster {
    dir: PathBuf,
    daemons: Vec<Child>,
}

fn run(cmd: &mut Command) -> Output {
    let o = cmd
        .output()
        .unwrap_or_else(|e| panic!("{:?}: {e}", cmd.get_program()));
    assert!(
        o.status.success(),
        "{cmd:?}: {}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

/// A free TCP port on loopback (the daemons' ports, so a cluster on the machine does not clash).
fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .map(|a| a.port())
        .expect("a free port")
}

fn slurm_conf(dir: &Path, host: &str, cpus: usize) -> String {
    let d = dir.display();
    let (ctld, slurmd) = (free_port(), free_port());
    format!(
        "ClusterName=litmus\nSlurmctldHost={host}(127.0.0.1)\nSlurmUser=root\n\
         AuthType=auth/munge\nAuthInfo=socket={d}/munge/sock\nCredType=cred/munge\n\
         StateSaveLocation={d}/state\nSlurmdSpoolDir={d}/spool\n\
         SlurmctldPidFile={d}/slurmctld.pid\nSlurmdPidFile={d}/slurmd.pid\n\
         SlurmctldLogFile={d}/slurmctld.log\nSlurmdLogFile={d}/slurmd.log\n\
         SlurmctldPort={ctld}\nSlurmdPort={slurmd}\n\
         ProctrackType=proctrack/linuxproc\nTaskPlugin=task/none\n\
         SchedulerType=sched/builtin\nSelectType=select/cons_tres\nSelectTypeParameters=CR_Core\n\
         ReturnToService=2\nMpiDefault=none\nJobCompType=jobcomp/none\n\
         AccountingStorageType=accounting_storage/none\nJobAcctGatherType=jobacct_gather/none\n\
         NodeName={host} NodeAddr=127.0.0.1 CPUs={cpus} State=UNKNOWN\n\
         PartitionName=litmus Nodes=ALL Default=YES MaxTime=INFINITE State=UP\n"
    )
}

impl Cluster {
    fn start(dir: &Path) -> Cluster {
        let host = String::from_utf8(run(Command::new("hostname").arg("-s")).stdout)
            .unwrap()
            .trim()
            .to_string();
        let munge = dir.join("munge");
        for d in ["munge", "state", "spool"] {
            std::fs::create_dir_all(dir.join(d)).unwrap();
        }
        // munged refuses a key others can read and a socket folder others cannot enter.
        let key = munge.join("key");
        run(Command::new("mungekey")
            .arg("--create")
            .arg("--keyfile")
            .arg(&key));
        run(Command::new("chown")
            .args(["-R", "munge:munge"])
            .arg(&munge));
        run(Command::new("chmod").arg("755").arg(dir).arg(&munge));
        let mut daemons = Vec::new();
        let mut cluster = Cluster {
            dir: dir.to_path_buf(),
            daemons: Vec::new(),
        };
        let flag = |name: &str, file: &str| format!("--{name}={}", munge.join(file).display());
        daemons.push(
            Command::new("runuser")
                .args(["-u", "munge", "--", "munged", "--foreground"])
                .args([flag("socket", "sock"), flag("key-file", "key")])
                .args([flag("pid-file", "pid"), flag("log-file", "log")])
                .arg(flag("seed-file", "seed"))
                .stderr(std::fs::File::create(dir.join("munged.out")).unwrap())
                .spawn()
                .expect("munged starts"),
        );
        let cpus = std::thread::available_parallelism().map_or(2, |n| n.get());
        std::fs::write(dir.join("slurm.conf"), slurm_conf(dir, &host, cpus)).unwrap();
        let conf = dir.join("slurm.conf");
        wait_for(|| munge.join("sock").exists(), "munged's socket");
        for daemon in ["slurmctld", "slurmd"] {
            let log = std::fs::File::create(dir.join(format!("{daemon}.out"))).unwrap();
            daemons.push(
                Command::new(daemon)
                    .arg("-D")
                    .arg("-f")
                    .arg(&conf)
                    .env("SLURM_CONF", &conf)
                    .stdout(log.try_clone().unwrap())
                    .stderr(log)
                    .spawn()
                    .unwrap_or_else(|e| panic!("{daemon}: {e}")),
            );
        }
        cluster.daemons = daemons;
        wait_for(
            || {
                cluster
                    .command("sinfo")
                    .args(["-h", "-o", "%T"])
                    .output()
                    .is_ok_and(|o| String::from_utf8_lossy(&o.stdout).trim() == "idle")
            },
            "the node to be idle",
        );
        cluster
    }

    /// A Slurm client command talking to this cluster.
    fn command(&self, program: &str) -> Command {
        let mut c = Command::new(program);
        c.env("SLURM_CONF", self.dir.join("slurm.conf"))
            .stdin(Stdio::null());
        c
    }
}

fn wait_for(mut ready: impl FnMut() -> bool, what: &str) {
    let start = Instant::now();
    while !ready() {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "timed out waiting for {what}"
        );
        std::thread::sleep(Duration::from_millis(200));
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        // slurmd, slurmctld, then munged (through runuser: munged's own pid), asked to stop with
        // SIGTERM, killed if they have not within 10 s.
        let munged = std::fs::read_to_string(self.dir.join("munge/pid")).unwrap_or_default();
        // (Fewer than all when the start failed half way.)
        let mut pids: Vec<String> = self.daemons[self.daemons.len().min(1)..]
            .iter()
            .rev()
            .map(|c| c.id().to_string())
            .collect();
        pids.extend(munged.split_whitespace().map(String::from));
        for pid in &pids {
            let _ = Command::new("kill").args(["-TERM", pid]).status();
        }
        for child in self.daemons.iter_mut().rev() {
            let start = Instant::now();
            while child.try_wait().ok().flatten().is_none() {
                if start.elapsed() > Duration::from_secs(10) {
                    let _ = child.kill();
                    let _ = child.wait();
                    break;
                }
                std::thread::sleep(Duration::from_millis(50));
            }
        }
    }
}

fn is_root() -> bool {
    Command::new("id")
        .arg("-u")
        .output()
        .is_ok_and(|o| String::from_utf8_lossy(&o.stdout).trim() == "0")
}

/// Every file below `dir`, by relative path.
fn listing(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = common::walk(dir)
        .into_iter()
        .map(|p| p.strip_prefix(dir).unwrap().to_path_buf())
        .collect();
    v.sort();
    v
}

const FILTER: &str = "litmus.lighting.spot.*";

#[test]
#[ignore = "tier 2 (CI): a real Slurm cluster, started and stopped by the test"]
fn a_slurm_array_shards_conformance_and_a_dump_that_merge_into_one_run() {
    let tools = ["sbatch", "slurmctld", "slurmd", "munged", "mungekey"];
    let have = tools
        .iter()
        .all(|t| common::on_path(t).is_some() || Path::new("/usr/sbin").join(t).exists());
    if !common::require(
        have && is_root(),
        "a Slurm cluster to start (slurm-wlm, munge, and root to run slurmd)",
        "apt-get install slurm-wlm munge, and run the test as root (.ci/run does)",
    ) {
        return;
    }
    let dir = temp_dir("slurm");
    let cluster = Cluster::start(&dir.join("cluster"));
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let scene = root.join("examples/default.toml");
    let start = Instant::now();
    let o = cluster
        .command("sbatch")
        .args(["--wait", "--chdir"])
        .arg(&dir)
        .arg(root.join("examples/ci/slurm.sbatch"))
        .env("LITMUS", env!("CARGO_BIN_EXE_litmus"))
        .env("LITMUS_OUT", dir.join("results"))
        .env("LITMUS_SCENE", &scene)
        .env("LITMUS_FRAMES", "12")
        .env(
            "LITMUS_CONFORM_ARGS",
            format!("--device llvmpipe --filter {FILTER}"),
        )
        .env("LITMUS_VALIDATE", "1")
        .output()
        .expect("sbatch runs");
    let logs: String = std::fs::read_dir(&dir)
        .unwrap()
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().starts_with("litmus-"))
        .map(|e| std::fs::read_to_string(e.path()).unwrap_or_default())
        .collect();
    assert!(
        o.status.success(),
        "sbatch --wait: {}{}\ntask logs:\n{logs}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    eprintln!(
        "the 3-task array ran in {:.1} s",
        start.elapsed().as_secs_f64()
    );
    drop(cluster);
    // Each task said which shard it took from Slurm's variables.
    for k in 1..=3 {
        assert!(
            logs.contains(&format!("--shard auto: shard {k}/3 from the Slurm array")),
            "{logs}"
        );
    }
    let parts = dir.join("results/parts");
    assert_eq!(
        std::fs::read_dir(&parts).unwrap().count(),
        3,
        "one folder per task"
    );

    // The merged conformance results are one run's (durations aside).
    litmus_ok(&dir, &["conform", "merge", "merged", "results/parts"]);
    let filter = ["conform", "--device", "llvmpipe", "--filter", FILTER];
    litmus_ok(&dir, &[&filter[..], &["--out", "single"]].concat());
    for f in ["results.csv", "failures.csv", "junit.xml", "summary.json"] {
        assert_eq!(
            without_durations(&dir.join("merged").join(f)),
            without_durations(&dir.join("single").join(f)),
            "{f}"
        );
    }
    let rows = std::fs::read_to_string(dir.join("merged/results.csv")).unwrap();
    assert!(rows.lines().count() > 10, "{rows}");

    // The merged dump is one dump, byte for byte.
    litmus_ok(&dir, &["dump", "merge", "frames", "results/parts"]);
    let s = scene.to_str().unwrap();
    let whole = ["dump", s, "--frames", "12", "--orbit", "360", "--quiet"];
    litmus_ok(&dir, &[&whole[..], &["--out", "whole"]].concat());
    let files = listing(&dir.join("whole"));
    assert_eq!(files.len(), 12 + 3, "{files:?}");
    assert_eq!(listing(&dir.join("frames")), files);
    for f in &files {
        assert!(
            std::fs::read(dir.join("frames").join(f)).unwrap()
                == std::fs::read(dir.join("whole").join(f)).unwrap(),
            "{} differs",
            f.display()
        );
    }
}
