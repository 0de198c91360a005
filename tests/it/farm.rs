//! Render farms (book, Rendering on a farm): frame specs and their errors, absolute frame
//! numbers, shards covering a range exactly once, `--skip-existing`, regions stitched into the
//! full render byte for byte, the manifest's hashes, exit codes; then a real one-node Slurm
//! cluster started on this machine running `deploy/slurm/render.sbatch` for a 48-frame
//! animation, frame for frame equal to one process's render; and the Kubernetes Job validated
//! against the API schema.

use crate::support::*;
use sha2::Digest;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

fn scene() -> String {
    root().join("examples/animated.sdf").to_string_lossy().into_owned()
}

fn render(args: &[&str]) -> Run {
    let mut all = vec!["render", "--width", "48", "--height", "27", "--backend", "cpu"];
    all.extend_from_slice(args);
    sdfc(&all)
}

fn files(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".png"))
        .collect();
    v.sort();
    v
}

/// RGB8 pixels of a PNG, decoded by `image`.
fn pixels(path: &Path) -> Vec<u8> {
    image::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display())).to_rgb8().into_raw()
}

#[test]
fn frame_specs_number_frames_absolutely_and_refuse_mistakes() {
    let dir = scratch("farm-specs");
    let s = scene();
    let out = dir.join("f_####.png");
    let run = render(&[&s, "-o", out.to_str().unwrap(), "--frames", "3,5,10-12x2"]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    assert_eq!(files(&dir), ["f_0003.png", "f_0005.png", "f_0010.png", "f_0012.png"]);
    // Frame 5 is the same image whichever range draws it.
    let alone = dir.join("alone_%04d.png");
    assert_eq!(render(&[&s, "-o", alone.to_str().unwrap(), "--frame-start", "5", "--frame-end", "5"]).code, 0);
    assert_eq!(pixels(&dir.join("f_0005.png")), pixels(&dir.join("alone_0005.png")));
    // A count keeps working: frames 0 to 2.
    let count = dir.join("count_%d.png");
    assert_eq!(render(&[&s, "-o", count.to_str().unwrap(), "--frames", "3"]).code, 0);
    assert!(dir.join("count_0.png").exists() && dir.join("count_2.png").exists() && !dir.join("count_3.png").exists());
    for bad in [
        vec!["--frames", "5-3"],
        vec!["--frames", "1-10x0"],
        vec!["--frames", "a"],
        vec!["--frames", "3", "--frame-start", "1", "--frame-end", "4"],
        vec!["--frame-start", "4"],
        vec!["--frames", "1-4", "--shard", "4/4"],
        vec!["--region", "40,0,20,10"],
    ] {
        let mut args = vec![s.as_str(), "-o", out.to_str().unwrap()];
        args.extend_from_slice(&bad);
        let run = render(&args);
        assert_eq!(run.code, 2, "{bad:?} is a usage error: {}", run.stderr);
    }
    let anim = dir.join("a.gif");
    assert_eq!(
        render(&[&s, "-o", anim.to_str().unwrap(), "--frames", "1-4", "--shard", "0/2"]).code,
        2,
        "an animation file cannot be sharded"
    );
}

#[test]
fn shards_cover_a_range_once_and_skip_existing_resumes() {
    let dir = scratch("farm-shards");
    let s = scene();
    for n in [1u32, 2, 3, 5] {
        let sub = dir.join(format!("n{n}"));
        std::fs::create_dir_all(&sub).unwrap();
        let manifest = sub.join("m.jsonl");
        for i in 0..n {
            let shard = format!("{i}/{n}");
            let run = render(&[
                &s,
                "-o",
                sub.join("f_%04d.png").to_str().unwrap(),
                "--frames",
                "2-12",
                "--shard",
                &shard,
                "--manifest",
                manifest.to_str().unwrap(),
            ]);
            assert_eq!(run.code, 0, "{}", run.stderr);
        }
        let want: Vec<String> = (2..=12).map(|f| format!("f_{f:04}.png")).collect();
        assert_eq!(files(&sub), want, "{n} shards");
        let mut frames: Vec<u64> = std::fs::read_to_string(&manifest)
            .unwrap()
            .lines()
            .map(|l| serde_json::from_str::<serde_json::Value>(l).unwrap()["frame"].as_u64().unwrap())
            .collect();
        frames.sort();
        assert_eq!(frames, (2..=12).collect::<Vec<u64>>(), "{n} shards: each frame drawn once");
    }
    // Resuming: existing frames are left alone (not rewritten), missing ones drawn.
    let sub = dir.join("n2");
    std::fs::remove_file(sub.join("f_0007.png")).unwrap();
    std::fs::write(sub.join("f_0008.png"), b"kept").unwrap();
    let manifest = sub.join("resume.jsonl");
    let run = render(&[
        &s,
        "-o",
        sub.join("f_%04d.png").to_str().unwrap(),
        "--frames",
        "2-12",
        "--skip-existing",
        "--manifest",
        manifest.to_str().unwrap(),
    ]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    assert_eq!(std::fs::read(sub.join("f_0008.png")).unwrap(), b"kept");
    let lines = std::fs::read_to_string(&manifest).unwrap();
    assert_eq!(lines.lines().count(), 1, "only the missing frame is drawn: {lines}");
    assert!(lines.contains("\"frame\":7"), "{lines}");
}

/// The manifest's hash is SHA-256 of the frame's pixel words (RGB8 as `r | g << 8 | b << 16 |
/// 255 << 24`, little-endian, row by row), recomputed here from the PNG.
#[test]
fn the_manifest_describes_each_frame() {
    let dir = scratch("farm-manifest");
    let manifest = dir.join("m.jsonl");
    let run = render(&[
        &scene(),
        "-o",
        dir.join("f_%04d.png").to_str().unwrap(),
        "--frames",
        "0-2",
        "--fps",
        "24",
        "--manifest",
        manifest.to_str().unwrap(),
    ]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    for line in std::fs::read_to_string(&manifest).unwrap().lines() {
        let m: serde_json::Value = serde_json::from_str(line).unwrap();
        let f = m["frame"].as_u64().unwrap();
        assert!((m["time"].as_f64().unwrap() - f as f64 / 24.0).abs() < 1e-12);
        let file = PathBuf::from(m["file"].as_str().unwrap());
        assert_eq!(m["bytes"].as_u64().unwrap(), std::fs::metadata(&file).unwrap().len());
        let mut hash = sha2::Sha256::new();
        for px in pixels(&file).chunks(3) {
            hash.update([px[0], px[1], px[2], 255]);
        }
        let want: String = hash.finalize().iter().map(|b| format!("{b:02x}")).collect();
        assert_eq!(m["sha256"].as_str().unwrap(), want, "frame {f}");
        assert!(m["adapter"].as_str().unwrap().starts_with("CPU"), "{line}");
        assert!(m["seconds"].as_f64().unwrap() >= 0.0);
    }
    // Exit codes a farm acts on: a broken scene is 1 (do not retry), a bad command line 2.
    let broken = dir.join("broken.sdf");
    std::fs::write(&broken, "scene { sphere( }").unwrap();
    assert_eq!(render(&[broken.to_str().unwrap(), "-o", dir.join("x.png").to_str().unwrap()]).code, 1);
    assert_eq!(render(&[&scene(), "-o", dir.join("x.png").to_str().unwrap(), "--shard", "x"]).code, 2);
}

/// A still split into regions and stitched is the full render, byte for byte in its pixels, on
/// both backends; stitching refuses gaps and overlaps.
#[test]
fn regions_stitch_into_the_full_render() {
    let dir = scratch("farm-regions");
    let s = scene();
    for backend in ["cpu", "gpu"] {
        let args = |extra: &[&str]| {
            let mut a = vec!["render", s.as_str(), "--width", "100", "--height", "60", "--samples", "2", "--backend", backend];
            a.extend_from_slice(extra);
            sdfc(&a)
        };
        let full = dir.join(format!("full.{backend}.png"));
        assert_eq!(args(&["-o", full.to_str().unwrap()]).code, 0);
        let regions = ["0,0,37,60", "37,0,63,25", "37,25,63,35"];
        let mut parts = vec![];
        for (k, r) in regions.iter().enumerate() {
            let p = dir.join(format!("part{k}.{backend}.png"));
            let run = args(&["-o", p.to_str().unwrap(), "--region", r]);
            assert_eq!(run.code, 0, "{}", run.stderr);
            parts.push(p.to_string_lossy().into_owned());
        }
        let stitched = dir.join(format!("stitched.{backend}.png"));
        let mut st = vec!["stitch", "-o", stitched.to_str().unwrap()];
        st.extend(parts.iter().rev().map(|p| p.as_str()));
        let run = sdfc(&st);
        assert_eq!(run.code, 0, "{}", run.stderr);
        let (a, b) = (pixels(&stitched), pixels(&full));
        let differ = a.iter().zip(&b).filter(|(x, y)| x != y).count();
        assert!(
            a.len() == b.len() && differ == 0,
            "{backend}: the stitched regions differ from the full render in {differ} of {} values",
            a.len()
        );
        let gap = sdfc(&["stitch", "-o", dir.join("gap.png").to_str().unwrap(), &parts[0], &parts[1]]);
        assert!(gap.code == 1 && gap.stderr.contains("uncovered"), "{}", gap.stderr);
        let twice = sdfc(&["stitch", "-o", dir.join("twice.png").to_str().unwrap(), &parts[0], &parts[1], &parts[2], &parts[1]]);
        assert!(twice.code == 1 && twice.stderr.contains("overlap"), "{}", twice.stderr);
        assert!(!dir.join("gap.png").exists() && !dir.join("twice.png").exists());
    }
    let plain = sdfc(&["stitch", "-o", dir.join("x.png").to_str().unwrap(), dir.join("full.cpu.png").to_str().unwrap()]);
    assert!(plain.code == 1 && plain.stderr.contains("not a region"), "{}", plain.stderr);
}

/// A daemon the test started, stopped by its PID when the test ends however it ends.
struct Daemon(Child);

impl Drop for Daemon {
    /// SIGTERM first, by its PID, so that a daemon stops its own helpers (slurmctld its
    /// slurmscriptd); SIGKILL if it has not gone within ten seconds.
    fn drop(&mut self) {
        let _ = Command::new("kill").args(["-TERM", &self.0.id().to_string()]).status();
        let start = Instant::now();
        while start.elapsed() < Duration::from_secs(10) {
            if let Ok(Some(_)) = self.0.try_wait() {
                return;
            }
            std::thread::sleep(Duration::from_millis(100));
        }
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn tool(name: &str) -> bool {
    let found = Command::new("sh").args(["-c", &format!("command -v {name}")]).output().is_ok_and(|o| o.status.success());
    assert!(found || std::env::var_os("CI").is_none(), "{name} is missing: .ci/run installs it");
    found
}

/// Whether `ok` holds within `timeout`.
fn wait_until(timeout: Duration, mut ok: impl FnMut() -> bool) -> bool {
    let start = Instant::now();
    while !ok() {
        if start.elapsed() >= timeout {
            return false;
        }
        std::thread::sleep(Duration::from_millis(200));
    }
    true
}

fn wait_for(what: &str, timeout: Duration, ok: impl FnMut() -> bool) {
    assert!(wait_until(timeout, ok), "{what} did not happen within {timeout:?}");
}

/// A one-node Slurm cluster, really started (munged, slurmctld, slurmd in the foreground, as
/// children of the test), runs the array script of `deploy/slurm/` for a 48-frame animation in
/// four tasks; every frame exists once and equals, byte for byte, the frame one process draws.
#[test]
fn a_slurm_array_renders_the_animation_like_one_process() {
    if !(tool("sbatch") && tool("slurmctld") && tool("slurmd") && tool("munged")) {
        eprintln!("note: Slurm is not installed here; .ci/run installs slurm-wlm and munge");
        return;
    }
    assert!(unsafe_is_root(), "the one-node cluster runs its daemons as root (SlurmUser=root), as CI does");
    let dir = scratch("farm-slurm");
    let host = String::from_utf8(Command::new("hostname").arg("-s").output().unwrap().stdout).unwrap().trim().to_string();
    let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
    for d in ["state", "spool", "frames", "reference"] {
        std::fs::create_dir_all(dir.join(d)).unwrap();
    }
    // munge: its run directory belongs to the munge user, and it refuses to start otherwise.
    let run_dir = Path::new("/run/munge");
    std::fs::create_dir_all(run_dir).unwrap();
    assert!(Command::new("chown").args(["munge:munge", "/run/munge"]).status().unwrap().success());
    // munged runs as the munge user (it refuses root), started as that user directly so that
    // the child the test holds, and stops by its PID, is munged itself.
    let id = |flag: &str| -> u32 {
        String::from_utf8(Command::new("id").args([flag, "munge"]).output().unwrap().stdout).unwrap().trim().parse().expect("a munge user")
    };
    let munged = {
        use std::os::unix::process::CommandExt;
        Daemon(
            Command::new("munged")
                .args(["--foreground", "--force"])
                .uid(id("-u"))
                .gid(id("-g"))
                .stdout(Stdio::null())
                .stderr(Stdio::null())
                .spawn()
                .expect("munged starts"),
        )
    };
    wait_for("munged's socket", Duration::from_secs(20), || run_dir.join("munge.socket.2").exists());
    // Two ports the system says are free (a fixed or derived number once met another listener:
    // slurmctld then died with "Address already in use").
    let (port, slurmd_port) = {
        let a = std::net::TcpListener::bind("0.0.0.0:0").unwrap();
        let b = std::net::TcpListener::bind("0.0.0.0:0").unwrap();
        (a.local_addr().unwrap().port(), b.local_addr().unwrap().port())
    };
    let conf = dir.join("slurm.conf");
    let d = dir.display();
    std::fs::write(
        &conf,
        format!(
            "ClusterName=sdfctest\nSlurmctldHost={host}\nSlurmUser=root\nSlurmdUser=root\nAuthType=auth/munge\n\
             ProctrackType=proctrack/linuxproc\nTaskPlugin=task/none\nSchedulerType=sched/builtin\n\
             SelectType=select/cons_tres\nSelectTypeParameters=CR_CPU\nReturnToService=2\nMpiDefault=none\n\
             SlurmctldPort={port}\nSlurmdPort={}\nStateSaveLocation={d}/state\nSlurmdSpoolDir={d}/spool\n\
             SlurmctldPidFile={d}/slurmctld.pid\nSlurmdPidFile={d}/slurmd.pid\nSlurmctldLogFile={d}/slurmctld.log\nSlurmdLogFile={d}/slurmd.log\n\
             NodeName={host} CPUs={cpus} State=UNKNOWN\nPartitionName=farm Nodes={host} Default=YES MaxTime=INFINITE State=UP\n",
            slurmd_port
        ),
    )
    .unwrap();
    let slurm = |cmd: &str| {
        let mut c = Command::new(cmd);
        c.env("SLURM_CONF", &conf);
        c
    };
    let ctld =
        Daemon(slurm("slurmctld").args(["-D", "-c", "-i"]).stdout(Stdio::null()).stderr(Stdio::null()).spawn().expect("slurmctld starts"));
    let slurmd = Daemon(slurm("slurmd").args(["-D"]).stdout(Stdio::null()).stderr(Stdio::null()).spawn().expect("slurmd starts"));
    let logs = || {
        ["slurmctld.log", "slurmd.log"]
            .iter()
            .map(|l| format!("{l}:\n{}", std::fs::read_to_string(dir.join(l)).unwrap_or_default()))
            .collect::<Vec<_>>()
            .join("\n")
    };
    let up = wait_until(Duration::from_secs(60), || {
        slurm("sinfo").args(["-h", "-o", "%t"]).output().is_ok_and(|o| String::from_utf8_lossy(&o.stdout).trim() == "idle")
    });
    assert!(up, "the node did not come up within 60 s\n{}", logs());
    let sdfc_bin = env!("CARGO_BIN_EXE_sdfc");
    let out = dir.join("frames/shot_%04d.png");
    let mut sbatch = slurm("sbatch");
    sbatch
        .current_dir(&dir)
        .args(["--wait", "--array=0-3", "--parsable", root().join("deploy/slurm/render.sbatch").to_str().unwrap()])
        .env("SCENE", scene())
        .env("OUT", &out)
        .env("FRAMES", "0-47")
        .env("SIZE", "48x27")
        .env("SDFC", sdfc_bin)
        .env("MANIFEST_DIR", &dir)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    let mut job = sbatch.spawn().unwrap();
    let start = Instant::now();
    let status = loop {
        if let Some(s) = job.try_wait().unwrap() {
            break s;
        }
        if start.elapsed() > Duration::from_secs(240) {
            let _ = job.kill();
            panic!("the array job did not finish in 240 s\n{}", logs());
        }
        std::thread::sleep(Duration::from_millis(200));
    };
    let output = job.wait_with_output().unwrap();
    assert!(status.success(), "sbatch --wait failed: {}\n{}", String::from_utf8_lossy(&output.stderr), logs());
    // One process draws the same 48 frames.
    let reference = dir.join("reference/shot_%04d.png");
    let run = render(&[&scene(), "-o", reference.to_str().unwrap(), "--frames", "0-47", "--fps", "30"]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let want: Vec<String> = (0..48).map(|f| format!("shot_{f:04}.png")).collect();
    assert_eq!(files(&dir.join("frames")), want, "every frame, once\n{}", logs());
    for name in &want {
        assert_eq!(
            std::fs::read(dir.join("frames").join(name)).unwrap(),
            std::fs::read(dir.join("reference").join(name)).unwrap(),
            "{name} differs from one process's render"
        );
    }
    let mut lines = 0;
    for e in std::fs::read_dir(&dir).unwrap() {
        let p = e.unwrap().path();
        if p.file_name().unwrap().to_string_lossy().starts_with("manifest-") {
            lines += std::fs::read_to_string(&p).unwrap().lines().count();
        }
    }
    assert_eq!(lines, 48, "one manifest line per frame across the four tasks");
    drop((slurmd, ctld, munged));
}

fn unsafe_is_root() -> bool {
    String::from_utf8(Command::new("id").arg("-u").output().unwrap().stdout).unwrap().trim() == "0"
}

/// No cluster runs here: the Indexed Job is validated against the Kubernetes API schema.
#[test]
fn the_kubernetes_job_validates() {
    if !tool("kubernetes-validate") {
        eprintln!("note: kubernetes-validate is not installed; .ci/run installs it (pip install kubernetes-validate)");
        return;
    }
    let out = Command::new("kubernetes-validate")
        .args(["--strict", root().join("deploy/kubernetes/render-job.yaml").to_str().unwrap()])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    let job = std::fs::read_to_string(root().join("deploy/kubernetes/render-job.yaml")).unwrap();
    assert!(job.contains("completionMode: Indexed") && job.contains("$(JOB_COMPLETION_INDEX)/16"));
}
